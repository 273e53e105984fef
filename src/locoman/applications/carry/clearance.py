"""How close the two carrying robots came to each other and to the obstacles (Coal, after the run).

:class:`PairClearance` places both robots' collision geometries (platform, wheels, casters
and arm, :class:`~locoman.model.collision.CollisionModel`) at recorded coordinates and
returns the smallest distance between the two robots and from either robot to the world's
obstacles.  It is built on the robots' models, not on the controllers' collision models,
and scores a run whatever its controllers were (the paper's law knows neither the partner
nor the obstacles).  MuJoCo's own contacts are counted separately, in the world
(:class:`~locoman.applications.carry.contacts.CarryContacts`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from locoman.errors import ParameterError
from locoman.model.collision import OBSTACLE, PARTNER, CollisionModel
from locoman.model.obstacles import Obstacle
from locoman.model.partner_geometry import PartnerGeometry


class PairClearance:
    """Distances between the master, the slave and the obstacles at given coordinates.

    :param robots: the master and the slave.
    :param obstacles: the world's obstacles.
    """

    def __init__(self, robots, obstacles: Sequence[Obstacle] = ()) -> None:
        self.robots = robots
        self.partner = PartnerGeometry(robots[1], "slave")
        self.models = (
            CollisionModel(robots[0], obstacles, self_collision=False, partners=(self.partner,)),
            CollisionModel(robots[1], obstacles, self_collision=False),
        )
        self._data = [r.model.createData() for r in robots]
        self._closest = 0  # the robots' closest pair at the last distances()

    def distances(self, thetas: Sequence[np.ndarray], t: float = 0.0) -> tuple[float, float]:
        """Return the smallest (robot-robot, robot-obstacle) distance [m] for the master's and
        the slave's coordinates ``thetas`` at time ``t`` [s] (inf: no obstacles).

        Pairs are measured in the order of their closed-form lower bounds
        (:meth:`~locoman.model.collision.CollisionModel.lower_bounds`), and a pair whose bound
        is no smaller than the closest distance of its kind found so far is not measured: the
        minimum is exact, and two robots with meshes cost a few Coal calls, not every pair.
        """
        robots = self.robots
        self.partner.update_coordinates(thetas[1], np.zeros(robots[1].model.nv))
        best = {PARTNER: np.inf, OBSTACLE: np.inf}
        for robot, data, model, theta in zip(robots, self._data, self.models, thetas, strict=True):
            pin.forwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
            model.place(data, t)
            bounds = model.lower_bounds()
            for position in np.argsort(bounds, kind="stable"):
                kind = model.pairs[position].kind
                if bounds[position] >= best[kind]:
                    continue
                distance = model.distance(position).min_distance
                if distance < best[kind]:
                    best[kind] = distance
                    if kind == PARTNER:
                        self._closest = position
        return best[PARTNER], best[OBSTACLE]

    def closest_points(self, thetas: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Return the witness points [m] (on the master, on the slave) of the two robots'
        closest pair at ``thetas``."""
        self.distances(thetas)
        result = self.models[0].distance(self._closest)
        return np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2())


def recorded_coordinates(robot, record, k: int) -> np.ndarray:
    """Return the robot's coordinates theta (x, y, phi, wheels, arm) at sample ``k`` of its
    record."""
    theta = np.zeros(robot.model.nv)
    theta[:3] = record.platform[k, :3]
    theta[robot.constraints.wheel_v] = record.platform[k, 3:5]
    theta[robot.arm_v] = record.arm[k]
    return theta


def clearance_series(robots, result, obstacles: Sequence[Obstacle] = ()) -> np.ndarray:
    """Return (n, 2): each sample's smallest robot-robot and robot-obstacle distance [m]."""
    clearance = PairClearance(robots, obstacles)
    records = (result.robots["master"], result.robots["slave"])
    out = np.empty((len(result.time), 2))
    for k, t in enumerate(result.time):
        thetas = [recorded_coordinates(r, rec, k) for r, rec in zip(robots, records, strict=True)]
        out[k] = clearance.distances(thetas, float(t))
    return out


def closest_approach(robots, result, distances: np.ndarray) -> tuple[int, float, np.ndarray]:
    """Return the sample where the robots came closest, that distance [m] and the (2, 3)
    witness points (master's, slave's) there."""
    k = int(np.argmin(distances[:, 0]))
    records = (result.robots["master"], result.robots["slave"])
    thetas = [recorded_coordinates(r, rec, k) for r, rec in zip(robots, records, strict=True)]
    return k, float(distances[k, 0]), np.array(PairClearance(robots).closest_points(thetas))


def clearance_metrics(distances: np.ndarray, margin: float, period: float) -> dict:
    """Return the clearance scores (JSON-ready) of the (n, 2) ``distances`` of a run.

    ``collision_count``: samples where the robots, or a robot and an obstacle, touch or
    penetrate (distance <= 0, locoman's geometry); ``time_within_margin_s``: time either
    distance was below ``margin`` [m] (the QP's).
    """
    robot, obstacle = distances[:, 0], distances[:, 1]
    closest = np.minimum(robot, obstacle)
    return {
        "min_robot_distance_m": float(robot.min()),
        "min_obstacle_distance_m": float(obstacle.min()) if np.isfinite(obstacle.min()) else None,
        "collision_count": int(np.sum(closest <= 0.0)),
        "time_within_margin_s": float(np.sum(closest < margin) * period),
        "obstacle_margin_m": float(margin),
    }


def check_start_clearance(robots, thetas, obstacles: Sequence[Obstacle], bound: float) -> None:
    """Refuse obstacles within ``bound`` [m] of either robot where it starts (the QP's margin:
    its barrier holds only from outside; 0 for the paper's law: touching).

    :raises ParameterError: the distance and the bound are named.
    """
    if not obstacles:
        return
    _, gap = PairClearance(robots, obstacles).distances(thetas)
    if gap <= bound:
        raise ParameterError(
            f"an obstacle is {gap:.3g} m from a carrying robot where it starts (at most "
            f"{bound:g} m: {'inside the QP margin' if bound > 0 else 'touching'}): move the "
            "obstacles away from the start"
        )
