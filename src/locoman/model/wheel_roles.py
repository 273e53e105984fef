"""What the joints a user names as driving wheels (or does not name) really are.

A differential drive rolls on two wheels fixed to the platform, each turning without
end about one horizontal axle.  Published descriptions name many other joints
``wheel``: the steering joint above a steered wheel (Dexmate Vega's ``R_wheel_j1``),
the wheel at the end of a leg (Centauro's ``j_wheel_1``, below five leg joints), a
caster's wheel on its swivel (PR2), a leg swinging on its motor (Minitaur); and some
bases roll on omni wheels that their files model as plain wheels (frictionless for the
simulator, TIAGo Pro; on axles across the others, Stretch 4).  These functions say so
first, before any later check gives a reason that is not the one that blocks (a
steering joint taken for a wheel makes the real wheel below it look like a roller).
:func:`describe_without_wheels` says what a description offers when no wheels were
named: the joints that could be wheels, or why it has none (an arm, legs).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from locoman.errors import JointError

from .joints import joint_motion
from .wheels import MIN_WHEEL_RANGE, box_corners, check_revolute_wheel

VERTICAL = np.cos(np.radians(10.0))
"""A joint axis within 10 degrees of the vertical turns about the vertical (steers)."""

MAX_WHEEL_MOUNT = 1
"""Moving joints a driving wheel may hang on between itself and the platform (a
steering joint, locked straight, or a suspension's slide); more, or a revolute about a
horizontal axis, are a leg, an arm or a swinging suspension that moves the wheel."""

LEG_DROP = 0.05
"""[m] A chain of joints whose far end lies this far below the root link at the
neutral configuration hangs down: a leg."""


def _world_axis(model: pin.Model, data: pin.Data, jid: int) -> np.ndarray:
    return data.oMi[jid].rotation @ joint_motion(model, jid)[1]


def _rolls(model: pin.Model, data: pin.Data, jid: int) -> bool:
    """Return whether joint ``jid`` could be a wheel: one rotation about a horizontal axis
    without end (continuous, a revolute free for :data:`~locoman.model.wheels.MIN_WHEEL_RANGE`,
    or a wheel-named revolute whose limits are absent, as on Centauro)."""
    joint = model.joints[jid]
    if joint.nv != 1 or joint_motion(model, jid)[0] != "revolute":
        return False
    if abs(_world_axis(model, data, jid)[2]) > VERTICAL:
        return False
    if joint.nq == 2:
        return True
    lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
    unset = lo == hi == 0.0 and "wheel" in model.names[jid].lower()
    return unset or hi - lo >= MIN_WHEEL_RANGE


def _neutral(model: pin.Model) -> pin.Data:
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    return data


def _carried(model: pin.Model, data: pin.Data, jid: int) -> bool:
    """Return whether joint ``jid`` hangs on the platform as a wheel may: directly, or on
    one steering joint (a revolute about the vertical) or one slide (a suspension)."""
    mounts = _mounts(model, jid)
    if len(mounts) > MAX_WHEEL_MOUNT:
        return False
    return all(joint_motion(model, a)[0] == "prismatic"
               or abs(_world_axis(model, data, a)[2]) > VERTICAL for a in mounts)  # fmt: skip


def _mounts(model: pin.Model, jid: int) -> list[int]:
    """Return the moving joints between the platform (joint 1) and joint ``jid``."""
    return [a for a in model.supports[jid][:-1] if a > 1]


OFF_AXLE = 0.3
"""A body whose geometry's middle lies off the joint axis by more than this fraction of
its reach from the axis swings about the joint (a leg, a flap); a wheel is centred on it."""


def _corners(obj: pin.GeometryObject) -> np.ndarray:
    """Return the corners of ``obj``'s bounding box in its joint's frame."""
    return box_corners(obj.geometry) @ obj.placement.rotation.T + obj.placement.translation


def _swings(model: pin.Model, geometries, jid: int) -> float | None:
    """Return how far the middle of what joint ``jid`` moves lies off its axis, as a
    fraction of its reach from the axis: the least over the geometry models (collision,
    visual) that give it a shape (None: none does)."""
    axis = joint_motion(model, jid)[1]
    found = []
    for geometry in geometries:
        shapes = [_corners(o) for o in geometry.geometryObjects if o.parentJoint == jid]
        if not shapes:
            continue
        points = np.vstack(shapes)
        across = points - np.outer(points @ axis, axis)
        middle = 0.5 * (across.min(axis=0) + across.max(axis=0))
        reach = float(np.max(np.linalg.norm(across, axis=1)))
        found.append(float(np.linalg.norm(middle)) / reach if reach > 0.0 else 0.0)
    return min(found) if found else None


def check_named_wheels(
    model: pin.Model, wheels: Iterable[str], source: str, geometries: tuple = ()
) -> None:
    """Refuse named wheels that are not wheels of a differential drive, in words that
    name what they are: a steering joint (naming the wheel it steers), a wheel at the
    end of a leg or a suspension (naming the joints it hangs on), a body that swings
    about the joint instead of rolling on it (``geometries``: collision, visual).

    :raises JointError: the first named joint that is not a platform's driving wheel.
    """
    data = _neutral(model)
    for name in wheels:
        jid = model.getJointId(name)
        check_revolute_wheel(model, jid, name)
        if abs(_world_axis(model, data, jid)[2]) > VERTICAL:
            below = [model.names[j] for j in range(jid + 1, model.njoints)
                     if jid in model.supports[j] and _rolls(model, data, j)]  # fmt: skip
            steers = f"; the wheel it steers is '{below[0]}'" if below else ""
            raise JointError(
                f"wheel joint '{name}' of {source} turns about the vertical: it is a steering "
                f"joint, not a wheel{steers}; name the joints the wheels roll on",
                parameter="wheels",
            )
        off = _swings(model, geometries, jid)
        if off is not None and off > OFF_AXLE:
            raise JointError(
                f"wheel joint '{name}' of {source} turns a body that lies off its axis (its "
                f"middle {off:.0%} of its reach from it): it swings like a leg or an arm, it "
                "does not roll; name the joints of the two driving wheels",
                parameter="wheels",
            )
        mounts = _mounts(model, jid)
        swivels = [a for a in mounts if model.joints[a].nq == 2
                   and abs(_world_axis(model, data, a)[2]) > VERTICAL]  # fmt: skip
        if swivels:
            raise JointError(
                f"wheel joint '{name}' of {source} turns on '{model.names[swivels[0]]}', a swivel "
                "without end about the vertical: it is a caster's wheel, and a base on casters "
                "(PR2's powered casters) is not a differential drive; name the two wheels that "
                "turn on the platform itself",
                parameter="wheels",
            )
        if not _carried(model, data, jid):
            many = "s" if len(mounts) > 1 else ""
            raise JointError(
                f"wheel joint '{name}' of {source} hangs on {len(mounts)} joint{many} "
                f"({', '.join(model.names[a] for a in mounts)}): a leg, an arm or a swinging "
                "suspension that moves the wheel, as on a wheel-legged robot; locoman drives "
                "differential-drive bases, whose two driving wheels turn on one axle fixed to "
                "the platform",
                parameter="wheels",
            )


def crossing_wheels(model: pin.Model, wheels: tuple[str, str], others: Iterable[str]) -> list[str]:
    """Return the wheels among ``others`` whose axle crosses the first driving wheel's (by
    more than 10 degrees): a rigid wheel there could not roll as the base drives, so they
    are omni wheels (Stretch 4's three wheels at 120 degrees)."""
    data = _neutral(model)
    axle = _world_axis(model, data, model.getJointId(wheels[0]))
    return [name for name in others
            if abs(_world_axis(model, data, model.getJointId(name)) @ axle) < VERTICAL]  # fmt: skip


def frictionless_links(root: ET.Element) -> set[str]:
    """Return the links whose Gazebo contact model in a parsed URDF ``root`` has a friction
    coefficient ``mu1`` or ``mu2`` of 0: how descriptions simulate mecanum and omni wheels
    without modelling their rollers (TIAGo Pro's), and frictionless casters."""
    links = set()
    for gazebo in root.iter("gazebo"):
        for tag in ("mu1", "mu2"):
            for element in gazebo.iter(tag):
                try:
                    if float((element.text or "").strip()) == 0.0:
                        links.add(gazebo.get("reference", ""))
                except ValueError:
                    continue
    return links


def _limbs(model: pin.Model, data: pin.Data) -> str:
    """Return what the chains of moving joints from the root link look like: legs (two or
    more hang down at the neutral configuration), arms, or single joints."""
    tops = [j for j in range(2, model.njoints) if model.parents[j] == 1]
    down, longest = 0, 0
    for top in tops:
        below = [j for j in range(top, model.njoints) if top in model.supports[j]]
        longest = max(longest, max(len(_mounts(model, j)) + 1 for j in below))
        if min(data.oMi[j].translation[2] for j in below) < -LEG_DROP:
            down += 1
    chains = f"{len(tops)} chain{'s' if len(tops) != 1 else ''} from the root link"
    if down >= 2:
        return f"{chains}, {down} of them hanging down: legs"
    if longest < 2:
        return f"{chains}: single joints"
    limbs = "limbs (legs, arms or fingers)" if len(tops) >= 4 else "arms or hands"
    return f"{chains}: {limbs}, no wheeled base"


def _count(n: int) -> str:
    return f"{n} joint{'s' if n != 1 else ''}"


def _carries_joints(model: pin.Model, data: pin.Data, jid: int) -> bool:
    """Return whether joint ``jid`` moves further joints that are not rollers (a leg's hip
    carries its knee; a wheel carries nothing, or its rollers: joints right on it that
    turn across its axis and carry nothing)."""
    axis = _world_axis(model, data, jid)
    for j in range(jid + 1, model.njoints):
        if model.joints[j].nv == 0 or jid not in model.supports[j]:
            continue
        leaf = not any(j in model.supports[k] for k in range(j + 1, model.njoints))
        across = abs(_world_axis(model, data, j) @ axis) < VERTICAL
        roller = model.parents[j] == jid and _rolls(model, data, j) and across and leaf
        if not roller:
            return True
    return False


def describe_without_wheels(model: pin.Model, source: str, fixed: Iterable[str] = ()) -> str:
    """Return the one-line reason a description loaded with no wheels named cannot run
    yet: the joints that could be its wheels (to name), or why it has none (``fixed``:
    the description's fixed joints, whose wheel-named ones are said).

    A joint could be a driving wheel when it turns without end about a horizontal axis,
    carries no further joints (but rollers) and hangs on at most one joint (a steering
    joint, a suspension) of the platform.
    """
    data = _neutral(model)
    moving = [j for j in range(2, model.njoints) if model.joints[j].nv > 0]
    wheels = [j for j in moving if _rolls(model, data, j) and not _carries_joints(model, data, j)]
    mounted = [model.names[j] for j in wheels if _carried(model, data, j)]
    if len(mounted) >= 2:
        return (
            f"{source} needs its driving wheels: wheels=(RIGHT, LEFT); its joints that turn "
            f"without end about a horizontal axis are {', '.join(mounted)}"
        )
    if len(mounted) == 1:
        what = (
            f"only one joint, '{mounted[0]}', turns without end about a horizontal axis on the "
            "platform; a differential drive has two"
        )
    elif wheels:
        what = (
            f"its end joints that turn without end about a horizontal axis, "
            f"{', '.join(model.names[j] for j in wheels)}, hang on legs, arms or suspensions "
            f"('{model.names[wheels[0]]}' on {_count(len(_mounts(model, wheels[0])))})"
        )
    elif not moving:
        what = "it has no moving joint (one rigid body)"
    else:
        what = (
            f"none of its {len(moving)} moving joints is a wheel on the platform, turning "
            f"without end about a horizontal axis (they form {_limbs(model, data)})"
        )
    named = [name for name in fixed if "wheel" in name.lower()]
    if named:
        what += f"; its wheel joints {', '.join(named)} are fixed joints"
    return (
        f"{source} has no driving wheels: {what}; locoman runs robots with their own "
        "differential-drive base (two wheel joints on one axle), and arms mounted on the "
        "LABMATE (arm=PATH)"
    )
