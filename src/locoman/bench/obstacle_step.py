"""Time the QP step with obstacles: none within reach (a room) and some within influence.

The obstacles are pillars (0.1 m radius, 1.2 m tall) on a ring about the origin, where the
platform of :func:`~locoman.bench.qp_step.bench_qp_step`'s cycle stays within 0.5 m:

- on a ring of 3 m (``_room``) none comes within the collision limit's influence distance
  at any state of the cycle: the broad phase rules every pair out and Coal is not called
  (the mean number of Coal calls per step is reported, 0 here);
- on a ring of 1.2 m some pillars come within the influence distance at most states and
  get rows (the mean rows and Coal calls per step are reported).

Every controller steps through the same states, interleaved with ``computeAllTerms`` (the
yardstick), so a noisy machine slows all alike; medians are reported.  The Python path of
the same controllers (``_python``, the oracle) is timed beside them.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

from locoman.control.qp.builder import build_controller
from locoman.control.qp.settings import QpSettings
from locoman.model.obstacles import Obstacle
from locoman.model.reference import reference_point
from locoman.model.robot import load_robot

from .qp_step import _samples

ROOM_RADIUS = 3.0
"""[m] the ring of a room's pillars: beyond the influence distance at every state."""
NEAR_RADIUS = 1.2
"""[m] the ring of pillars that come within the influence distance."""


def ring_of_pillars(count: int, radius: float = NEAR_RADIUS) -> tuple[Obstacle, ...]:
    """Return ``count`` pillars (0.1 m radius, 1.2 m tall) on a ring about the origin [m]."""
    angles = 2.0 * math.pi * np.arange(count) / max(count, 1)
    return tuple(
        Obstacle("cylinder", (radius * math.cos(a), radius * math.sin(a), 0.6), (0.1, 1.2))
        for a in angles
    )


def _controllers(robot, reference, counts) -> dict:
    """Return the controllers by name: without obstacles, each world, and Python paths."""

    def build(obstacles=(), python=False):
        controller = build_controller(robot, reference, QpSettings(), 0.01, obstacles)
        if python:
            controller.compiled = None
        return controller

    controllers = {"0": build(), "0_python": build(python=True)}
    for n in counts:
        controllers[f"{n}_room"] = build(ring_of_pillars(n, ROOM_RADIUS))
        controllers[f"{n}"] = build(ring_of_pillars(n))
        controllers[f"{n}_python"] = build(ring_of_pillars(n), python=True)
    return controllers


def bench_obstacle_step(
    arm: str = "puma", counts: tuple[int, ...] = (5, 20), repeats: int = 1000,
    states: int = 200, seed: int = 0,
) -> dict:  # fmt: skip
    """Return the QP step's median time [us] without obstacles and with ``counts`` pillars in
    a room and near, each over the step without obstacles (``_over_0``) and over
    ``computeAllTerms`` timed in the same passes (``_over_cat``), with the mean collision
    rows and Coal calls per step and the collision limit's parts (``_broad_phase_us``: the
    broad phase; ``_coal_and_rows_us``: Coal's calls, their results and the rows)."""
    robot = load_robot(arm)
    reference = reference_point(robot)
    controllers = _controllers(robot, reference, counts)
    samples = _samples(robot, reference, controllers["0"].state, states, seed)
    state = controllers["0"].state
    state.update(*samples[0])
    p = state.frame_position(robot.ee_frame_id).copy()
    for controller in controllers.values():
        controller.task("platform").set_target(np.array([0.2, -0.1]))
        controller.task("end_effector").set_target(p + 0.01, np.array([0.1, 0.0, 0.0]), np.zeros(3))
    timed, rows, calls = _time_obstacle_steps(controllers, samples, repeats)
    cat = 1e6 * float(np.median(timed.pop("model")))
    step = {name: 1e6 * float(np.median(times)) for name, times in timed.items()}
    steps = len(timed["0"])
    result = {
        "obstacle_bench_arm": arm, "obstacle_compute_all_terms_us": cat,
        "obstacle_room_radius_m": ROOM_RADIUS, "obstacle_near_radius_m": NEAR_RADIUS,
        "qp_step_0_obstacles_us": step["0"], "qp_step_0_obstacles_over_cat": step["0"] / cat,
        "qp_step_0_obstacles_python_us": step["0_python"],
        "qp_step_obstacles_compiled": all(
            controllers[f"{n}{w}"].compiled is not None for n in counts for w in ("", "_room")
        ),
    }  # fmt: skip
    for n in counts:
        for world in ("_room", ""):
            name, key = f"{n}{world}", f"qp_step_{n}_obstacles{world}"
            result[f"{key}_us"] = step[name]
            result[f"{key}_over_0"] = step[name] / step["0"]
            result[f"{key}_over_cat"] = step[name] / cat
            result[f"collision_rows_{n}_obstacles{world}_mean"] = rows[name] / steps
            result[f"coal_calls_{n}_obstacles{world}_mean"] = calls[name] / steps
        for world in ("_room", ""):
            parts = _collision_parts(controllers[f"{n}{world}"], samples)
            result.update({f"qp_step_{n}_obstacles{world}_{k}_us": us for k, us in parts.items()})
        result[f"qp_step_{n}_obstacles_python_us"] = step[f"{n}_python"]
        result[f"qp_step_{n}_obstacles_python_over_0"] = step[f"{n}_python"] / step["0_python"]
    return result


def _time_obstacle_steps(controllers: dict, samples, repeats: int) -> tuple[dict, dict, dict]:
    """Return each controller's step times [s] (and computeAllTerms') interleaved over the
    cycle, and the collision rows and Coal calls of the compiled ones; a first pass warms up."""
    first = next(iter(controllers.values()))
    model, data = first.state.model, first.state.model.createData()
    clock = time.perf_counter
    timed: dict = {name: [] for name in controllers}
    timed["model"] = []
    rows, calls = dict.fromkeys(controllers, 0), dict.fromkeys(controllers, 0)
    for block in range(1 + math.ceil(repeats / len(samples))):
        for q, v in samples:
            for name, controller in controllers.items():
                t0 = clock()
                controller.step(q, v)
                if block:
                    timed[name].append(clock() - t0)
                    limit = controller.limits.get("collision")
                    rows[name] += len(limit.last_pairs) if limit is not None else 0
                    compiled = controller.compiled
                    if compiled is not None and compiled.collision is not None:
                        calls[name] += compiled.collision.coal_calls
            t0 = clock()
            pin.computeAllTerms(model, data, q, v)
            if block:
                timed["model"].append(clock() - t0)
    return timed, rows, calls


def _collision_parts(controller, samples) -> dict:
    """Return the collision limit's share of the compiled step [us], medians over the cycle:
    the broad phase (one kernel call), and the rest of its update (placing the geometry,
    Coal's calls and their results, the rows' kernel)."""
    from locoman.control.qp import collision_kernels as ck

    compiled = controller.compiled
    collision, state = compiled.collision, controller.state
    clock = time.perf_counter
    broad, update = [], []
    for q, v in samples * 2:
        compiled.update(q, v)
        t0 = clock()
        ck.candidates(q, collision.limit.time, collision.ints, collision.floats,
                      collision._candidates)  # fmt: skip
        t1 = clock()
        collision.update(state, *compiled._collision_rows)
        t2 = clock()
        broad.append(t1 - t0)
        update.append(t2 - t1)
    broad_us, update_us = 1e6 * float(np.median(broad)), 1e6 * float(np.median(update))
    return {"broad_phase": broad_us, "coal_and_rows": max(update_us - broad_us, 0.0)}
