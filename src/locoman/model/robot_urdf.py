"""Load a whole mobile manipulator, with its own base, from one robot description.

:func:`load_robot_urdf` reads the file (xacro, ``package://`` meshes, massless
frames: :mod:`locoman.model.urdf_source`, :mod:`locoman.model.inertia`), adds the
planar root joint under the root link, and splits the joints:

- the two driving wheels, named by the user and checked by :mod:`locoman.model.wheels`;
- the arm: every joint on the chain from the base to the end-effector frame,
  revolute or prismatic (a torso lift is an arm joint like any other);
- everything else (head, grippers, casters, suspension) is locked at its neutral
  value, clipped into its limits, and reported; joints named in ``lock`` are locked
  too, and further wheels on the base are refused unless locked explicitly.

When no end-effector frame is given, :func:`default_ee_frame` picks one by a
stated rule, which the notes print.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from locoman.errors import FrameError, InertiaError, JointError

from .arms import load_urdf_models
from .inertia import check_model_inertias
from .manipulability import Task
from .robot import MobileManipulator, resolve_frame
from .virtual_base import read_as_real_base, virtual_base_joints
from .wheel_roles import check_named_wheels, crossing_wheels, frictionless_links
from .wheels import find_axle, other_wheels

_EE_WORDS = {"ee", "eef", "tool", "tcp", "effector", "grasp", "grasping"}
_FINGER_WORDS = {"finger", "fingertip", "knuckle", "thumb"}
_LINKS = (pin.BODY, pin.OP_FRAME)


def _moving_joints(model: pin.Model, frame: int, skip: set[int]) -> list[int]:
    return [j for j in model.supports[model.frames[frame].parentJoint] if j > 1 and j not in skip]


def default_ee_frame(model: pin.Model, wheels: Iterable[str]) -> tuple[str, str]:
    """Return (frame, the rule that chose it) for a robot whose ``--ee`` was not given.

    The rule: among link frames whose name has a word ee, eef, tool, tcp, effector,
    grasp or grasping (``arm_tool_link``, ``tool0``), but no word finger, fingertip,
    knuckle or thumb, and that at least two joints move,
    the one moved by the most joints, the first in the file on a tie; without such a
    name, the last frame on the longest chain of joints that is not a finger.
    """
    skip = {model.getJointId(w) for w in wheels if model.existJointName(w)}
    links = [i for i, f in enumerate(model.frames) if f.type in _LINKS]
    depth = {i: len(_moving_joints(model, i, skip)) for i in links}
    words = {i: set(re.split(r"[^a-z]+", model.frames[i].name.lower())) for i in links}
    named = [
        i for i in links if depth[i] >= 2 and _EE_WORDS & words[i] and not _FINGER_WORDS & words[i]
    ]
    if named:
        best = max(named, key=lambda i: (depth[i], -i))
        return model.frames[best].name, "the tool-named link moved by the most joints"
    hands = [i for i in links if not _FINGER_WORDS & words[i]] or links
    best = max(hands, key=lambda i: (depth[i], i))
    return model.frames[best].name, "the last link on the longest chain of joints"


def _lock_configuration(model: pin.Model) -> np.ndarray:
    q = pin.neutral(model)
    bounded = np.isfinite(model.lowerPositionLimit) & np.isfinite(model.upperPositionLimit)
    q[bounded] = np.clip(q[bounded], model.lowerPositionLimit[bounded],
                         model.upperPositionLimit[bounded])  # fmt: skip
    return q


def _check_joint_names(
    model: pin.Model, names: Iterable[str], what: str, path: Path, fixed: set[str]
) -> None:
    joints = [model.names[j] for j in range(2, model.njoints)]
    for name in names:
        if name in fixed:
            why = "nothing to lock: drop it" if what == "joint to lock" else (
                "a driving wheel must be continuous"
            )  # fmt: skip
            moving = f"its moving joints are: {', '.join(joints)}" if joints else (
                "it has no moving joint at all: nothing of it can drive"
            )  # fmt: skip
            raise JointError(
                f"{what} '{name}' is a fixed joint in '{path}' (merged into its parent); {why}; "
                + moving
            )
        virtual = virtual_base_joints(model) if what == "wheel joint" else []
        if name not in joints and virtual:
            raise JointError(
                f"no wheel joint '{name}' in '{path}': its base moves on {', '.join(virtual)}, "
                "virtual revolute and prismatic joints that model a mobile base kinematically "
                "(as the Robotics Toolbox does), not driving wheels; locoman needs a "
                "description whose two driving wheels are continuous joints"
            )
        if name not in joints:
            raise JointError(f"no {what} '{name}' in '{path}'; its joints are: {', '.join(joints)}")


_BASES = {
    "frictionless": "wheels {names} have no friction in the description's Gazebo contact model "
    "(mu1 or mu2 = 0): mecanum or omni wheels whose rollers it does not model, a mecanum or "
    "omni-wheel base",
    "crossing": "wheels {names} on axles across the driving wheels': omni wheels (a rigid "
    "wheel there could not roll), an omni-wheel base",
    "rollers": "rollers on the wheels, {names}: a mecanum or omni-wheel base",
    "steered": "steered wheels {names} (each below a steering joint): a swerve or Ackermann base",
    "fixed axle": "further wheels {names} on their own axles: a four-wheel or skid-steer base, "
    "whose wheels scrub in every turn",
}


def _refuse_other_bases(
    model: pin.Model, wheels: tuple[str, str], lock: tuple[str, ...], path: Path, notes: list,
    geometries: tuple[pin.GeometryModel, pin.GeometryModel], frictionless: set[str],
) -> None:  # fmt: skip
    """Refuse a base that is not a differential drive, naming what it is; wheels on fixed
    axles that the user locked explicitly are accepted with a warning.  Wheels that the
    description's simulator contact makes frictionless (``frictionless``: their links) are
    mecanum or omni wheels, whatever else the base has."""
    found = other_wheels(model, wheels, geometries)
    rolling = (*wheels, *found["fixed axle"], *found["steered"])
    slippery = [n for n in rolling if link_of_joint(model, model.getJointId(n)) in frictionless]
    crossing = crossing_wheels(model, wheels, found["fixed axle"])
    if slippery:  # it explains the further wheels too: the one reason
        found = {"frictionless": slippery}
    elif crossing:
        found = {"crossing": crossing}
    locked = [n for n in found.get("fixed axle", ()) if n in lock]
    if "fixed axle" in found:
        found["fixed axle"] = [n for n in found["fixed axle"] if n not in lock]
    kinds = [_BASES[k].format(names=", ".join(v)) for k, v in found.items() if v]
    if kinds:
        raise JointError(
            f"'{path}' is not a differential drive with two driving wheels: {'; '.join(kinds)}; "
            "locoman drives differential-drive bases only"
        )
    if locked:
        notes.append(
            f"warning: wheels {', '.join(locked)} rest on the floor, locked (in MuJoCo as "
            "frictionless supports); a rigid wheel there would scrub in turns"
        )


def _split_joints(
    model: pin.Model, ee: str, wheels: tuple[str, str], lock: tuple[str, ...], path: Path
) -> tuple[tuple[str, ...], list[str]]:
    """Return (arm joints in chain order, joints locked by default)."""
    ee_id = resolve_frame(model, ee, f"'{path}'")
    skip = {model.getJointId(w) for w in wheels}
    chain = [model.names[j] for j in _moving_joints(model, ee_id, skip)]
    arm = tuple(name for name in chain if name not in lock)
    if not arm:
        raise FrameError(
            f"frame '{ee}' of '{path}' is not moved by any arm joint (it is fixed to the "
            "platform or a wheel); choose a frame on the arm's last link as ee=FRAME",
            parameter="ee",
        )
    kept = set(arm) | set(wheels) | set(lock)
    default = [model.names[j] for j in range(2, model.njoints) if model.names[j] not in kept]
    return arm, default


def _refuse_repaired_moving_bodies(
    model: pin.Model, joints: Iterable[str], repaired: Mapping[str, str]
) -> None:
    """Refuse a balanced inertia on the platform's own link or a body that a wheel or arm
    joint drives: there it matters to the dynamics the controllers and plants share."""
    root = link_of_joint(model, 1)
    if root in repaired:
        raise InertiaError(f"{repaired[root]} (link '{root}' is the platform itself)")
    for name in joints:
        link = link_of_joint(model, model.getJointId(name))
        if link in repaired:
            raise InertiaError(
                f"{repaired[link]} (link '{link}' is the body that joint '{name}' drives, so "
                "its inertia matters to the task)"
            )


def link_of_joint(model: pin.Model, joint: int) -> str:
    """Return the name of the link that joint ``joint`` moves (its first body frame)."""
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == joint:
            return frame.name
    return model.names[joint]


def load_robot_urdf(
    path: str | os.PathLike[str],
    wheels: tuple[str, str],
    ee: str | None = None,
    lock: Iterable[str] = (),
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
    wheel_radius: float | None = None,
    task: Task = "translational",
    track: float | None = None,
    xacro_args: Mapping[str, str] | None = None,
) -> MobileManipulator:
    """Return the mobile manipulator of one URDF whose root link is the platform.

    :param path: URDF or xacro file; the planar base motion is added as the root joint.
    :param wheels: (right, left) driving-wheel joints (swapped ones are put right and noted).
    :param ee: end-effector frame (default: :func:`default_ee_frame`, noted).
    :param lock: joints to lock at neutral besides the default ones (e.g. extra wheels).
    :param package_dirs: {package: folder} for ``package://`` meshes.
    :param wheel_radius: wheel radius [m] (default: read from the wheels' tread).
    :param track: 2b, the distance between the treads [m] (default: from the geometry).
    :param xacro_args: values of a xacro file's arguments.
    :param task: rows of the end effector's Jacobian that define the manipulability.
    :raises ModelError: with a message naming the file, joint or frame and the fix.
    """
    path, lock = Path(path), tuple(dict.fromkeys(lock))
    frictionless: set[str] = set()

    def edit(root):
        frictionless.update(frictionless_links(root))
        return read_as_real_base(root, wheels)

    models = load_urdf_models(
        path, pin.JointModelPlanar(), package_dirs, xacro_args, edit=edit, repair=True
    )
    model, notes = models.model, list(models.notes)
    fixed = set(models.fixed_joints)
    _check_joint_names(model, wheels, "wheel joint", path, fixed)
    if len(set(wheels)) != 2:
        raise JointError(
            f"the right and the left driving wheel are the same joint '{wheels[0]}'; give the "
            "two wheel joints of the axle",
            parameter="wheels",
        )
    _check_joint_names(model, lock, "joint to lock", path, fixed)
    if set(lock) & set(wheels):
        raise JointError(f"the driving wheels {', '.join(wheels)} cannot be locked")
    check_named_wheels(model, wheels, f"'{path}'", (models.collision, models.visual))
    geometries = (models.collision, models.visual)
    _refuse_other_bases(model, wheels, lock, path, notes, geometries, frictionless)
    if ee is None:
        ee, rule = default_ee_frame(model, wheels)
        notes.append(f"note: end effector '{ee}' ({rule}); give another with ee=FRAME")
    arm, default = _split_joints(model, ee, tuple(wheels), lock, path)
    _refuse_repaired_moving_bodies(model, (*wheels, *arm), models.repaired)
    if default:
        notes.append(
            f"note: locked at neutral (neither wheels nor on the chain to '{ee}'): "
            + ", ".join(default)
        )
    if lock:
        notes.append("note: locked as asked: " + ", ".join(lock))
    ids = [model.getJointId(name) for name in (*default, *lock)]
    if ids:
        model, (collision, visual) = pin.buildReducedModel(
            model, [models.collision, models.visual], ids, _lock_configuration(model)
        )
    else:
        collision, visual = models.collision, models.visual
    check_model_inertias(model, str(path))
    geometries = (collision, visual)
    axle = find_axle(model, geometries, tuple(wheels), wheel_radius, f"'{path}'", track)
    return MobileManipulator(
        model=model,
        collision_model=collision,
        visual_model=visual,
        source=str(path),
        arm_name=path.stem,
        right_wheel=axle.right,
        left_wheel=axle.left,
        wheel_radius=axle.radius,
        ee_frame=ee,
        guided_frame=ee,
        task=task,
        arm_joints=arm,
        manipulability_joints=len(arm),
        axle=axle,
        notes=tuple(notes) + axle.notes,
    )
