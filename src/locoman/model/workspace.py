"""Where the arm's guided point can be, and how fast the platform can carry it.

:func:`arm_reach` bounds the distance from the arm's base (the origin of its
first joint) to a point fixed on the arm by the lengths of the links between:
the sum, along the kinematic chain, of the distances from each joint's origin
to the next one's (fixed in the body between them, whatever the joint angles),
plus the largest travel of every prismatic joint.  By the triangle inequality
no configuration gets farther; an arm that can stretch out straight reaches
the bound (the planar 2-link arm: L1 + L2).

:func:`platform_top_speed` is the wheels' speed limit times their radius when
the model gives one, else :data:`ASSUMED_TOP_SPEED` (LABMATE-class platforms
drive at up to about 1 m/s; the paper's operator walks at 0.1 m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from locoman.errors import FrameError
from locoman.model.robot import MobileManipulator

ASSUMED_TOP_SPEED = 1.0
"""Top speed of the platform [m/s] when the wheel joints carry no velocity limit (assumed)."""


@dataclass(frozen=True)
class Workspace:
    """The reachable space of a point on the arm, with the platform at the origin heading +X."""

    base: np.ndarray
    """World position of the arm's first joint [m]; the platform moves it in x, y only."""
    reach: float
    """Largest distance from ``base`` to the point [m] (:func:`arm_reach`; inf if unbounded)."""
    top_speed: float
    """Largest speed of the platform [m/s] (:func:`platform_top_speed`)."""


def _travel(model: pin.Model, joint_id: int) -> float:
    """Return how far joint ``joint_id`` moves its child's origin (0 revolute, inf unbounded)."""
    joint = model.joints[joint_id]
    kind = joint.shortname().removeprefix("JointModel")
    if kind.startswith(("RX", "RY", "RZ", "RUB", "Revolute")):
        return 0.0
    if kind.startswith(("PX", "PY", "PZ", "Prismatic")):
        lo = model.lowerPositionLimit[joint.idx_q]
        hi = model.upperPositionLimit[joint.idx_q]
        return float(max(abs(lo), abs(hi)))
    return math.inf


def arm_reach(robot: MobileManipulator, frame_id: int) -> tuple[int, float]:
    """Return (first arm joint id, the largest distance [m] from its origin to frame ``frame_id``).

    :raises FrameError: the frame is not moved by any arm joint.
    """
    model = robot.model
    arm = {model.getJointId(name) for name in robot.arm_joints}
    frame = model.frames[frame_id]
    length = float(np.linalg.norm(frame.placement.translation))
    chain = []
    joint = frame.parentJoint
    while joint > 0:
        chain.append(joint)
        joint = model.parents[joint]
    moving = [j for j in chain if j in arm]
    if not moving:
        raise FrameError(
            f"frame '{frame.name}' in {robot.source} is not moved by the arm's joints "
            f"({', '.join(robot.arm_joints)}); give a frame on the arm"
        )
    base = min(moving)
    for j in chain[: chain.index(base) + 1]:
        length += _travel(model, j)
        if j != base:
            length += float(np.linalg.norm(model.jointPlacements[j].translation))
    return base, length


def platform_top_speed(robot: MobileManipulator) -> float:
    """Return the platform's top speed [m/s]: wheel speed limit x radius, or the assumption."""
    model = robot.model
    limits = [
        float(model.velocityLimit[model.joints[model.getJointId(name)].idx_v])
        for name in (robot.right_wheel, robot.left_wheel)
    ]
    if all(0.0 < limit < 1e6 for limit in limits):
        return min(limits) * robot.wheel_radius
    return ASSUMED_TOP_SPEED


def workspace(robot: MobileManipulator, frame_id: int, q: np.ndarray | None = None) -> Workspace:
    """Return the workspace of frame ``frame_id`` at configuration ``q`` (default neutral)."""
    model = robot.model
    base_joint, reach = arm_reach(robot, frame_id)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model) if q is None else q)
    base = np.array(data.oMi[base_joint].translation)
    return Workspace(base=base, reach=reach, top_speed=platform_top_speed(robot))
