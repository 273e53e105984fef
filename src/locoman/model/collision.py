r"""Distances between the robot's collision geometry, the obstacles and its own links (Coal).

:class:`CollisionModel` adds the obstacles (:mod:`locoman.model.obstacles`) to a copy of
the robot's Pinocchio collision model, fixed to the world, and lists the pairs it
watches: every robot geometry against every obstacle, and the robot's own geometries
against each other except those on one body or on adjacent bodies, the pairs a SRDF
disables, and the pairs already touching in the preferred configuration (a generated
link overlaps its neighbour at the joint).  Coal gives each pair's signed distance
:math:`d`, its witness points :math:`p_1, p_2` and the normal :math:`n` from the first
geometry to the second (also when they penetrate, :math:`d < 0`), so that

.. math:: \dot d = n^T (\dot p_2 - \dot p_1)

with :math:`\dot p_i` the velocity of the body point at :math:`p_i`.  A geometry on a
wheel that the wheel's spin leaves unchanged (a cylinder on its axle) is fixed to the
platform instead: spinning does not move it.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from locoman.errors import ModelError

from .obstacle_bounds import ObstacleBounds
from .obstacles import Obstacle

OBSTACLE, SELF, PARTNER = 0, 1, 2
"""Kinds of pair: robot-obstacle, the robot's own links, the robot and another robot."""
GJK_TOLERANCE = 1e-10
"""Coal's GJK tolerance on the distances [m]."""


def obstacle_shape(obstacle: Obstacle) -> coal.ShapeBase:
    """Return the Coal shape of ``obstacle`` (centred at its origin, a cylinder along z)."""
    if obstacle.shape == "box":
        return coal.Box(*obstacle.size)
    if obstacle.shape == "cylinder":
        return coal.Cylinder(*obstacle.size)
    return coal.Sphere(obstacle.size[0])


def obstacle_placement(obstacle: Obstacle, t: float = 0.0) -> pin.SE3:
    """Return the obstacle's placement in the world at time ``t`` [s]."""
    c, s = np.cos(obstacle.yaw), np.sin(obstacle.yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(rotation, np.array(obstacle.center_at(t)))


@dataclass(frozen=True)
class Pair:
    """One watched pair: geometry indices, kind and, for an obstacle pair, which obstacle."""

    index: int
    """The pair's index in the geometry model."""
    first: int
    second: int
    kind: int
    obstacle: int = -1


class CollisionModel:
    """The robot's collision geometry with the obstacles, and the pairs watched.

    :param robot: the mobile manipulator (its ``collision_model`` and ``model``).
    :param obstacles: the world's obstacles.
    :param self_collision: watch the robot's own pairs too.
    :param srdf: a SRDF whose ``disable_collisions`` pairs are left out (link names as in
        the robot's frames, with or without the arm's prefix).
    :param preferred: the configuration q where self pairs closer than ``self_clearance``
        are left out (default: the neutral one).
    :param self_clearance: the distance [m] below which a self pair is left out there.
    :param partners: other robots (:class:`~locoman.model.partner_geometry.PartnerGeometry`),
        each a moving obstacle of its collision geometries, placed where it was last updated.
    """

    def __init__(
        self,
        robot,
        obstacles: Sequence[Obstacle] = (),
        self_collision: bool = True,
        srdf: str | Path | None = None,
        preferred: np.ndarray | None = None,
        self_clearance: float = 0.0,
        partners: Sequence = (),
    ) -> None:
        self.model = robot.model
        self.obstacles = tuple(obstacles)
        geometry = pin.GeometryModel()
        self.robot_geometries = [
            geometry.addGeometryObject(_fixed_to_platform(robot.model, obj))
            for obj in robot.collision_model.geometryObjects
        ]
        self.obstacle_geometries = [
            geometry.addGeometryObject(
                pin.GeometryObject(
                    f"obstacle_{k}_{o.name or o.shape}",
                    0,
                    obstacle_placement(o),
                    obstacle_shape(o),
                )  # fmt: skip
            )
            for k, o in enumerate(self.obstacles)
        ]
        self.geometry = geometry
        placed = zip(self.obstacle_geometries, self.obstacles, strict=True)
        self.moving = [(g, o) for g, o in placed if o.moving]
        pairs = [(a, b, OBSTACLE, k) for k, b in enumerate(self.obstacle_geometries)
                 for a in self.robot_geometries]  # fmt: skip
        if self_collision:
            disabled = _srdf_pairs(srdf) if srdf is not None else set()
            pairs += [(a, b, SELF, -1) for a, b in self._self_pairs(disabled)]
        self.partners = tuple(partners)
        self._partner_geometries = self._add_partners(geometry)
        pairs += [(a, g, PARTNER, k) for k, (g, _, _) in enumerate(self._partner_geometries)
                  for a in self.robot_geometries]  # fmt: skip
        for a, b, _, _ in pairs:
            geometry.addCollisionPair(pin.CollisionPair(a, b))
        self.data = pin.GeometryData(geometry)
        for request in self.data.distanceRequests:
            # Coal's default GJK tolerance (1e-6 m) makes the distance between two cylinders
            # noisy at the scale of one control period's motion
            request.gjk_tolerance = GJK_TOLERANCE
            _without_cached_guess(request)
        self.pairs = [Pair(i, a, b, kind, k) for i, (a, b, kind, k) in enumerate(pairs)]
        self._radius, center = _bounds(geometry)
        self._local_center = center
        objects = geometry.geometryObjects
        joints = [objects[g].parentJoint for g in self.robot_geometries]
        self._robot_centers = [  # per joint: its geometries and their centres in its frame
            (j, np.array([g for g, jg in enumerate(joints) if jg == j]),
             np.array([objects[g].placement.act(center[g]) for g, jg in enumerate(joints)
                       if jg == j]).T)
            for j in sorted(set(joints))
        ]  # fmt: skip
        self._robot_radius = self._radius[self.robot_geometries]
        self._centers_buffer = np.empty((len(self.robot_geometries), 3))
        self._bounds = ObstacleBounds(self.obstacles)
        self._data: pin.Data | None = None
        self._time = 0.0
        self._index_pairs()
        if self_collision:
            self._drop_touching(preferred, self_clearance)

    def _self_pairs(self, disabled: set[frozenset[str]]) -> list[tuple[int, int]]:
        """Return the robot's own pairs on distinct, non-adjacent bodies, SRDF-enabled."""
        objects = self.geometry.geometryObjects
        parents = self.model.parents
        pairs = []
        for i, a in enumerate(self.robot_geometries):
            for b in self.robot_geometries[i + 1 :]:
                ja, jb = objects[a].parentJoint, objects[b].parentJoint
                if ja == jb or parents[ja] == jb or parents[jb] == ja:
                    continue
                links = {_link(self.model, objects[a]), _link(self.model, objects[b])}
                if any(links == pair or _unprefixed(links) == pair for pair in disabled):
                    continue
                pairs.append((a, b))
        return pairs

    def _drop_touching(self, preferred: np.ndarray | None, clearance: float) -> None:
        """Leave out the self pairs closer than ``clearance`` in the preferred configuration."""
        q = pin.neutral(self.model) if preferred is None else preferred
        data = self.model.createData()
        pin.forwardKinematics(self.model, data, q)
        self.place(data)
        keep = []
        for pair in self.pairs:
            if pair.kind == SELF:
                if (
                    pin.computeDistance(self.geometry, self.data, pair.index).min_distance
                    <= clearance
                ):
                    continue
            keep.append(pair)
        self.pairs = keep
        self._index_pairs()

    def _index_pairs(self) -> None:
        """Index the pairs' kinds and their self pairs' geometries (robot geometries
        come first in the geometry model, obstacle pairs first in :attr:`pairs`)."""
        self.kinds = np.array([p.kind for p in self.pairs], dtype=int)
        own = [p for p in self.pairs if p.kind == SELF]
        self._self_first = np.array([p.first for p in own], dtype=int)
        self._self_second = np.array([p.second for p in own], dtype=int)
        self._self_reach = self._radius[self._self_first] + self._radius[self._self_second]
        theirs = [p for p in self.pairs if p.kind == PARTNER]
        self._partner_first = np.array([p.first for p in theirs], dtype=int)
        self._partner_second = np.array([p.obstacle for p in theirs], dtype=int)
        self._partner_reach = (
            self._radius[self._partner_first]
            + self._radius[[self._partner_geometries[k][0] for k in self._partner_second]]
        )

    def _add_partners(self, geometry: pin.GeometryModel) -> list:
        """Add each partner's geometries, fixed to the world (placed by :meth:`place`);
        return (geometry index, partner, the geometry's index in the partner's model)."""
        added = []
        for partner in self.partners:
            for index, obj in enumerate(partner.objects):
                copy = pin.GeometryObject(f"{partner.name}/{obj.name}", 0, pin.SE3.Identity(),
                                          obj.geometry.clone())  # fmt: skip
                added.append((geometry.addGeometryObject(copy), partner, index))
        return added

    def place(self, data: pin.Data, t: float = 0.0) -> None:
        """Place every geometry for the joint placements in ``data`` (``oMi``) at time ``t``."""
        pin.updateGeometryPlacements(self.model, data, self.geometry, self.data)
        for g, obstacle in self.moving:
            self.data.oMg[g] = obstacle_placement(obstacle, t)
        for g, partner, index in self._partner_geometries:
            self.data.oMg[g] = partner.placement(index)
        self._data, self._time = data, t

    def candidates(self, influence: float | np.ndarray) -> np.ndarray:
        """Return the positions in :attr:`pairs` that may come within ``influence`` [m]
        (one for all, or one per pair) after :meth:`place`: the others are surely farther.
        """
        return np.flatnonzero(self.lower_bounds() < influence)

    def lower_bounds(self) -> np.ndarray:
        """Return, for each pair in :attr:`pairs` (same order), a distance [m] its geometries
        are surely not closer than, after :meth:`place`.

        The bound is the distance from each robot geometry's bounding sphere to the
        obstacle (closed form, :class:`~locoman.model.obstacle_bounds.ObstacleBounds`), or
        to the other geometry's bounding sphere.
        """
        centers = self._centers_buffer
        oMi = self._data.oMi
        for joint, rows, local in self._robot_centers:
            placement = oMi[joint]
            centers[rows] = (placement.rotation.dot(local)).T + placement.translation
        gaps = [(self._bounds.distances(centers, self._time) - self._robot_radius).reshape(-1)]
        if len(self._self_first):
            between = centers[self._self_first] - centers[self._self_second]
            gaps.append(np.sqrt(np.einsum("ij,ij->i", between, between)) - self._self_reach)
        if len(self._partner_first):
            placed = self.data.oMg
            theirs = np.array([placed[g].act(self._local_center[g]) for g, _, _ in
                               self._partner_geometries])  # fmt: skip
            between = centers[self._partner_first] - theirs[self._partner_second]
            gaps.append(np.sqrt(np.einsum("ij,ij->i", between, between)) - self._partner_reach)
        return np.concatenate(gaps)

    def distance(self, position: int) -> coal.DistanceResult:
        """Return Coal's result for the pair at ``position`` in :attr:`pairs` (after place)."""
        return pin.computeDistance(self.geometry, self.data, self.pairs[position].index)

    def second_velocity(self, position: int, point) -> np.ndarray:
        """Return the velocity [m/s] of the world point ``point`` [m] on the second geometry
        of the obstacle or partner pair at ``position`` in :attr:`pairs`."""
        pair = self.pairs[position]
        if pair.kind == PARTNER:
            _, partner, index = self._partner_geometries[pair.obstacle]
            return partner.point_velocity(index, point)
        return np.asarray(self.obstacles[pair.obstacle].velocity)

    def minimum_distances(self, data: pin.Data, t: float = 0.0) -> tuple[float, float]:
        """Return the smallest (robot-obstacle, self) distances [m] (inf without such pairs)."""
        self.place(data, t)
        best = [np.inf, np.inf, np.inf]
        for position, pair in enumerate(self.pairs):
            d = self.distance(position).min_distance
            best[pair.kind] = min(best[pair.kind], d)
        return best[0], best[1]


def _without_cached_guess(request: coal.DistanceRequest) -> None:
    """Start GJK from its default guess at every call: with the guess cached from the last
    call (Pinocchio's default), witness points on touching flat faces (a set, not a point)
    depend on which calls came before, by millimetres; the distance itself does not."""
    with warnings.catch_warnings():  # the switch Coal 3.0 reads (deprecated in favour of the guess)
        warnings.simplefilter("ignore", DeprecationWarning)
        request.enable_cached_gjk_guess = False
    request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess


def _bounds(geometry: pin.GeometryModel) -> tuple[np.ndarray, np.ndarray]:
    """Return each geometry's bounding-sphere radius and centre in the geometry's frame."""
    radius, center = [], []
    for obj in geometry.geometryObjects:
        shape = obj.geometry
        shape.computeLocalAABB()
        radius.append(shape.aabb_radius)
        center.append(np.array(shape.aabb_center))
    return np.array(radius), center


def _axis(joint) -> np.ndarray | None:
    """Return a revolute joint's axis in its own frame, None for other joints."""
    name = joint.shortname()
    if name.startswith("JointModelR") and name[-1] in "XYZ":
        return np.eye(3)["XYZ".index(name[-1])]
    axis = getattr(joint, "axis", None)
    return None if axis is None else np.asarray(axis, dtype=float)


def _fixed_to_platform(model: pin.Model, obj: pin.GeometryObject) -> pin.GeometryObject:
    """Return ``obj``, moved onto its joint's parent when the joint's rotation leaves it as is.

    That holds for a sphere centred on the axis and a cylinder whose axis is the joint's
    (a wheel); the witness points then move with the platform, not with the spin.
    """
    obj = obj.copy()
    joint = obj.parentJoint
    axis = _axis(model.joints[joint]) if joint > 0 else None
    if axis is None or model.parents[joint] != 1:
        return obj
    center = obj.placement.translation
    on_axis = np.linalg.norm(np.cross(center, axis)) < 1e-9
    shape = obj.geometry
    symmetric = isinstance(shape, coal.Sphere) or (
        isinstance(shape, coal.Cylinder)
        and np.linalg.norm(np.cross(obj.placement.rotation[:, 2], axis)) < 1e-9
    )
    if on_axis and symmetric:
        obj.placement = model.jointPlacements[joint] * obj.placement
        obj.parentJoint = model.parents[joint]
    return obj


def _link(model: pin.Model, obj: pin.GeometryObject) -> str:
    return model.frames[obj.parentFrame].name


def _unprefixed(links: set[str]) -> set[str]:
    return {name.rsplit("/", 1)[-1] for name in links}


def shipped_srdf(robot) -> Path | None:
    """Return the SRDF an example-robot-data arm ships with (None for other robots)."""
    prefix = "example-robot-data:"
    if not robot.source.startswith(prefix):
        return None
    from example_robot_data import getModelPath
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS.get(robot.source[len(prefix) :])
    if loader is None or not loader.srdf_filename:
        return None
    relative = Path(loader.path) / loader.srdf_subpath / loader.srdf_filename
    path = Path(getModelPath(str(relative))) / relative
    return path if path.is_file() else None


def _srdf_pairs(path: str | Path) -> set[frozenset[str]]:
    """Return the link pairs of a SRDF's ``disable_collisions`` elements."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"SRDF {path}: cannot be read ({exc})") from None
    return {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}
