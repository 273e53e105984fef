"""The two driving wheels of a differential drive, read and checked from a loaded model.

:func:`find_axle` reads each wheel's centre and radius from its geometry (a
collision cylinder or sphere, else a collision or visual mesh's round tread:
its points of largest radius about the axle, which touch the floor at any wheel
angle; a mesh without one, like a block, is not measured), checks that the two wheels
share one horizontal axle along the platform's y axis within
:data:`AXIS_TOLERANCE` and :data:`CENTRE_TOLERANCE`, puts the right wheel first
(y < 0) and returns the axle made exactly coaxial, with what it measured.
:func:`other_wheels` finds further wheel-like joints (a third driven wheel,
mecanum rollers) that make a base something other than a differential drive.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from locoman.errors import JointError, ModelError

from .joints import joint_motion

AXIS_TOLERANCE = 1e-4
"""[rad] Largest angle between the wheel axles, or of the axle to the platform's y axis."""

CENTRE_TOLERANCE = 1e-4
"""[m] Largest offset of a wheel centre from the common axle, or difference of radii."""

FLOOR_REACH = 0.02
"""[m] A further wheel's geometry reaches this close to the robot's lowest point."""

MIN_WHEEL_RANGE = 2000.0 * np.pi
"""[rad] A revolute wheel must be free for 1000 turns; finite limits make it no wheel."""

_EY = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class WheelGeometry:
    """A wheel's centre on its axle [m, joint frame], its radius [m] and where they came from."""

    centre: np.ndarray
    radius: float | None
    source: str
    passed: tuple[str, ...] = ()
    """Meshes tried first and not measured, and why."""
    outside: float = 0.0
    """[m] How far a visual tread lies beyond the wheel's collision geometry along the axle
    (0: within it, or no collision geometry)."""
    span: tuple[float, float] = (0.0, 0.0)
    """[m] The tread's extent along the axle, from the joint origin."""


@dataclass(frozen=True)
class Axle:
    """The driving wheels as the constraints use them: exactly coaxial, right wheel first."""

    right: str
    left: str
    radius: float
    centres: tuple[np.ndarray, np.ndarray]
    """Wheel centres in each wheel joint's frame [m], moved onto the common axle."""
    axes: tuple[np.ndarray, np.ndarray]
    """Wheel axles in each wheel joint's frame, exactly along the platform's +-y."""
    track: float
    """2b: distance between the wheel centres [m]."""
    misalignment: float
    """Largest measured angle: between the axles, axle to horizontal, axle to y [rad]."""
    offset: float
    """Largest measured distance of a wheel centre from the common axle [m]."""
    sources: tuple[str, str]
    notes: tuple[str, ...] = field(default=())


TREAD_BAND = 0.01
"""A mesh's tread: its points within this fraction of the largest radius about the axle."""

TREAD_AGREEMENT = 1e-3
"""[m] A visual tread may reach this far beyond the wheel's collision geometry along the
axle; farther, the two geometries disagree where the wheel is and the track is asked for."""

TREAD_SECTORS = 12
"""A tread is round when its points are found in every one of this many sectors around
the axle (30 degrees each); a block's corners are found in four."""


def _tread(
    obj: pin.GeometryObject, axis: np.ndarray
) -> tuple[np.ndarray, float, tuple[float, float]] | str:
    """Return (tread centre, tread radius, its extent along the axle) of a mesh wheel, or
    why it has no round tread.

    The tread is where the wheel touches the floor whatever its angle: the points of
    largest radius about the axle, all the way round.  Its centre is the middle of those
    points along the axle (a hub or motor beside the tread does not move it).
    """
    vertices = np.asarray(obj.geometry.vertices(), dtype=float)
    points = vertices @ obj.placement.rotation.T + obj.placement.translation
    along = points @ axis
    radial = points - np.outer(along, axis)
    distance = np.linalg.norm(radial, axis=1)
    largest = float(distance.max())
    tread = distance >= (1.0 - TREAD_BAND) * largest
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    angles = np.arctan2(radial[tread] @ np.cross(axis, e1), radial[tread] @ e1)
    sectors = np.unique(np.floor((angles + np.pi) / (2.0 * np.pi) * TREAD_SECTORS) % TREAD_SECTORS)
    if len(sectors) < TREAD_SECTORS:
        return (
            f"its largest radius {largest:.4g} m is reached in {len(sectors)} of "
            f"{TREAD_SECTORS} directions around the axle, not all round (a block's corners?)"
        )
    span = (float(along[tread].min()), float(along[tread].max()))
    return axis * 0.5 * (span[0] + span[1]), largest, span


def _geometry_of(obj: pin.GeometryObject, axis: np.ndarray) -> WheelGeometry | str | None:
    shape, centre = obj.geometry, np.array(obj.placement.translation)
    if isinstance(shape, coal.Cylinder):
        along = obj.placement.rotation[:, 2]
        if np.linalg.norm(np.cross(along, axis)) <= AXIS_TOLERANCE:
            return WheelGeometry(centre, float(shape.radius), "cylinder")
        return None
    if isinstance(shape, coal.Sphere):
        return WheelGeometry(centre, float(shape.radius), "sphere")
    if isinstance(shape, coal.BVHModelBase) and shape.num_vertices > 0:
        tread = _tread(obj, axis)
        if isinstance(tread, str):
            return tread
        return WheelGeometry(tread[0], tread[1], "mesh tread", span=tread[2])
    return None


def wheel_geometry(
    model: pin.Model,
    geometries: tuple[pin.GeometryModel, pin.GeometryModel],
    jid: int,
    axis: np.ndarray,
) -> WheelGeometry:
    """Return the wheel's centre and radius from its collision, then visual, geometry.

    Shapes attached to the wheel joint are tried in order: cylinder along the axle,
    sphere, mesh with a round tread (:func:`_tread`).  Without any, the centre is the
    joint origin and the radius unknown; ``source`` says so, and why a mesh was not taken.
    """
    passed = []
    for kind, geometry in zip(("collision", "visual"), geometries, strict=True):
        for obj in geometry.geometryObjects:
            if obj.parentJoint != jid:
                continue
            found = _geometry_of(obj, axis)
            if isinstance(found, str):
                passed.append(f"{kind} mesh '{obj.name}': {found}")
            elif found is not None:
                source = f"{kind} {found.source}"
                outside = _beyond_collision(geometries[0], jid, axis, found) if passed else 0.0
                return WheelGeometry(
                    found.centre, found.radius, source, tuple(passed), outside, found.span
                )
    return WheelGeometry(np.zeros(3), None, "; ".join(passed) or "joint origin")


def _beyond_collision(
    collision: pin.GeometryModel, jid: int, axis: np.ndarray, tread: WheelGeometry
) -> float:
    """Return how far [m] a visual mesh's tread reaches beyond the extent along the axle of
    the wheel's collision meshes (the ones passed over, a block's), 0 if within it."""
    along = [np.asarray(o.geometry.vertices(), dtype=float) @ o.placement.rotation.T @ axis
             + o.placement.translation @ axis
             for o in collision.geometryObjects
             if o.parentJoint == jid and isinstance(o.geometry, coal.BVHModelBase)]  # fmt: skip
    if tread.source != "mesh tread" or not along:
        return 0.0
    low, high = min(a.min() for a in along), max(a.max() for a in along)
    return float(max(low - tread.span[0], tread.span[1] - high, 0.0))


def check_revolute_wheel(model: pin.Model, jid: int, name: str) -> None:
    """Return None if joint ``jid`` (named ``name``) turns about one axis, as a wheel does.

    :raises JointError: it has several degrees of freedom, or it slides.
    """
    if model.joints[jid].nv != 1:
        raise JointError(
            f"wheel joint '{name}' must have one degree of freedom", parameter="wheels"
        )
    kind = joint_motion(model, jid)[0]
    if kind != "revolute":
        raise JointError(
            f"wheel joint '{name}' is {kind}; a driving wheel must be a revolute or continuous "
            "joint",
            parameter="wheels",
        )


def check_wheel_joint(model: pin.Model, name: str) -> int:
    """Return the id of wheel joint ``name`` after checking it can be a driving wheel:
    one revolute degree of freedom without end, directly on the platform (joint 1)."""
    joints = [model.names[j] for j in range(2, model.njoints)]
    if not model.existJointName(name):
        raise JointError(f"no wheel joint '{name}' in the model; joints are: {', '.join(joints)}")
    jid = model.getJointId(name)
    if model.parents[jid] != 1:
        raise JointError(
            f"wheel joint '{name}' hangs on '{model.names[model.parents[jid]]}'; a driving wheel "
            "must be mounted directly on the platform (the root body)"
        )
    check_revolute_wheel(model, jid, name)
    joint = model.joints[jid]
    if joint.nq == 1:
        lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        if hi - lo < MIN_WHEEL_RANGE:
            raise JointError(
                f"wheel joint '{name}' has position limits [{lo:.4g}, {hi:.4g}] rad; a driving "
                'wheel turns without end: make it type="continuous" in the URDF'
            )
    return jid


def _misalignment(axes: list[np.ndarray]) -> tuple[float, np.ndarray]:
    a_r, a_l = axes
    a_l = a_l if a_r @ a_l >= 0.0 else -a_l
    between = float(np.arctan2(np.linalg.norm(np.cross(a_r, a_l)), a_r @ a_l))
    common = (a_r + a_l) / np.linalg.norm(a_r + a_l)
    common = common if common[1] >= 0.0 else -common
    to_y = float(np.arctan2(np.linalg.norm(np.cross(common, _EY)), common @ _EY))
    return max(between, to_y), common


def find_axle(
    model: pin.Model,
    geometries: tuple[pin.GeometryModel, pin.GeometryModel],
    wheels: tuple[str, str],
    radius: float | None = None,
    source: str = "the model",
    track: float | None = None,
) -> Axle:
    """Return the checked, exactly coaxial axle of ``wheels`` (given as right, left).

    :param radius: wheel radius [m]; default: read from the wheels' geometry.
    :param track: 2b, the distance between the wheels' treads [m]; default: from the
        geometry (the wheels then sit symmetric about the middle of the joint origins).
    :raises JointError: not wheels, not coaxial, not along y, or finite limits.
    :raises ModelError: the geometry does not tell radius or track and they are not given,
        or unequal radii.
    """
    ids = [check_wheel_joint(model, name) for name in wheels]
    placements = [model.jointPlacements[j] for j in ids]
    axes = [joint_motion(model, j)[1] for j in ids]
    found = [wheel_geometry(model, geometries, j, a) for j, a in zip(ids, axes, strict=True)]
    _refuse_unmeasured(wheels, found, radius, track, source)
    notes = [
        f"warning: wheel '{name}' has no cylinder, sphere or mesh: its centre is taken at the "
        "joint origin (the track may be wrong)"
        for name, g in zip(wheels, found, strict=True)
        if g.radius is None and track is None
    ]
    notes += [
        f"note: wheel '{name}' measured at its {g.source}, not its {skipped}"
        for name, g in zip(wheels, found, strict=True)
        for skipped in g.passed
    ]
    radius = _radius(wheels, found, radius, source)
    base_axes = [p.rotation @ a for p, a in zip(placements, axes, strict=True)]
    centres = [p.act(g.centre) for p, g in zip(placements, found, strict=True)]
    angle, common = _misalignment(base_axes)
    middle = 0.5 * (centres[0] + centres[1])
    offset = max(float(np.linalg.norm(np.cross(c - middle, common))) for c in centres)
    if angle > AXIS_TOLERANCE or offset > CENTRE_TOLERANCE:
        raise JointError(
            f"wheel joints '{wheels[0]}' and '{wheels[1]}' are not coaxial along the "
            f"platform's y axis: misalignment {angle:.3g} rad (tolerance {AXIS_TOLERANCE:g}), "
            f"centre offset {offset:.3g} m (tolerance {CENTRE_TOLERANCE:g}); a differential "
            "drive needs both driving wheels on one horizontal axle, x forward"
        )
    if centres[0][1] > centres[1][1]:
        notes.append(
            f"note: '{wheels[0]}' is on the left (y = {centres[0][1]:+.4f} m) and '{wheels[1]}' "
            "on the right: taken as right wheel first"
        )
        wheels, ids, placements, base_axes, found = (
            tuple(reversed(x)) for x in (wheels, ids, placements, base_axes, found)
        )
        centres.reverse()
    half = 0.5 * abs(centres[1][1] - centres[0][1]) if track is None else 0.5 * track
    ideal = [middle + s * half * _EY for s in (-1.0, 1.0)]
    signs = [1.0 if a[1] >= 0.0 else -1.0 for a in base_axes]
    notes += [
        f"note: wheel '{name}' turns about -y: a positive rate drives it backwards"
        for name, s in zip(wheels, signs, strict=True)
        if s < 0.0
    ]
    return Axle(
        right=wheels[0],
        left=wheels[1],
        radius=radius,
        centres=tuple(p.actInv(c) for p, c in zip(placements, ideal, strict=True)),
        axes=tuple(p.rotation.T @ (s * _EY) for p, s in zip(placements, signs, strict=True)),
        track=2.0 * half,
        misalignment=angle,
        offset=offset,
        sources=tuple(g.source for g in found),
        notes=tuple(notes),
    )


def _refuse_unmeasured(
    wheels: tuple[str, str],
    found: list[WheelGeometry],
    radius: float | None,
    track: float | None,
    source: str,
) -> None:
    """Refuse wheels whose geometry is ambiguous (a mesh without a round tread) unless the
    user gives both the radius and the track; check a given track."""
    if track is not None and not (np.isfinite(track) and track > 0.0):
        raise ModelError(f"track must be > 0 m, got {track!r}", parameter="track")
    unclear = [f"wheel '{n}': {g.source}" for n, g in zip(wheels, found, strict=True)
               if g.radius is None and g.source != "joint origin"]  # fmt: skip
    apart = [f"wheel '{n}': its visual mesh's tread ({1e3 * g.span[0]:+.1f} to "
             f"{1e3 * g.span[1]:+.1f} mm along the axle from the joint) reaches "
             f"{1e3 * g.outside:.1f} mm beyond its collision geometry"
             for n, g in zip(wheels, found, strict=True)
             if g.outside > TREAD_AGREEMENT]  # fmt: skip
    if apart and track is None:
        raise ModelError(
            f"cannot tell the track of {source}: {'; '.join(apart)}: the description's two "
            "geometries of the wheel disagree where it touches the floor; give the distance "
            "between the treads [m] as track=T",
            parameter="track",
        )
    if unclear and (radius is None or track is None):
        raise ModelError(
            f"cannot measure the wheels of {source} at their tread ({'; '.join(unclear)}); give "
            "the tread radius and the distance between the treads [m] as wheel_radius=R "
            "track=T",
            parameter="wheel_radius",
        )


def _radius(
    wheels: tuple[str, str], found: list[WheelGeometry], radius: float | None, source: str
) -> float:
    if radius is not None:
        if not (np.isfinite(radius) and radius > 0.0):
            raise ModelError(f"wheel radius must be > 0 m, got {radius!r}")
        return float(radius)
    radii = [g.radius for g in found]
    if any(r is None for r in radii):
        missing = [n for n, r in zip(wheels, radii, strict=True) if r is None]
        raise ModelError(
            f"cannot read the wheel radius from {source}: wheel(s) {', '.join(missing)} have no "
            "cylinder, sphere or mesh; give the radius and the track [m] as wheel_radius=R "
            "track=T",
            parameter="wheel_radius",
        )
    if abs(radii[0] - radii[1]) > CENTRE_TOLERANCE:
        raise ModelError(
            f"the wheels of {source} have different radii {radii[0]:.6g} m and {radii[1]:.6g} m; "
            "a differential drive needs equal wheels"
        )
    return float(0.5 * (radii[0] + radii[1]))


def _vertical(model: pin.Model, data: pin.Data, jid: int) -> bool:
    axis = data.oMi[jid].rotation @ joint_motion(model, jid)[1]
    return abs(axis[2]) > np.cos(np.radians(10.0))


def box_corners(shape) -> np.ndarray:
    """Return the (8, 3) corners [m] of a Coal shape's bounding box, in the shape's frame."""
    shape.computeLocalAABB()
    box = shape.aabb_local
    return np.array([[x, y, z] for x in (box.min_[0], box.max_[0])
                     for y in (box.min_[1], box.max_[1])
                     for z in (box.min_[2], box.max_[2])])  # fmt: skip


def _lowest_points(
    model: pin.Model, data: pin.Data, geometries: tuple[pin.GeometryModel, ...]
) -> dict[int, float]:
    """Return {joint: the lowest z [m] of the geometry it moves} at ``data``'s configuration
    (from each shape's bounding box: conservative, exact for a wheel's disk)."""
    lowest: dict[int, float] = {}
    for geometry in geometries:
        for obj in geometry.geometryObjects:
            corners = box_corners(obj.geometry)
            place = data.oMi[obj.parentJoint] * obj.placement
            z = float(np.min(corners @ place.rotation.T[:, 2] + place.translation[2]))
            lowest[obj.parentJoint] = min(z, lowest.get(obj.parentJoint, np.inf))
    return lowest


def other_wheels(
    model: pin.Model, wheels: tuple[str, str], geometries: tuple[pin.GeometryModel, ...] = ()
) -> dict[str, list[str]]:
    """Return the further wheels of a base, by kind: ``rollers`` (continuous joints on a
    wheel: mecanum or omni wheels), ``steered`` (wheels below a steering joint, a revolute
    about the vertical with limits: swerve or Ackermann) and ``fixed axle`` (wheels on the
    platform, a suspension or a leg: four-wheel or skid-steer).  A wheel below a continuous
    swivel is a passive caster and not returned; a named driving wheel may hang on a
    steering joint (it is locked straight).

    A wheel is a continuous joint whose axis is horizontal at the neutral configuration
    and that hangs on a wheel (a roller) or whose geometry, if it has any, reaches within
    :data:`FLOOR_REACH` of the robot's lowest point (an arm's roll joint does not).
    """
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    named = {model.getJointId(w) for w in wheels if model.existJointName(w)}
    lowest = _lowest_points(model, data, geometries)
    floor = min(lowest.values(), default=0.0)

    def on_floor(j: int) -> bool:  # a body without geometry may be a wheel: count it
        return lowest.get(j, floor) <= floor + FLOOR_REACH

    def wheel_like(j: int) -> bool:
        joint = model.joints[j]
        return joint.nq == 2 and joint.nv == 1 and not _vertical(model, data, j)

    found: dict[str, list[str]] = {"rollers": [], "steered": [], "fixed axle": []}
    for jid in range(2, model.njoints):
        if jid in named or not wheel_like(jid):
            continue
        ancestors = [a for a in model.supports[jid][:-1] if a > 1]
        if any(a in named or (wheel_like(a) and on_floor(a)) for a in ancestors):
            found["rollers"].append(model.names[jid])
            continue
        if not on_floor(jid):
            continue
        turns = [a for a in ancestors if model.joints[a].nv == 1 and _vertical(model, data, a)]
        if any(model.joints[a].nq == 2 for a in turns):
            continue  # a swivel caster
        kind = "steered" if turns else "fixed axle"
        found[kind].append(model.names[jid])
    return found
