"""MuJoCo's own contacts in the carrying world: between the two robots and with the obstacles.

Each robot's collision geometry goes onto its MuJoCo bodies as massless geoms
(:func:`~locoman.sim.plants.mujoco_obstacles.add_robot_geometry`) with contact bits that
let it touch the obstacles and the other robot, never its own links, the floor (the wheels
and casters keep theirs) or the carried object it holds: the master's geoms have
``contype = OBSTACLE | MASTER`` and ``conaffinity = SLAVE``, the slave's the mirror, and
MuJoCo collides two geoms when ``contype`` of one meets ``conaffinity`` of the other.  The
obstacles are :class:`~locoman.sim.plants.mujoco_obstacles.ObstacleScene`'s geoms.  The
counts are physics steps with a contact, an independent witness beside locoman's distances
(:mod:`locoman.applications.carry.clearance`).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from locoman.model.obstacles import Obstacle
from locoman.sim.plants.mujoco_obstacles import OBSTACLE_BIT, ObstacleScene, add_robot_geometry

ROBOT_BITS = (4, 8)
"""The contact bit of the master's and the slave's collision geoms."""
_NAME = "robot_collision"


class CarryContacts:
    """The robots' collision geoms and the obstacles in the carrying world, and their counts.

    :param obstacles: the world's obstacles.
    :param roles: the robots' name prefixes in the world (master's first).
    """

    def __init__(self, obstacles: Sequence[Obstacle], roles: Sequence[str]) -> None:
        self.scene = ObstacleScene(obstacles, None)
        self.roles = tuple(roles)
        self.left_out: list[str] = []
        """Robot geometries MuJoCo does not get."""
        self.robot_steps = 0
        """Physics steps with at least one contact between the two robots."""
        self.robot_deepest = 0.0
        """The deepest robot-robot penetration MuJoCo reported [m] (>= 0)."""
        self._role = np.zeros(0, dtype=int)

    def add_robot(self, spec: mujoco.MjSpec, k: int, robot) -> None:
        """Add robot ``k``'s (0: master) collision geoms to its own ``spec``."""
        mine, theirs = ROBOT_BITS[k], ROBOT_BITS[1 - k]
        missing = add_robot_geometry(spec, robot, OBSTACLE_BIT | mine, theirs, _NAME)
        self.left_out += [f"{self.roles[k]}/{name}" for name in missing]

    def add_obstacles(self, spec: mujoco.MjSpec) -> None:
        """Add the obstacles to the world's ``spec``."""
        self.scene.add_obstacles(spec)

    def attach(self, model: mujoco.MjModel) -> None:
        """Find the robots' collision geoms and the obstacles in the compiled ``model``."""
        self.scene.attach(model)
        self._role = np.full(model.ngeom, -1)
        """Each geom's robot (0: master, 1: slave) for a collision geom, else -1."""
        for k, role in enumerate(self.roles):
            prefix = f"{role}/{_NAME}_"
            for g in range(model.ngeom):
                if (model.geom(g).name or "").startswith(prefix):
                    self._role[g] = k

    def reset(self) -> None:
        """Zero the counts."""
        self.robot_steps, self.robot_deepest = 0, 0.0
        self.scene.contact_steps, self.scene.deepest = 0, 0.0

    def advance(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Count the last physics step's contacts; put the moving obstacles in place."""
        self.scene.advance(model, data)
        if not data.ncon:
            return
        role = self._role[data.contact.geom]  # vectorized: a loop cost ~1 ms a physics step
        between = (role[:, 0] >= 0) & (role[:, 1] >= 0) & (role[:, 0] != role[:, 1])
        if between.any():
            self.robot_steps += 1
            deepest = float(-data.contact.dist[between].min())
            self.robot_deepest = max(self.robot_deepest, deepest)

    def metrics(self) -> dict:
        """Return MuJoCo's counts (JSON-ready)."""
        return {
            "mujoco_robot_contact_steps": int(self.robot_steps),
            "mujoco_robot_max_penetration_m": float(self.robot_deepest),
            "mujoco_obstacle_contact_steps": int(self.scene.contact_steps),
            "mujoco_obstacle_max_penetration_m": float(self.scene.deepest),
            "mujoco_left_out": list(self.left_out),
        }
