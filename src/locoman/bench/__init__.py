"""Benchmarks (``locoman bench``): medians of the control step and of whole scenarios.

Timings on shared machines are noisy: every number is a median over repeats,
and ratios are formed from numbers measured in the same run.
"""

from __future__ import annotations

import platform
import statistics
import time

import numpy as np


def _paper_setup():
    from locoman.model.reference import reference_point
    from locoman.model.robot import load_robot
    from locoman.sim.paths import line_path
    from locoman.sim.scenario import start_of_path

    robot = load_robot("planar2")
    ref = reference_point(robot)
    return robot, ref, line_path(start_of_path(robot, ref, "guided"))


def bench_paper_step(repeats: int = 2000) -> dict:
    """Return the median time of one paper-law control step [us].

    The step is what the controller does every period: odometry, the measurement link's
    delay line, forward kinematics of the measured end point, the sliding polynomial fit,
    the outer loop and the linearizing law with its torques.  Readings come from a real
    run of the ``line`` scenario so the law sees moving inputs.
    """
    from locoman.control.signals import OperatorAction, SensorReading
    from locoman.sim.scenario import Scenario, build, run

    robot, ref, path = _paper_setup()
    scenario = Scenario(duration=repeats * 0.01)
    record = run(scenario, robot=robot, reference=ref, path=path)
    controller = build(scenario, robot=robot, reference=ref, path=path).loop.controller
    controller.reset(np.zeros(3))
    readings = [
        SensorReading(
            time=t, wheel_angles=record.platform[k, 3:], wheel_rates=record.wheel_rates[k],
            arm_positions=record.arm[k], arm_rates=record.arm_rates[k],
            pose=record.platform[k, :3],
        )
        for k, t in enumerate(record.time)
    ]  # fmt: skip
    actions = [OperatorAction(t, record.hand[k]) for k, t in enumerate(record.time)]
    times = []
    clock = time.perf_counter_ns
    for k, reading in enumerate(readings):
        t0 = clock()
        controller.step(reading.time, reading, actions[k])
        times.append(clock() - t0)
    return {"paper_step_us": statistics.median(times) / 1e3, "paper_steps": len(times)}


def median_wall(work, runs: int) -> float:
    """Return the median wall time of ``runs`` calls of ``work()`` [s]."""
    walls = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        walls.append(time.perf_counter() - start)
    return statistics.median(walls)


def bench_scenario(runs: int = 3, duration: float = 20.0) -> dict:
    """Return the median wall time of the 20 s ``line`` scenario and its real-time factor.

    The time is that of :func:`locoman.sim.scenario.run` with the robot already loaded:
    building the plant and controller, the loop, and the record with its diagnostics.
    """
    from locoman.sim.scenario import Scenario, run

    robot, ref, path = _paper_setup()
    scenario = Scenario(duration=duration)
    wall = median_wall(lambda: run(scenario, robot=robot, reference=ref, path=path), runs)
    return {
        "scenario_wall_s": wall,
        "scenario_realtime_factor": duration / wall,
        "scenario_runs": runs,
    }


def bench_qp_scenario(runs: int = 3, duration: float = 20.0) -> dict:
    """Return the median wall time of ``simulate --arm puma --controller qp`` (20 s, the full
    plant, every diagnostic) and its time per 10 ms period [us]."""
    from locoman.model.reference import reference_point
    from locoman.model.robot import load_robot
    from locoman.sim.scenario import run

    from .profile import _scenario

    robot = load_robot("puma")
    reference = reference_point(robot)
    scenario = _scenario("qp", duration)
    wall = median_wall(lambda: run(scenario, robot=robot, reference=reference), runs)
    periods = int(round(duration / scenario.loop.period))
    return {
        "qp_scenario_wall_s": wall,
        "qp_scenario_period_us": 1e6 * wall / periods,
        "qp_scenario_realtime_factor": duration / wall,
        "qp_scenario_runs": runs,
    }


TIMES_OVER_CAT = (
    "paper_step_us", "scenario_period_us", "qp_scenario_period_us", "mujoco_period_us",
    "qp_step_us", "qp_floor_us", "pink_step_us", "qp_step_pinocchio_us",
    "qp_step_assembly_us", "qp_step_solve_us", "qp_step_rest_us",
)  # fmt: skip
"""Times also given as multiples of ``compute_all_terms_us`` of the same run (``_over_cat``)."""


def derived_keys(results: dict) -> dict:
    """Return the periods of the real-time factors and every time over the yardstick."""
    out = {}
    for name, factor in (("scenario", "scenario_realtime_factor"),
                         ("mujoco", "mujoco_realtime_factor")):  # fmt: skip
        if results.get(factor):
            out[f"{name}_period_us"] = 1e4 / results[factor]  # 10 ms periods
    yardstick = results.get("compute_all_terms_us")
    if yardstick:
        merged = {**results, **out}
        for key in TIMES_OVER_CAT:
            if merged.get(key) is not None:
                out[f"{key}_over_cat"] = merged[key] / yardstick
    return out


def run_benchmarks(repeats: int = 2000, compile_time: bool = True) -> dict:
    """Return every benchmark number as one flat dict (``locoman bench --json``)."""
    results: dict = {"python": platform.python_version(), "machine": platform.machine()}
    if compile_time:
        from .compile_time import bench_compile_time

        results.update(bench_compile_time())
    results.update(bench_paper_step(repeats))
    results.update(bench_scenario())
    from .sweep import bench_sweep

    results.update(bench_sweep())
    from .mujoco_run import bench_mujoco_scenario

    results.update(bench_mujoco_scenario())
    results.update(bench_qp_scenario())
    try:
        from .qp_step import bench_qp_step
    except ImportError:
        results["qp"] = "not available"
    else:
        results.update(bench_qp_step(arm="puma", repeats=repeats))
        from .obstacle_step import bench_obstacle_step

        results.update(bench_obstacle_step(arm="puma", repeats=repeats))
    results.update(derived_keys(results))
    return results
