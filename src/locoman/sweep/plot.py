"""Figures of a sweep: a metric over two axes (heatmap) or over one (a line per other value).

Runs that share the plotted axes' values (other paths, seeds, ...) are reduced to one
number (max, min or mean); failed runs count as missing (blank cells, gaps).
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from locoman.errors import OutputError, ParameterError
from locoman.outputs.figures import check_figure_settings
from locoman.outputs.locks import temp_prefix

from .robot_options import SIMULATE_BY_NAME as BY_NAME
from .worker import STATUS_OK

REDUCE: dict[str, Callable[[list[float]], float]] = {
    "max": max, "min": min, "mean": lambda v: float(np.mean(v)),
}  # fmt: skip


def _column(table: pa.Table, name: str) -> list:
    if name not in table.column_names:
        raise ParameterError(
            f"the sweep table has no column {name!r}; columns are: {', '.join(table.column_names)}"
        )
    return table.column(name).to_pylist()


def _numeric(table: pa.Table) -> list[str]:
    return [f.name for f in table.schema if pa.types.is_floating(f.type)
            or pa.types.is_integer(f.type)]  # fmt: skip


def _check_metric(table: pa.Table, metric: str) -> None:
    _column(table, metric)
    if metric not in _numeric(table):
        raise ParameterError(
            f"metric {metric!r} is a text column, not a number; metrics are: "
            f"{', '.join(n for n in _numeric(table) if n not in BY_NAME)}"
        )


def _check_axes(table: pa.Table, columns: dict[str, list], axes: list[str]) -> None:
    for axis in axes:
        if all(v is None for v in columns[axis]):
            varying = [n for n in table.column_names if n in BY_NAME
                       and len(set(map(str, table.column(n).to_pylist()))) > 1]  # fmt: skip
            raise ParameterError(
                f"axis {axis!r} is unset in every run of the sweep; the options that vary are: "
                f"{', '.join(varying) or 'none'}"
            )


def grid_values(
    table: pa.Table,
    metric: str,
    axes: list[str],
    where: Mapping[str, Any] | None = None,
    reduce: str = "max",
) -> dict[tuple, float]:
    """Return {axis values: the reduced metric} over the rows that match ``where`` (failed
    runs give NaN where no run succeeded; runs with an axis unset are left out).

    :raises ParameterError: a column is unknown, the metric is not a number, an axis is
        unset in every run, or no run matches.
    """
    if reduce not in REDUCE:
        raise ParameterError(f"reduce must be one of {', '.join(REDUCE)}, got {reduce!r}")
    _check_metric(table, metric)
    columns = {name: _column(table, name) for name in [metric, *axes, "status", *(where or {})]}
    _check_axes(table, columns, axes)
    groups: dict[tuple, list[float]] = {}
    for i in range(table.num_rows):
        if any(columns[k][i] != v for k, v in (where or {}).items()):
            continue
        key = tuple(columns[a][i] for a in axes)
        if None in key:
            continue
        runs = groups.setdefault(key, [])  # every point is drawn, a failed one as missing
        if columns["status"][i] == STATUS_OK and columns[metric][i] is not None:
            runs.append(float(columns[metric][i]))
    if not groups:
        raise ParameterError(f"no run of the sweep matches {dict(where or {})}")
    return {k: REDUCE[reduce](v) if v else float("nan") for k, v in groups.items()}


def _edges(values: np.ndarray, log: bool) -> np.ndarray:
    v = np.log(values) if log else values.astype(float)
    if len(v) == 1:
        mid = np.array([v[0] - 0.5, v[0] + 0.5])
    else:
        inner = (v[1:] + v[:-1]) / 2
        mid = np.concatenate([[2 * v[0] - inner[0]], inner, [2 * v[-1] - inner[-1]]])
    return np.exp(mid) if log else mid


def _cells(values: np.ndarray) -> tuple[np.ndarray, bool]:
    """Return the cell edges of an axis' values and whether the axis is logarithmic; text
    and flag values sit at 0, 1, 2, ... in their sorted order."""
    if values.dtype.kind not in "iuf":
        return _edges(np.arange(len(values)), False), False
    log = _log_axis(values)
    return _edges(values, log), log


def _log_axis(values: np.ndarray) -> bool:
    return bool(values.dtype.kind == "f" and values.min() > 0 and values.max() / values.min() > 8)


def plot_heatmap(
    ax, values: dict[tuple, float], x: str, y: str, label: str, limits: tuple | None = None
):
    """Return the mesh of the heatmap of ``values`` ({(x, y): metric}) drawn on ``ax``
    (colour scale over ``limits`` = (low, high), default the values' range)."""
    xs = np.array(sorted({k[0] for k in values}))
    ys = np.array(sorted({k[1] for k in values}))
    z = np.array([[values.get((a, b), np.nan) for a in xs] for b in ys])
    low, high = limits or (None, None)
    (ex, logx), (ey, logy) = _cells(xs), _cells(ys)
    mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(z), vmin=low, vmax=high)
    ax.set_xscale("log" if logx else "linear")
    ax.set_yscale("log" if logy else "linear")
    for values_, axis in ((xs, ax.xaxis), (ys, ax.yaxis)):
        if values_.dtype.kind not in "iuf":  # text (paths, arms) and flags: one cell each
            axis.set_ticks(np.arange(len(values_)), [str(v) for v in values_])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.figure.colorbar(mesh, ax=ax, label=label)
    return mesh


def plot_sweep(
    table: pa.Table,
    out: Path,
    metric: str,
    x: str,
    y: str | None = None,
    where: Mapping[str, Any] | None = None,
    reduce: str = "max",
    dpi: int = 150,
) -> Path:
    """Return the path of the figure written to ``out`` (.png, .svg or .pdf): ``metric``
    over ``x`` and ``y`` (heatmap), or over ``x`` alone (a line); runs at the same axis
    values are reduced by ``reduce``.

    :raises LocomanError: a column is unknown, no run matches, or ``out`` cannot be written.
    """
    import matplotlib.pyplot as plt

    out = Path(out)
    check_figure_settings(out.suffix.lstrip(".") or "png", dpi)
    values = grid_values(table, metric, [x] if y is None else [x, y], where, reduce)
    label = f"{reduce} {metric}"
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if y is None:
        keys = sorted(values)
        ax.plot([k[0] for k in keys], [values[k] for k in keys], "o-")
        ax.set_xlabel(x)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    else:
        plot_heatmap(ax, values, x, y, label)
    if where:
        ax.set_title(", ".join(f"{k} = {v}" for k, v in where.items()))
    fig.tight_layout()
    fmt = out.suffix.lstrip(".") or "png"
    buffer = io.BytesIO()
    key = "Software" if fmt == "png" else "Creator"
    try:
        fig.savefig(buffer, format=fmt, dpi=dpi, metadata={key: FIGURE_MARKER.decode()})
    finally:
        plt.close(fig)
    write_figure(out, buffer.getvalue())
    return out


FIGURE_MARKER = b"written by locoman"
"""Text in every sweep figure's metadata: what may be replaced by a new figure."""


def _written_by_locoman(path: Path) -> bool:
    with contextlib.suppress(OSError), path.open("rb") as file:
        return FIGURE_MARKER in file.read(64 << 20)
    return False


def write_figure(out: Path, data: bytes) -> None:
    """Write ``data`` to ``out`` whole (a temporary sibling renamed); an existing ``out`` is
    replaced only if it is a figure locoman wrote (:data:`FIGURE_MARKER`).

    :raises OutputError: ``out`` is a link, a folder, another file, or cannot be written.
    """
    if out.is_symlink() or (out.exists() and not out.is_file()):
        raise OutputError(f"'{out}' is a symbolic link or not a regular file; give a file name")
    if out.exists() and not _written_by_locoman(out):
        raise OutputError(
            f"'{out}' exists and is not a figure locoman wrote, so it is never replaced; "
            "choose another name"
        )
    tmp = out.with_name(f"{temp_prefix()}{out.name}")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(data)
        os.replace(tmp, out)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write figure '{out}': {error.strerror or error}") from error
