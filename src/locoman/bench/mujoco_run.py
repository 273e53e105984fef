"""Benchmark of the MuJoCo plant: the paper's line scenario with the operator pulling the arm."""

from __future__ import annotations

from . import median_wall


def bench_mujoco_scenario(runs: int = 3, duration: float = 20.0) -> dict:
    """Return the median wall time of the 20 s ``line`` scenario on the MuJoCo plant [s] and
    its real-time factor (target >= 20).

    Paper law, the operator pulling the planar arm (gravity compensation only), 1 ms
    physics steps, every diagnostic recorded; the robot is loaded once, the MuJoCo model
    is built inside each timed run.
    """
    from locoman.model.reference import reference_point
    from locoman.model.robot import load_robot
    from locoman.sim.scenario import PlantSettings, Scenario, run

    robot = load_robot("planar2")
    reference = reference_point(robot)
    scenario = Scenario(duration=duration, plant=PlantSettings(kind="mujoco", operator="pull"))
    wall = median_wall(lambda: run(scenario, robot=robot, reference=reference), runs)
    return {
        "mujoco_wall_s": wall,
        "mujoco_realtime_factor": duration / wall,
        "mujoco_runs": runs,
    }
