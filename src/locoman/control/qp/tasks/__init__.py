"""Acceleration tasks of the whole-body QP, one class per module."""

from .contact_force_task import ContactForceTask
from .frame_task import FrameTask
from .joint_task import JointTask
from .manipulability_task import ManipulabilityTask
from .point_task import PointTask
from .posture_task import PostureTask
from .reference_point_task import ReferencePointTask
from .task import Task
from .yaw_damping_task import YawDampingTask

__all__ = [
    "ContactForceTask",
    "FrameTask",
    "JointTask",
    "ManipulabilityTask",
    "PointTask",
    "PostureTask",
    "ReferencePointTask",
    "Task",
    "YawDampingTask",
]
