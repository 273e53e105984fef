"""The sweep's results on disk: Parquet parts written as batches finish, one table at the end.

``DIR/parts/part-<id>.parquet`` holds one finished batch; each is written to a temporary
name and renamed, so a part is either whole or absent however the sweep is stopped.
:func:`read_rows` reads every part and keeps the first row of each run id, so a batch
redone after a worker died adds no duplicate.  ``DIR/runs.parquet`` is the consolidated
table (:func:`consolidate`).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from locoman.errors import OutputError
from locoman.sim.option_table import OPTIONS

from .worker import METRICS

PARTS, TABLE = "parts", "runs.parquet"

_ARROW = {int: pa.int64(), float: pa.float64(), str: pa.string(), bool: pa.bool_()}


def schema() -> pa.Schema:
    """Return the table's schema: run id, every option, every metric, status, error, wall time."""
    fields = [pa.field("run_id", pa.string())]
    fields += [pa.field(o.name, pa.string() if o.nargs else _ARROW[o.kind]) for o in OPTIONS]
    fields += [pa.field(name, pa.float64()) for name in METRICS]
    fields += [
        pa.field("status", pa.string()),
        pa.field("error", pa.string()),
        pa.field("wall_time_s", pa.float64()),
    ]
    return pa.schema(fields)


def _write_atomic(table: pa.Table, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write '{path}': {error.strerror or error}") from error


def write_part(out_dir: Path, rows: list[dict[str, Any]]) -> Path:
    """Return the path of the new part holding ``rows`` (named by a hash of their run ids)."""
    digest = hashlib.sha256(",".join(r["run_id"] for r in rows).encode()).hexdigest()[:16]
    parts = Path(out_dir) / PARTS
    parts.mkdir(parents=True, exist_ok=True)
    path = parts / f"part-{digest}.parquet"
    _write_atomic(pa.Table.from_pylist(rows, schema=schema()), path)
    return path


def read_rows(out_dir: Path) -> list[dict[str, Any]]:
    """Return every row written so far, one per run id (the first written), in part order."""
    parts = sorted((Path(out_dir) / PARTS).glob("part-*.parquet"))
    rows, seen = [], set()
    for path in parts:
        for row in pq.read_table(path, schema=schema()).to_pylist():
            if row["run_id"] not in seen:
                seen.add(row["run_id"])
                rows.append(row)
    return rows


def consolidate(out_dir: Path, order: list[str] | None = None) -> Path:
    """Return the path of ``DIR/runs.parquet``, rewritten from the parts (one row per run,
    in the sweep's ``order`` of run ids where given)."""
    rows = read_rows(out_dir)
    if order is not None:
        rank = {rid: i for i, rid in enumerate(order)}
        rows.sort(key=lambda r: rank.get(r["run_id"], len(rank)))
    path = Path(out_dir) / TABLE
    _write_atomic(pa.Table.from_pylist(rows, schema=schema()), path)
    return path


def read_table(out_dir: Path) -> pa.Table:
    """Return the sweep's table: ``runs.parquet`` if present, else the parts read so far.

    :raises OutputError: ``out_dir`` holds neither.
    """
    path = Path(out_dir) / TABLE
    if path.is_file():
        return pq.read_table(path)
    rows = read_rows(out_dir)
    if not rows:
        raise OutputError(f"'{out_dir}' holds no sweep results ({TABLE} or {PARTS}/)")
    return pa.Table.from_pylist(rows, schema=schema())
