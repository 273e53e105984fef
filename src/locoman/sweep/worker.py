"""What a worker does: run a batch of scenarios and return one row per run.

Each worker process keeps the robots it has loaded and their reference points
(:func:`~locoman.sweep.robot_options.run_robot`), so a sweep pays for loading an arm or a
robot once per worker, not per run.
A run that raises is a row with its status and error text; it never stops the batch.
"""

from __future__ import annotations

import json
import time
from typing import Any

from locoman.outputs.report import metrics
from locoman.sim.scenario import run
from locoman.sim.scenario_options import scenario_from_options

from .robot_options import SIMULATE_OPTIONS, run_robot, with_robot_limits

METRICS = (
    "max_tracking_error_m", "final_tracking_error_m", "tracking_error_after_transient_m",
    "min_manipulability_ratio", "final_manipulability_ratio", "mean_manipulability_ratio",
    "heading_max_deg", "heading_final_deg", "min_forward_velocity_mps",
    "max_constraint_violation", "holonomic_drift_rad", "ee_tracking_error_max_m",
    "sim_time_s", "qp_failures", "max_limit_violation",
    "operator_force_max_n", "operator_force_rms_n", "wheel_slip_longitudinal_max_mps",
    "wheel_slip_lateral_max_mps", "odometry_error_final_m", "odometry_heading_error_final_deg",
    "min_obstacle_distance_m", "min_self_distance_m", "collision_count", "time_within_margin_s",
    "mujoco_contact_steps",
)  # fmt: skip
"""The metrics of :func:`locoman.outputs.report.metrics` a sweep row keeps: every scalar
one that depends on the run only (not the wall time, which is its own column); a metric a
run does not report (the physics ones off the MuJoCo plant, the clearance ones without
obstacles) is missing."""

STATUS_OK, STATUS_FAILED = "ok", "failed"


def parameter_columns(options: dict[str, Any], application=None) -> dict[str, Any]:
    """Return the run's options as table columns (list-valued options as JSON text): a run
    of ``simulate``'s, or of a :class:`~locoman.sweep.applications.SweepApplication`."""
    declared = SIMULATE_OPTIONS if application is None else application.options
    return {
        o.name: json.dumps(options[o.name]) if o.nargs and options[o.name] is not None
        else options[o.name]
        for o in declared
    }  # fmt: skip


def run_one(run_id: str, options: dict[str, Any]) -> dict[str, Any]:
    """Return the row of one run: id, parameters, metrics, status, error text, wall time [s]."""
    row: dict[str, Any] = {"run_id": run_id, **parameter_columns(options)}
    row.update(dict.fromkeys(METRICS))
    t0 = time.perf_counter()
    try:
        robot, reference = run_robot(options)
        scenario = scenario_from_options(with_robot_limits(options, robot))
        values = metrics(run(scenario, robot=robot, reference=reference))
    except Exception as error:  # one run's failure is its row's, never the sweep's
        row.update(status=STATUS_FAILED, error=f"{type(error).__name__}: {error}")
    else:
        row.update({name: values.get(name) for name in METRICS})
        row.update(status=STATUS_OK, error="")
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def run_application(application, run_id: str, options: dict[str, Any]) -> dict[str, Any]:
    """Return the row of one run of ``application``: id, its options, its metrics, status,
    error text, wall time [s]."""
    row: dict[str, Any] = {"run_id": run_id, **parameter_columns(options, application)}
    row.update(dict.fromkeys(application.metrics))
    t0 = time.perf_counter()
    try:
        values = application.run(options)
    except Exception as error:  # one run's failure is its row's, never the sweep's
        row.update(status=STATUS_FAILED, error=f"{type(error).__name__}: {error}")
    else:
        row.update({name: values.get(name) for name in application.metrics})
        row.update(status=STATUS_OK, error="")
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def run_batch(batch: list[tuple[str, dict[str, Any]]], application=None) -> list[dict[str, Any]]:
    """Return the rows of a batch of ``(run_id, options)`` runs, in order (runs of
    ``application`` where given, else of ``simulate``)."""
    if application is not None:
        return [run_application(application, rid, options) for rid, options in batch]
    return [run_one(rid, options) for rid, options in batch]
