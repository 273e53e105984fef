r"""The robot's bodies in a MuJoCo spec, built from the controller's own Pinocchio model.

The controller's model is the loaded robot: joints locked at load time are already
fixed, links on fixed joints (frames, sensors, antennas) are merged into their
parent's body, and inertias that loading repaired are repaired here too.  So MuJoCo
gets one body per Pinocchio joint with exactly its mass, centre of mass and inertia,
and the same joint axes and limits: the two engines simulate the same multibody.

What touches the floor is chosen, not read from meshes (MuJoCo reads no Collada, and
a mesh wheel or caster would collide at its corners): each driving wheel is a sphere
of the measured tread radius at the measured wheel centre (one contact point, no
scrub), each support the platform's geometry has on the floor
(:func:`locoman.model.supports.find_supports`) a frictionless sphere.  No other
geometry collides, so no mesh reaches MuJoCo.

The platform's body frame is the platform frame moved down onto the floor: MuJoCo's
free joint puts it at height 0, and x, y and heading are the controller's.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from locoman.errors import ModelError
from locoman.model.joints import joint_motion
from locoman.model.robot import MobileManipulator
from locoman.model.supports import Support, find_supports, floor_height

FLOOR_BIT = 1
"""Contacts have it in contype, the floor in conaffinity: nothing else collides."""


def link_name(model: pin.Model, joint: int) -> str:
    """Return the name of the link that joint ``joint`` moves (its first body frame)."""
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == joint:
            return frame.name
    return model.names[joint]


def _quat(rotation: np.ndarray) -> list[float]:
    q = pin.Quaternion(rotation)
    return [q.w, q.x, q.y, q.z]


def _set_inertia(body: mujoco.MjsBody, inertia: pin.Inertia, lift: float) -> None:
    body.explicitinertial = True
    body.mass = float(inertia.mass)
    body.ipos = np.asarray(inertia.lever) + [0.0, 0.0, lift]
    i = np.asarray(inertia.inertia)
    body.fullinertia = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def _add_joint(body: mujoco.MjsBody, model: pin.Model, j: int) -> None:
    kind, axis = joint_motion(model, j)
    joint = model.joints[j]
    mj = body.add_joint(name=model.names[j], axis=axis)
    mj.type = mujoco.mjtJoint.mjJNT_HINGE if kind == "revolute" else mujoco.mjtJoint.mjJNT_SLIDE
    if joint.nq == 1:
        lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        if np.isfinite(lo) and np.isfinite(hi) and hi - lo < 1e3:
            mj.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            mj.range = [lo, hi]


def platform_floor(robot: MobileManipulator) -> float:
    """Return the height [m] of the floor the wheels stand on in the platform frame (<= 0
    when the platform frame is above the ground, as Vega's ``base``)."""
    model, axle = robot.model, robot.axle
    ids = tuple(model.getJointId(w) for w in (robot.right_wheel, robot.left_wheel))
    return floor_height(model, ids, axle.centres, axle.radius)


def platform_supports(robot: MobileManipulator) -> tuple[float, list[Support]]:
    """Return (floor height in the platform frame [m], the platform's supports on it).

    :raises ModelError: nothing of the platform touches the floor beside the wheels.
    """
    floor = platform_floor(robot)
    for geometry in (robot.collision_model, robot.visual_model):
        supports = find_supports(geometry, 1, floor)
        if supports:
            return floor, supports
    raise ModelError(
        f"the platform of {robot.source} has no caster: none of its geometry reaches the floor "
        f"the wheels stand on ({-floor:.4f} m below the platform frame) beside the wheels, so "
        "it would tip over on two wheels; give the casters their collision geometry"
    )


def add_robot_bodies(spec: mujoco.MjSpec, robot: MobileManipulator, frames: set[str]) -> float:
    """Add the robot's bodies and joints under ``spec``'s world; return the floor height [m]
    below the platform frame.  Every frame in ``frames`` becomes a massless body of its own
    (named like the frame) fixed where the frame is, for sites, welds and tools."""
    model = robot.model
    floor, _ = platform_supports(robot)
    bodies: dict[int, mujoco.MjsBody] = {}
    for j in range(1, model.njoints):
        if j == 1:
            body = spec.worldbody.add_body(name=link_name(model, 1))
            lift = -floor
        else:
            parent, place = bodies[model.parents[j]], model.jointPlacements[j]
            shift = [0.0, 0.0, -floor] if model.parents[j] == 1 else [0.0, 0.0, 0.0]
            body = parent.add_body(name=link_name(model, j), quat=_quat(place.rotation),
                                   pos=np.asarray(place.translation) + shift)  # fmt: skip
            _add_joint(body, model, j)
            lift = 0.0
        _set_inertia(body, model.inertias[j], lift)
        bodies[j] = body
    for name in sorted(frames - {link_name(model, j) for j in range(1, model.njoints)}):
        frame = model.frames[model.getFrameId(name)]
        place = frame.placement
        shift = [0.0, 0.0, -floor] if frame.parentJoint == 1 else [0.0, 0.0, 0.0]
        bodies[frame.parentJoint].add_body(name=name, quat=_quat(place.rotation),
                                           pos=np.asarray(place.translation) + shift)  # fmt: skip
    return floor
