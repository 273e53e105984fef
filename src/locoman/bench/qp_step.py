"""Time the whole-body QP's control step against a floor measured in the same run.

The step is :meth:`WholeBodyController.step`: ``computeAllTerms`` and frame
updates, the tasks' Jacobians, drifts and the kinematic Hessian behind the
manipulability gradient, the limits, the QP build, the solve and the torques.
The floor is what no implementation can skip: Pinocchio's ``computeAllTerms``
plus one bare solve of the same QP by the same solver backend.  The three timings
are interleaved so that a noisy, shared machine slows them alike; medians are
reported.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from locoman.control.qp.builder import build_controller
from locoman.control.qp.settings import QpSettings
from locoman.model.reference import reference_point
from locoman.model.robot import load_robot


def bench_qp_step(
    arm: str = "puma",
    solver: str = "daqp",
    repeats: int = 2000,
    native: bool = True,
    states: int = 16,
    seed: int = 0,
) -> dict:
    """Return {"qp_step_us", "qp_floor_us", "qp_step_over_floor", ...}: medians over ``repeats``.

    The controller (default :class:`QpSettings`, manipulability task on) is stepped
    through ``states`` consistent states near the preferred configuration, with
    targets that keep every task busy.
    """
    robot = load_robot(arm)
    reference = reference_point(robot)
    controller = build_controller(robot, reference, QpSettings(solver=solver, native=native))
    state = controller.state
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(states):
        theta = np.zeros(robot.model.nv)
        theta[:3] = rng.uniform(-1.0, 1.0, 3)
        theta[robot.arm_v] = reference.arm_configuration + rng.normal(0.0, 0.1, robot.n_arm)
        q = robot.coordinates.to_configuration(theta)
        samples.append((q, state.S @ rng.normal(0.0, 0.3, state.nx)))
    controller.task("platform").set_target(np.array([0.2, -0.1]))
    state.update(*samples[0])
    p = state.frame_position(robot.ee_frame_id).copy()
    controller.task("end_effector").set_target(p + 0.01, np.array([0.1, 0.0, 0.0]), np.zeros(3))
    problem = controller.build(*samples[0])
    data = robot.model.createData()
    model = robot.model
    step, floor_model, floor_solve = [], [], []
    clock = time.perf_counter
    for i in range(repeats + 50):
        q, v = samples[i % states]
        t0 = clock()
        controller.step(q, v)
        t1 = clock()
        pin.computeAllTerms(model, data, q, v)
        t2 = clock()
        controller.solver.solve(problem)
        t3 = clock()
        if i >= 50:  # warm-up: caches, the solver's first setup
            step.append(t1 - t0)
            floor_model.append(t2 - t1)
            floor_solve.append(t3 - t2)
    step_us = 1e6 * float(np.median(step))
    model_us = 1e6 * float(np.median(floor_model))
    solve_us = 1e6 * float(np.median(floor_solve))
    floor_us = model_us + solve_us
    return {
        "arm": arm,
        "solver": solver,
        "native": native,
        "repeats": repeats,
        "variables": len(problem.q),
        "inequality_rows": 0 if problem.G is None else problem.G.shape[0],
        "qp_step_us": step_us,
        "qp_step_p90_us": 1e6 * float(np.percentile(step, 90)),
        "compute_all_terms_us": model_us,
        "bare_solve_us": solve_us,
        "qp_floor_us": floor_us,
        "qp_step_over_floor": step_us / floor_us,
        "failures": controller.failures,
    }
