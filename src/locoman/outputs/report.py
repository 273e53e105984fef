"""Scalar metrics of a run, its time series table and the summary table.

The result directory that holds them is written by :mod:`locoman.outputs.run_dir`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from locoman.errors import LocomanError, ParameterError
from locoman.sim.simulation import SimulationResult


def _check_finite(result: SimulationResult) -> None:
    """Raise LocomanError naming the first series with a NaN or infinite value."""
    steps = len(result.time)
    for f in dataclasses.fields(result):
        value = getattr(result, f.name)
        if not isinstance(value, np.ndarray):
            continue
        if len(value) != steps:
            raise LocomanError(
                f"series '{f.name}' has {len(value)} samples but 'time' has {steps}; the "
                "result is inconsistent"
            )
        bad = ~np.isfinite(value.reshape(steps, -1)).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            raise LocomanError(
                f"series '{f.name}' is not finite at sample {k} (t = {result.time[k]:.3f} s); "
                "the run diverged, so no metrics can be computed"
            )
    if not (math.isfinite(result.w_max) and result.w_max > 0.0):
        raise LocomanError(f"w_max must be a positive finite number, got {result.w_max!r}")


def _plain(value):
    """Return ``value`` as JSON-ready Python data (numpy scalars and arrays converted)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        raise LocomanError(f"info value {value!r} is not finite and cannot be written as JSON")
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


_INFO_SERIES_LIMIT = 16
"""Info entries longer than this are time series: they belong to timeseries.csv, not metrics."""


def _scalar_info(info: dict) -> dict:
    return {
        k: v for k, v in info.items()
        if np.ndim(v) == 0 or len(np.asarray(v, dtype=object).reshape(-1)) <= _INFO_SERIES_LIMIT
    }  # fmt: skip


def metrics(result: SimulationResult, settle_time: float = 5.0) -> dict:
    """Return the run's scalar metrics as JSON-ready Python values (SI units, radians).

    Tracking errors compare the actual reference point ``P_r`` with the
    operator's true hand position (x, y).  ``tracking_error_after_transient_m``
    is the maximum over ``t >= min(settle_time, t_end)``.  The manipulability
    ratios are ``w / w_max``.  ``heading_max_deg`` is the heading of largest
    magnitude, with its sign.  ``holonomic_drift_rad`` is the largest change of
    ``phi - c (theta_r - theta_l)`` from its initial value.

    ``ee_tracking_error_max_m`` is the largest distance (x, y, z) between the
    arm's end point after inverse kinematics and the hand: the passive arm's IK
    residual, non-zero only where the hand is out of the arm's reach.

    :raises LocomanError: a series has a NaN or infinite value (named).
    """
    if not (math.isfinite(settle_time) and settle_time >= 0.0):
        raise ParameterError(f"settle_time must be a finite time >= 0 s, got {settle_time!r}")
    _check_finite(result)
    t = result.time
    error = np.linalg.norm(result.reference_actual - result.hand[:, :2], axis=1)
    settled = t >= min(settle_time, t[-1])
    ratio = result.manipulability / result.w_max
    heading = np.degrees(result.platform[:, 2])
    residual = np.linalg.norm(result.arm_tip - result.hand, axis=1)
    return {
        "max_tracking_error_m": float(error.max()),
        "final_tracking_error_m": float(error[-1]),
        "tracking_error_after_transient_m": float(error[settled].max()),
        "settle_time_s": float(settle_time),
        "min_manipulability_ratio": float(ratio.min()),
        "final_manipulability_ratio": float(ratio[-1]),
        "mean_manipulability_ratio": float(ratio.mean()),
        "heading_max_deg": float(heading[np.argmax(np.abs(heading))]),
        "heading_final_deg": float(heading[-1]),
        "min_forward_velocity_mps": float(result.forward_velocity.min()),
        "max_constraint_violation": float(result.constraint_violation.max()),
        "holonomic_drift_rad": float(np.abs(result.holonomic - result.holonomic[0]).max()),
        "ee_tracking_error_max_m": float(residual.max()),
        "sim_time_s": float(t[-1]),
        "wall_time_s": float(result.wall_time_s),
        "steps": len(t),
        "info": _plain(_scalar_info(result.info)),
        "faults": _plain(getattr(result, "faults", {})),
        "qp_failures": int(result.info.get("qp_failures", 0)),
        "max_limit_violation": float(result.info.get("max_limit_violation", 0.0)),
    }


def timeseries_columns(n_arm: int) -> list[str]:
    """Return the header of ``timeseries.csv``: one name per column, with its unit."""
    return [
        "t_s", "x_c_m", "y_c_m", "phi_rad", "theta_r_rad", "theta_l_rad",
        "nu_r_radps", "nu_l_radps",
        *(f"arm{j + 1}_rad" for j in range(n_arm)),
        "hand_x_m", "hand_y_m", "hand_z_m", "tip_x_m", "tip_y_m", "tip_z_m",
        "y_d_x_m", "y_d_y_m", "p_r_x_m", "p_r_y_m", "p_o_x_m", "p_o_y_m",
        "v_po_mps", "w", "w_ratio",
        "tau_r_Nm", "tau_l_Nm", "v_x_mps2", "v_y_mps2", "ydd_x_mps2", "ydd_y_mps2",
        "constraint_violation_mps", "holonomic_rad",
    ]  # fmt: skip


def timeseries(result: SimulationResult) -> np.ndarray:
    """Return the (k, m) table of ``timeseries.csv``, columns as :func:`timeseries_columns`."""
    return np.column_stack([
        result.time, result.platform, result.wheel_rates, result.arm, result.hand, result.arm_tip,
        result.reference_desired, result.reference_actual, result.axle_midpoint,
        result.forward_velocity, result.manipulability, result.manipulability / result.w_max,
        result.torques, result.outer, result.output_acceleration,
        result.constraint_violation, result.holonomic,
    ])  # fmt: skip


_TABLE = (
    ("scenario", "", None),
    ("max err", "[mm]", lambda m: f"{1e3 * m['max_tracking_error_m']:.1f}"),
    ("final err", "[mm]", lambda m: f"{1e3 * m['final_tracking_error_m']:.1f}"),
    ("min w/wmax", "", lambda m: f"{m['min_manipulability_ratio']:.4f}"),
    ("heading max/final", "[deg]",
     lambda m: f"{m['heading_max_deg']:.1f}/{m['heading_final_deg']:.1f}"),
    ("min fwd vel", "[m/s]", lambda m: f"{m['min_forward_velocity_mps']:.4f}"),
    ("max |A v|", "[m/s]", lambda m: f"{m['max_constraint_violation']:.1e}"),
    ("holonomic drift", "[rad]", lambda m: f"{m['holonomic_drift_rad']:.1e}"),
    ("wall", "[s]", lambda m: f"{m['wall_time_s']:.1f}"),
)  # fmt: skip
"""Columns of :func:`summary_table`: title, unit, cell from a :func:`metrics` dict."""


def summary_table(rows: dict[str, dict]) -> str:
    """Return a plain-text table, one row per scenario, of the :func:`metrics` in ``rows``.

    Titles take two lines (name, unit) to keep the table within one screen; a
    metric missing from a row is shown as ``-``.
    """
    body = []
    for scenario, values in rows.items():
        cells = [scenario]
        for _, _, cell in _TABLE[1:]:
            try:
                cells.append(cell(values))
            except (KeyError, TypeError, ValueError):
                cells.append("-")
        body.append(cells)
    titles = [[title for title, _, _ in _TABLE], [unit for _, unit, _ in _TABLE]]
    widths = [max(len(r[i]) for r in [*titles, *body]) for i in range(len(_TABLE))]

    def line(cells: list[str]) -> str:
        first = cells[0].ljust(widths[0])
        rest = (c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True))
        return "  ".join([first, *rest])

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([*(line(t) for t in titles), rule, *(line(r) for r in body)])
