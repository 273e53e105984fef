"""Scalar metrics of a run, and its output directory: metrics, time series, figures.

:func:`write_outputs` writes everything into a temporary sibling of the output
directory and renames it into place, so an interrupted or failed write leaves
either the old directory or nothing, never a half-written one.
:func:`check_output_dir` makes the same up-front checks so a caller can fail
before a long simulation rather than after it.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from locoman.errors import LocomanError, OutputError, ParameterError
from locoman.outputs import figures as _figures
from locoman.outputs.physics_report import physics_metrics
from locoman.sim.record import SimulationResult

_TEMP_PREFIX = ".locoman-"


_SCORED = (
    "platform", "wheel_rates", "arm", "hand", "arm_tip", "reference_actual", "manipulability",
    "forward_velocity", "constraint_violation", "holonomic",
)  # fmt: skip
"""The channels the metrics read: each must be finite for the metrics to mean anything."""


def _check_finite(result: SimulationResult) -> None:
    """Raise LocomanError naming the first scored channel with a NaN or infinite value."""
    steps = len(result.time)
    for name in _SCORED:
        value = result.series[name]
        if len(value) != steps:
            raise LocomanError(
                f"series '{name}' has {len(value)} samples but 'time' has {steps}; the "
                "result is inconsistent"
            )
        bad = ~np.isfinite(value.reshape(steps, -1)).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            raise LocomanError(
                f"series '{name}' is not finite at sample {k} (t = {result.time[k]:.3f} s); "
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
        "info": _plain(result.info),
        "faults": _plain(getattr(result, "faults", {})),
        "qp_failures": int(result.info.get("qp_failures", 0)),
        "max_limit_violation": float(result.info.get("max_limit_violation", 0.0)),
        **physics_metrics(result),
    }


def timeseries(result: SimulationResult) -> np.ndarray:
    """Return the (k, m) table of ``timeseries.csv``, columns as its ``header()``."""
    return result.table()


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _os_reason(error: OSError) -> str:
    return error.strerror or str(error)


def check_output_dir(out_dir: Path, force: bool) -> None:
    """Return None if ``out_dir`` can be written (replaced only if ``force``).

    Creates the parent directories and a temporary directory in the parent
    (removed again) to prove it is writable.

    :raises OutputError: ``out_dir`` is a file, or exists non-empty without
        ``force``, or its parent cannot be created or written.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() or out_dir.is_symlink():
        if not out_dir.is_dir():
            raise OutputError(
                f"output path '{out_dir}' exists and is not a directory; choose another out_dir",
                parameter="out_dir",
            )
        if any(out_dir.iterdir()) and not force:
            raise OutputError(
                f"output directory '{out_dir}' already exists and is not empty; pass force=True "
                "to replace it or choose another out_dir",
                parameter="out_dir",
            )
    parent = out_dir.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(
            f"cannot create the output directory's parent '{parent}': {_os_reason(error)}"
        ) from error
    try:
        os.rmdir(tempfile.mkdtemp(dir=parent, prefix=_TEMP_PREFIX))
    except OSError as error:
        raise OutputError(f"cannot write in '{parent}': {_os_reason(error)}") from error


def write_outputs(
    result: SimulationResult,
    out_dir: Path,
    *,
    figures: bool = True,
    force: bool = False,
    figure_format: str = "png",
    dpi: int = 150,
    name: str = "",
    settle_time: float = 5.0,
    extra_metrics: dict | None = None,
    extra_files=None,
) -> Path:
    """Return ``out_dir`` after writing ``metrics.json``, ``timeseries.csv`` and the figures.

    Everything is written into a temporary sibling directory first, then renamed
    into place; with ``force`` an existing directory is replaced only once the
    new one is complete.  On any failure nothing new is left behind.

    :param name: scenario name; ``line``, ``slant`` and ``curve`` number the
        figures as the paper does.  Stored in ``metrics.json`` as ``scenario``.
    :param extra_metrics: more values for ``metrics.json`` (an application's own).
    :param extra_files: a callable ``(directory, figure_format, dpi)`` that writes more
        files (an application's figures) into the directory being built.
    :raises OutputError: the directory cannot be written (see :func:`check_output_dir`).
    """
    out_dir = Path(out_dir)
    check_output_dir(out_dir, force)
    if figures:
        _figures.check_figure_settings(figure_format, dpi)
    values = metrics(result, settle_time)
    values["scenario"] = name
    values.update(extra_metrics or {})
    parent = out_dir.absolute().parent
    try:
        staging = Path(tempfile.mkdtemp(dir=parent, prefix=_TEMP_PREFIX))
    except OSError as error:
        raise OutputError(f"cannot write in '{parent}': {_os_reason(error)}") from error
    try:
        staging.chmod(0o777 & ~_umask())  # mkdtemp makes it private; the result should not be
        (staging / "metrics.json").write_text(json.dumps(values, indent=2, sort_keys=True) + "\n")
        np.savetxt(
            staging / "timeseries.csv",
            timeseries(result),
            delimiter=",",
            fmt="%.10g",
            header=",".join(result.header()),
            comments="",
        )
        if figures:
            _figures.paper_figures(result, name or None, staging, figure_format, dpi)
        if extra_files is not None:
            extra_files(staging, figure_format, dpi)
        _swap_into_place(staging, out_dir)
    except OSError as error:
        shutil.rmtree(staging, ignore_errors=True)
        raise OutputError(f"cannot write '{out_dir}': {_os_reason(error)}") from error
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return out_dir


def _swap_into_place(staging: Path, out_dir: Path) -> None:
    """Rename ``staging`` to ``out_dir``; an existing ``out_dir`` is moved away, then deleted."""
    if not out_dir.exists():
        staging.rename(out_dir)
        return
    holder = Path(tempfile.mkdtemp(dir=staging.parent, prefix=_TEMP_PREFIX + "old-"))
    old = holder / out_dir.name
    out_dir.rename(old)
    try:
        staging.rename(out_dir)
    except BaseException:
        old.rename(out_dir)
        holder.rmdir()
        raise
    shutil.rmtree(holder, ignore_errors=True)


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


def summary_table(rows: dict[str, dict], columns: tuple = _TABLE) -> str:
    """Return a plain-text table, one row per scenario, of the :func:`metrics` in ``rows``.

    Titles take two lines (name, unit) to keep the table within one screen; a
    metric missing from a row is shown as ``-``.  ``columns`` (title, unit, cell) default
    to the tracking metrics; :data:`locoman.outputs.physics_report.PHYSICS_TABLE` gives the
    pull, slip and odometry.
    """
    body = []
    for scenario, values in rows.items():
        cells = [scenario]
        for _, _, cell in columns[1:]:
            try:
                cells.append(cell(values))
            except (KeyError, TypeError, ValueError):
                cells.append("-")
        body.append(cells)
    titles = [[title for title, _, _ in columns], [unit for _, unit, _ in columns]]
    widths = [max(len(r[i]) for r in [*titles, *body]) for i in range(len(columns))]

    def line(cells: list[str]) -> str:
        first = cells[0].ljust(widths[0])
        rest = (c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True))
        return "  ".join([first, *rest])

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([*(line(t) for t in titles), rule, *(line(r) for r in body)])
