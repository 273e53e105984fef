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
    from locoman.sim.simulation import initial_hand_position

    robot = load_robot("planar2")
    ref = reference_point(robot)
    return robot, ref, line_path(initial_hand_position(robot, ref))


def bench_paper_step(repeats: int = 2000) -> dict:
    """Return the median time of one paper-law control step [us].

    The step is what the controller does every period: take the sensor reading
    through the delay line, forward kinematics of the measured end point, the
    sliding polynomial fit, and the linearizing law with its torques.  States
    come from a real run of the ``line`` scenario so the law sees moving inputs.
    """
    from locoman.sim.simulation import (
        PaperController,
        SimulationSettings,
        platform_dynamics_for,
        simulate,
    )

    robot, ref, path = _paper_setup()
    settings = SimulationSettings()
    run = simulate(robot, path, duration=repeats * settings.period, reference=ref)
    dyn = platform_dynamics_for(robot)
    controller = PaperController(robot, dyn, ref, settings, path)
    right, left = dyn.constraints.wheel_v
    states = []
    for k in range(len(run.time)):
        theta = np.zeros(5)
        theta[[0, 1, 2]] = run.platform[k, :3]
        theta[[right, left]] = run.platform[k, 3:]
        reading = np.concatenate([run.platform[k, :3], run.arm[k]])
        states.append((dyn.configuration(theta), run.wheel_rates[k].copy(), reading))
    times = []
    clock = time.perf_counter_ns
    for k, (q, nu, reading) in enumerate(states):
        t0 = clock()
        controller.step(k * settings.period, q, nu, reading)
        times.append(clock() - t0)
    return {"paper_step_us": statistics.median(times) / 1e3, "paper_steps": len(times)}


def bench_scenario(runs: int = 3, duration: float = 20.0) -> dict:
    """Return the median wall time of the 20 s ``line`` scenario and its real-time factor."""
    from locoman.sim.simulation import simulate

    robot, ref, path = _paper_setup()
    walls = []
    for _ in range(runs):
        t0 = time.perf_counter()
        simulate(robot, path, duration=duration, reference=ref)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    return {
        "scenario_wall_s": wall,
        "scenario_realtime_factor": duration / wall,
        "scenario_runs": runs,
    }


def run_benchmarks(repeats: int = 2000) -> dict:
    """Return every benchmark number as one flat dict (``locoman bench --json``)."""
    results: dict = {"python": platform.python_version(), "machine": platform.machine()}
    results.update(bench_paper_step(repeats))
    results.update(bench_scenario())
    try:
        from .qp_step import bench_qp_step
    except ImportError:
        results["qp"] = "not available"
    else:
        results.update(bench_qp_step(arm="puma", repeats=repeats))
    return results
