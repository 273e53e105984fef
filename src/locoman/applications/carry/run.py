"""Run a carrying scenario in the one loop and return its record: both robots and the object.

The world (:class:`~locoman.applications.carry.world.CarryWorld`) holds both robots and the
object; :func:`locoman.sim.loop.run_loop` steps each robot's plant/controller pair in turn
(each controller sees only its own robot's readings) and then the world once.  The grasps
that let go during the run are in the result's ``info["releases"]``.
"""

from __future__ import annotations

import numpy as np

from locoman.applications.carry.scenario import CarryParts
from locoman.applications.carry.world import ROBOT_CHANNELS, ROLES, WORLD_CHANNELS
from locoman.sim.loop import run_loop
from locoman.sim.record import SCHEMA, ArrayRecorder, SimulationResult, prismatic_joints
from locoman.sim.world_result import WorldResult


def internal_force(grasp_force: np.ndarray, object_axis: np.ndarray) -> np.ndarray:
    r"""Return the (N,) internal force along the object [N] (> 0: compression),
    :math:`f_{int} = \tfrac12 (f_m - f_s)\cdot e`, from the (N, 6) grasp forces (master's,
    slave's) and the (N, 3) unit axis e from the master's grasp to the slave's."""
    difference = grasp_force[:, :3] - grasp_force[:, 3:]
    return 0.5 * np.einsum("ij,ij->i", difference, object_axis)


def run_carry(parts: CarryParts) -> WorldResult:
    """Return the record of the carrying run ``parts`` from rest at their initial coordinates.

    :raises UnstableSimulationError: MuJoCo found the state unstable (a numerical failure,
        never an outcome of the run: the time and the settings are named).
    """
    loop = parts.loop
    recorders = [ArrayRecorder(loop.steps, robot.diagnostics.derive) for robot in loop.robots]
    world_recorder = ArrayRecorder(loop.steps, dict)
    wall = run_loop(loop, parts.initial, [*recorders, world_recorder])
    n = loop.samples
    time = np.arange(n) * loop.period
    robots = {}
    for role, robot, ref, recorder in zip(
        ROLES, parts.robots, parts.references, recorders, strict=True
    ):
        robots[role] = SimulationResult(
            time=time, series=recorder.series(n), reference=ref, w_max=ref.manipulability,
            info={"arm": robot.arm_name}, prismatic=prismatic_joints(robot),
            channels=SCHEMA + ROBOT_CHANNELS, obstacles=parts.scenario.scenario.obstacles,
        )  # fmt: skip
    series = world_recorder.series(n)
    series["internal_force"] = internal_force(series["grasp_force"], series["object_axis"])
    return WorldResult(
        time=time, robots=robots, series=series, channels=WORLD_CHANNELS, wall_time_s=wall,
        info={"application": "carry", "releases": tuple(parts.world.releases)},
    )  # fmt: skip
