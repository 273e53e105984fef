"""Metrics and the output directory of a push run (the paper's second application).

:func:`push_metrics` scores a :func:`~.scenario.run_push` record against the truth
MuJoCo reports; :func:`write_push_outputs` writes ``metrics.json`` (the first
application's metrics, the plant's slip and odometry, and these), ``timeseries.csv``,
the figures and ``animation.html``, all into place at once.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from locoman.applications.push import figures as push_figures
from locoman.applications.push.animation import push_animation_html
from locoman.applications.push.scenario import SETTLE_TIME, normal_force
from locoman.errors import ParameterError
from locoman.model.robot import MobileManipulator
from locoman.outputs.flags import SINGULAR_RATIO, SLIP_TOLERANCE
from locoman.outputs.physics_report import physics_metrics
from locoman.outputs.run_dir import write_outputs
from locoman.sim.record import SimulationResult


def push_metrics(
    result: SimulationResult, contact_force: float, settle_time: float = SETTLE_TIME
) -> dict:
    """Return the push run's metrics (SI units) as JSON-ready values.

    ``contact_time_fraction``: samples after the first with the tip touching the plate;
    ``force_error_rms_n`` / ``force_error_max_n``: the true normal force against F* after
    ``settle_time``; ``push_tracking_error_max_m``: the largest |P_r - tip| in the plane (the
    arm's tip is the platform's guide here); ``min_joint_limit_margin_rad``: how close
    any arm joint came to its limit [rad, or m for a prismatic joint], which joint
    (``min_joint_limit_margin_joint``) in which unit (``min_joint_limit_margin_unit``);
    ``max_wheel_torque_nm``, ``max_wheel_rate_radps``; ``qp_failures``: the control steps
    at which the QP found no solution (the safe stop acted).
    """
    if not (math.isfinite(contact_force) and contact_force > 0.0):
        raise ParameterError(f"contact force F* must be > 0 N, got {contact_force!r}")
    t = result.time
    settled = t >= min(settle_time, t[-1])
    error = normal_force(result)[settled] - contact_force
    tracking = np.linalg.norm(result.reference_actual - result.arm_tip[:, :2], axis=1)
    ratio = result.manipulability / result.w_max
    lower, upper = result.info["arm_limits"]
    margin = np.minimum(result.arm - np.asarray(lower), np.asarray(upper) - result.arm)
    closest = int(np.argmin(margin.min(axis=0)))
    return {
        "contact_time_fraction": float(result.in_contact[1:].mean()),
        "force_error_rms_n": float(np.sqrt(np.mean(error**2))),
        "force_error_max_n": float(np.abs(error).max()),
        "min_manipulability_ratio": float(ratio.min()),
        "mean_manipulability_ratio": float(ratio.mean()),
        "push_tracking_error_max_m": float(tracking.max()),
        "min_joint_limit_margin_rad": float(margin.min()),
        "min_joint_limit_margin_joint": result.info["arm_joints"][closest],
        "min_joint_limit_margin_unit": "m" if result.prismatic[closest] else "rad",
        "max_wheel_torque_nm": float(np.abs(result.torques).max()),
        "max_wheel_rate_radps": float(np.abs(result.wheel_rates).max()),
        "qp_failures": int(np.sum(result.qp_failed > 0.5)),
    }


FORCE_ERROR_FRACTION = 0.1
"""The force error bound of an unflagged push run, a share of F* (1 N at 10 N; the paper
law measured at most 0.42 N at 0.5 m/s)."""
CONTACT_FRACTION = 0.99
"""Smallest share of the run in contact of an unflagged push run."""


def push_flags(values: dict, contact_force: float) -> list[str]:
    """Return one sentence per flag of the push run scored ``values`` (empty: none).

    What ``simulate`` would flag, in the push's terms: contact lost for more than 1 % of
    the run, a force error over its bound, a joint past its limit, the arm singular,
    wheels slipping.
    """
    flags = []
    contact = values["contact_time_fraction"]
    if contact < CONTACT_FRACTION:
        flags.append(f"the tip lost contact with the surface for {1 - contact:.1%} of the run")
    bound = FORCE_ERROR_FRACTION * contact_force
    if values["force_error_max_n"] > bound:
        flags.append(
            f"the normal force was off F* = {contact_force:g} N by up to "
            f"{values['force_error_max_n']:.4g} N (bound {bound:.3g} N)"
        )
    if values["min_joint_limit_margin_rad"] < 0.0:
        joint, unit = (values[f"min_joint_limit_margin_{k}"] for k in ("joint", "unit"))
        beyond = -values["min_joint_limit_margin_rad"]
        flags.append(f"joint '{joint}' went {beyond:.3g} {unit} past its limit")
    if values["qp_failures"]:
        flags.append(f"the QP found no solution at {values['qp_failures']} control step(s)")
    ratio = values["min_manipulability_ratio"]
    if ratio < SINGULAR_RATIO:
        flags.append(f"the arm reached a singular configuration (w/w_max = {ratio:.3g})")
    slip = max(values["wheel_slip_longitudinal_max_mps"], values["wheel_slip_lateral_max_mps"])
    if slip > SLIP_TOLERANCE:
        flags.append(f"the wheels slipped at up to {slip:.3g} m/s: traction was lost")
    return flags


def write_push_outputs(
    result: SimulationResult,
    robot: MobileManipulator,
    out_dir: Path,
    contact_force: float,
    *,
    force: bool = False,
    html: bool = True,
) -> Path:
    """Return ``out_dir`` after writing the push run's metrics, series, figures and animation.

    :raises OutputError: the directory cannot be written.
    """

    def files(directory: Path, fmt: str, dpi: int) -> None:
        push_figures.write_push_figures(result, contact_force, directory, fmt, dpi)
        if html:
            page = push_animation_html(result, robot, tuple(result.info["plate_size_m"]))
            (directory / "animation.html").write_text(page, encoding="utf-8")

    name = f"push_{result.info['surface']}"
    values = push_metrics(result, contact_force)
    values.update(physics_metrics(result))
    values["flags"] = push_flags(values, contact_force)
    return write_outputs(
        result, out_dir, force=force, name=name, settle_time=SETTLE_TIME,
        extra=values, extra_files=files,
    )  # fmt: skip
