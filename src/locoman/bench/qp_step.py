"""Time the whole-body QP's control step against a floor and a peer measured in the same run.

The step is :meth:`WholeBodyQp.step`: ``computeAllTerms`` and frame
updates, the tasks' Jacobians, drifts and the kinematic Hessian behind the
manipulability gradient, the limits, the in-place QP update, the solve and the
torques.  The floor is what no implementation can skip: Pinocchio's
``computeAllTerms`` plus one bare solve of the same QP by the same solver
backend (a second backend instance solving copies of the very QPs the step
solved, in the same order, so that it sees the same warm starts).  The peer is
Pink's differential-IK step on the same model (:mod:`locoman.bench.pink_peer`).
Step and floor are interleaved, the peer runs in alternating blocks, so that a
noisy, shared machine slows them alike; medians are reported.
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np
import pinocchio as pin

from locoman.control.qp.builder import build_controller
from locoman.control.qp.in_place import InPlaceQp
from locoman.control.qp.settings import QpSettings
from locoman.control.qp.solvers import DaqpBackend, make_solver
from locoman.model.reference import reference_point
from locoman.model.robot import load_robot

from .pink_peer import pink_available, pink_stepper


def _samples(robot, reference, state, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Return ``count`` consistent states (q, v) on a smooth closed cycle near the preferred arm.

    Neighbouring samples differ as much as states 10 ms apart in a run do, so a
    warm start sees what it would see in a control loop.
    """
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2.0 * math.pi, (2, robot.model.nv))
    amplitude = np.zeros(robot.model.nv)
    amplitude[:3] = 0.5
    amplitude[robot.arm_v] = 0.1
    nu_amplitude = rng.uniform(0.1, 0.3, state.nx)
    samples = []
    for k in range(count):
        s = 2.0 * math.pi * k / count
        theta = amplitude * np.sin(s + phases[0])
        theta[robot.arm_v] += reference.arm_configuration
        nu = nu_amplitude * np.cos(s + phases[1][: state.nx])
        samples.append((robot.coordinates.to_configuration(theta), state.S @ nu))
    return samples


def _snapshot(qp: InPlaceQp) -> SimpleNamespace:
    """Return a frozen copy of the arrays a backend's ``solve_in_place`` reads."""
    return SimpleNamespace(
        nx=qp.nx,
        n_equalities=qp.n_equalities,
        **{k: getattr(qp, k).copy() for k in ("H", "f", "C", "upper", "lower", "sense")},
    )


def bench_qp_step(
    arm: str = "puma",
    solver: str = "daqp",
    repeats: int = 2000,
    native: bool = True,
    states: int = 200,
    seed: int = 0,
    peer: bool = True,
) -> dict:
    """Return {"qp_step_us", "qp_floor_us", "qp_step_over_floor", "pink_step_us", ...}: medians.

    The controller (default :class:`QpSettings`, manipulability task on) is stepped
    through ``states`` consistent states on a smooth cycle near the preferred
    configuration, with targets that keep every task busy, for at least ``repeats``
    steps.  With ``peer`` and Pink installed, Pink's step on the same states is timed
    in alternating blocks of the same run; without Pink, ``pink_step_us`` is None
    and ``pink_skipped`` says why.
    """
    robot = load_robot(arm)
    reference = reference_point(robot)
    controller = build_controller(robot, reference, QpSettings(solver=solver, native=native))
    state = controller.state
    samples = _samples(robot, reference, state, states, seed)
    controller.task("platform").set_target(np.array([0.2, -0.1]))
    state.update(*samples[0])
    p = state.frame_position(robot.ee_frame_id).copy()
    controller.task("end_effector").set_target(p + 0.01, np.array([0.1, 0.0, 0.0]), np.zeros(3))
    floor_solver = make_solver(solver, native)
    direct = hasattr(floor_solver, "solve_in_place")
    solve_copy = floor_solver.solve_in_place if direct else floor_solver.solve
    copies = []
    stepped = controller.compiled or controller.qp  # the QP the step solves
    for q, v in samples:  # the QPs of the cycle, for the floor and for the cold-start count
        if stepped is controller.qp:
            state.update(q, v)
            stepped.update(state)
        else:
            stepped.update(q, v)
        copies.append(_snapshot(stepped) if direct else stepped.to_problem())
    skipped = pink_available() if peer else "not asked for"
    pink_step = None
    if skipped is None:
        pink_step = pink_stepper(
            robot,
            samples,
            p + 0.01,
            robot.coordinates.to_configuration(_arm_only(robot, reference)),
        )
    timed = _time_in_blocks(controller, samples, copies, solve_copy, repeats, pink_step)
    step_us = 1e6 * float(np.median(timed["step"]))
    model_us = 1e6 * float(np.median(timed["model"]))
    solve_us = 1e6 * float(np.median(timed["solve"]))
    floor_us = model_us + solve_us
    result = {
        "arm": arm,
        "solver": solver,
        "native": native,
        "repeats": repeats,
        "variables": state.nx,
        "constraint_rows": len(controller.qp.C),
        "compiled": controller.compiled is not None,
        "qp_step_us": step_us,
        "qp_step_p90_us": 1e6 * float(np.percentile(timed["step"], 90)),
        "compute_all_terms_us": model_us,
        "bare_solve_us": solve_us,
        "qp_floor_us": floor_us,
        "qp_step_over_floor": step_us / floor_us,
        "failures": controller.failures,
        "solver_iterations_warm": float(np.mean(timed["iterations"])),
    }
    if isinstance(controller.solver, DaqpBackend):
        result["solver_iterations_cold"] = _cold_iterations(copies)
    if controller.compiled is not None:
        result.update(_breakdown(controller.compiled, samples, repeats, step_us, solve_us))
    if pink_step is None:
        result.update(pink_step_us=None, qp_step_over_pink=None, pink_skipped=skipped)
    else:
        pink_us = 1e6 * float(np.median(timed["pink"]))
        result.update(pink_step_us=pink_us, qp_step_over_pink=step_us / pink_us)
    return result


def _time_in_blocks(controller, samples, copies, solve_copy, repeats: int, pink_step) -> dict:
    """Return the step, floor and peer times [s] and the solver's iterations, per sample.

    One block is a pass over the cycle: each QP step followed by its floor (the
    model update and the bare solve of the same QP), then Pink's steps over the
    same states.  Blocks alternate, so a noisy machine slows all timings alike,
    while neither side runs with the other's data in the caches at every step.
    A first pass warms up the caches and the solvers.
    """
    model = controller.state.model
    data = model.createData()
    clock = time.perf_counter
    timed: dict[str, list] = {k: [] for k in ("step", "model", "solve", "pink", "iterations")}
    passes = 1 + math.ceil(repeats / len(samples))
    for block in range(passes):
        for i, (q, v) in enumerate(samples):
            t0 = clock()
            command = controller.step(q, v)
            t1 = clock()
            pin.computeAllTerms(model, data, q, v)
            t2 = clock()
            solve_copy(copies[i])
            t3 = clock()
            if block:
                timed["step"].append(t1 - t0)
                timed["model"].append(t2 - t1)
                timed["solve"].append(t3 - t2)
                timed["iterations"].append((command.solution.extras or {}).get("iterations", 0))
        if pink_step is not None:
            times = [pink_step(i) for i in range(len(samples))]
            if block:
                timed["pink"] += times
    return timed


def _breakdown(compiled, samples, repeats: int, step_us: float, solve_us: float) -> dict:
    """Return the step's parts [us]: Pinocchio's calls, the compiled assembly, the solve (the
    floor's bare solve of the same QPs) and the rest (the Python around them: the step's
    calls, the solution and the torques), medians over the cycle."""
    from locoman.control.qp import kernels

    clock = time.perf_counter
    pinocchio, assembly = [], []
    for i in range(max(repeats, len(samples))):
        q, v = samples[i % len(samples)]
        t0 = clock()
        inputs = compiled.inputs(q, v)
        t1 = clock()
        kernels.assemble(*inputs)
        t2 = clock()
        pinocchio.append(t1 - t0)
        assembly.append(t2 - t1)
    parts = {
        "qp_step_pinocchio_us": 1e6 * float(np.median(pinocchio)),
        "qp_step_assembly_us": 1e6 * float(np.median(assembly)),
        "qp_step_solve_us": solve_us,
    }
    parts["qp_step_rest_us"] = step_us - sum(parts.values())
    return parts


def _arm_only(robot, reference) -> np.ndarray:
    """Return the coordinates with the platform at the origin and the arm at its preferred pose."""
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference.arm_configuration
    return theta


def _cold_iterations(copies: list) -> float:
    """Return DAQP's mean iteration count over the cycle's QPs, each solved from scratch."""
    cold = DaqpBackend(warm_start=False)
    counts = [cold.solve_in_place(qp).extras["iterations"] for qp in copies]
    return float(np.mean(counts))
