"""Limits of the whole-body QP, one class per module; each returns a block of bounds."""

from .joint_hold import JointHold
from .limit import Limit
from .position_limit import PositionLimit
from .torque_limit import TorqueLimit
from .velocity_limit import VelocityLimit

__all__ = ["JointHold", "Limit", "PositionLimit", "TorqueLimit", "VelocityLimit"]
