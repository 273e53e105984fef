"""Figures of a sweep: a metric over two axes (heatmap) or over one (a line per other value).

Runs that share the plotted axes' values (other paths, seeds, ...) are reduced to one
number (max, min or mean); failed runs count as missing (blank cells, gaps).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from locoman.errors import OutputError, ParameterError
from locoman.outputs.figures import check_figure_settings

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


def grid_values(
    table: pa.Table,
    metric: str,
    axes: list[str],
    where: Mapping[str, Any] | None = None,
    reduce: str = "max",
) -> dict[tuple, float]:
    """Return {axis values: the reduced metric} over the rows that match ``where`` (failed
    runs give NaN where no run succeeded)."""
    if reduce not in REDUCE:
        raise ParameterError(f"reduce must be one of {', '.join(REDUCE)}, got {reduce!r}")
    columns = {name: _column(table, name) for name in [metric, *axes, "status", *(where or {})]}
    groups: dict[tuple, list[float]] = {}
    for i in range(table.num_rows):
        if any(columns[k][i] != v for k, v in (where or {}).items()):
            continue
        key = tuple(columns[a][i] for a in axes)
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
    logx, logy = _log_axis(xs), _log_axis(ys)
    low, high = limits or (None, None)
    mesh = ax.pcolormesh(
        _edges(xs, logx), _edges(ys, logy), np.ma.masked_invalid(z), vmin=low, vmax=high
    )
    ax.set_xscale("log" if logx else "linear")
    ax.set_yscale("log" if logy else "linear")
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
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=dpi)
    except OSError as error:
        raise OutputError(f"cannot write figure '{out}': {error.strerror or error}") from error
    finally:
        plt.close(fig)
    return out
