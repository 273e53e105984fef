"""The sweep's results on disk: Parquet parts written as batches finish, one table at the end.

``DIR/parts/part-<id>.parquet`` holds one finished batch; each is written to a temporary
name, flushed to disk and renamed, so a part is either whole or absent however the sweep
is stopped; a part damaged otherwise is set aside on resume (:func:`set_aside_corrupt_parts`)
and its runs are done again.  :func:`read_rows` reads every part and keeps the first row
of each run id, so a batch redone after a worker died adds no duplicate.
``DIR/runs.parquet`` is the consolidated table (:func:`consolidate`).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Collection
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from locoman.errors import OutputError
from locoman.outputs.locks import temp_prefix

from .applications import APPLICATIONS
from .robot_options import SIMULATE_OPTIONS
from .worker import METRICS, STATUS_FAILED, STATUS_OK

PARTS, TABLE, CORRUPT = "parts", "runs.parquet", "corrupt"
"""The parts folder, the consolidated table, the folder unreadable parts are set aside in."""

_ARROW = {int: pa.int64(), float: pa.float64(), str: pa.string(), bool: pa.bool_()}
_STATUSES = (STATUS_OK, STATUS_FAILED)


def schema(application=None) -> pa.Schema:
    """Return the table's schema: run id, every option, every metric, status, error, wall time
    (the options and metrics of ``simulate``, or of a registered application)."""
    options = SIMULATE_OPTIONS if application is None else application.options
    metrics = METRICS if application is None else application.metrics
    fields = [pa.field("run_id", pa.string())]
    fields += [pa.field(o.name, pa.string() if o.nargs else _ARROW[o.kind]) for o in options]
    fields += [pa.field(name, pa.float64()) for name in metrics]
    fields += [
        pa.field("status", pa.string()),
        pa.field("error", pa.string()),
        pa.field("wall_time_s", pa.float64()),
    ]
    return pa.schema(fields)


def known_schemas() -> list[pa.Schema]:
    """Return the schema of ``simulate``'s sweeps and of every registered application's."""
    return [schema(), *(schema(a) for a in APPLICATIONS.values())]


def schema_of(rows: list[dict[str, Any]]) -> pa.Schema:
    """Return the known schema whose columns ``rows`` have (``simulate``'s when none)."""
    names = list(rows[0]) if rows else []
    return next((s for s in known_schemas() if s.names == names), schema())


def _write_atomic(rows: list[dict[str, Any]], path: Path) -> None:
    """Write ``rows`` to ``path`` whole: a temporary sibling, flushed to disk, renamed."""
    tmp = path.with_name(f"{temp_prefix()}{path.name}")
    try:
        table = pa.Table.from_pylist(rows, schema=schema_of(rows))
        with tmp.open("wb") as file:
            pq.write_table(table, file)
            file.flush()
            os.fsync(file.fileno())
        os.replace(tmp, path)
    except (OSError, pa.ArrowException, OverflowError) as error:
        tmp.unlink(missing_ok=True)
        reason = error.strerror if isinstance(error, OSError) and error.strerror else error
        raise OutputError(f"cannot write '{path}': {reason}") from error


def write_part(out_dir: Path, rows: list[dict[str, Any]]) -> Path:
    """Return the path of the new part holding ``rows`` (named by a hash of their run ids)."""
    digest = hashlib.sha256(",".join(r["run_id"] for r in rows).encode()).hexdigest()[:16]
    parts = Path(out_dir) / PARTS
    try:
        parts.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"cannot write in '{parts}': {error.strerror or error}") from error
    path = parts / f"part-{digest}.parquet"
    _write_atomic(rows, path)
    return path


def read_part(path: Path) -> list[dict[str, Any]]:
    """Return the rows of one part (or table), checked against the sweep's schema.

    :raises OutputError: the file is unreadable, not Parquet, has other columns, or a row
        without a run id or status.
    """
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as error:
        raise OutputError(f"'{path}' is not a readable Parquet file ({error})") from error
    if not any(table.schema.equals(known) for known in known_schemas()):
        raise OutputError(f"'{path}' does not have the columns of this locoman's sweep table")
    rows = table.to_pylist()
    for row in rows:
        if not isinstance(row["run_id"], str) or row["status"] not in _STATUSES:
            raise OutputError(f"'{path}' has a row without a run id or status")
    return rows


def _parts(out_dir: Path) -> list[Path]:
    return sorted((Path(out_dir) / PARTS).glob("part-*.parquet"))


def set_aside_corrupt_parts(out_dir: Path) -> list[str]:
    """Return one note per unreadable part of ``out_dir``, each moved to ``DIR/corrupt/``
    (its runs are then pending again)."""
    notes = []
    for path in _parts(out_dir):
        try:
            read_part(path)
        except OutputError as error:
            aside = Path(out_dir) / CORRUPT / path.name
            try:
                aside.parent.mkdir(exist_ok=True)
                os.replace(path, aside)
            except OSError as move:
                raise OutputError(f"cannot set aside '{path}': {move.strerror}") from move
            notes.append(f"{error}; set aside as '{aside}', its runs are done again")
    return notes


def read_rows(
    out_dir: Path, runs: Collection[str] | None = None, skip_unreadable: bool = False
) -> list[dict[str, Any]]:
    """Return every row written so far, one per run id (the first written), in part order;
    only the rows of ``runs`` (run ids) where given.

    :raises OutputError: a part is unreadable (see :func:`read_part`), unless
        ``skip_unreadable``.
    """
    rows, seen = [], set()
    for path in _parts(out_dir):
        try:
            part = read_part(path)
        except OutputError:
            if skip_unreadable:
                continue
            raise
        for row in part:
            rid = row["run_id"]
            if rid not in seen and (runs is None or rid in runs):
                seen.add(rid)
                rows.append(row)
    return rows


def consolidate(out_dir: Path, order: list[str]) -> Path:
    """Return the path of ``DIR/runs.parquet``, rewritten from the parts: one row per run of
    ``order`` (run ids) that has one, in that order."""
    rank = {rid: i for i, rid in enumerate(order)}
    rows = read_rows(out_dir, rank)
    rows.sort(key=lambda r: rank[r["run_id"]])
    path = Path(out_dir) / TABLE
    _write_atomic(rows, path)
    return path


def read_table(out_dir: Path) -> pa.Table:
    """Return the sweep's table: ``runs.parquet`` if present, else the parts read so far.

    :raises OutputError: ``out_dir`` holds neither, or what it holds is unreadable.
    """
    path = Path(out_dir) / TABLE
    if path.is_file():
        try:
            rows = read_part(path)
        except OutputError as error:
            raise OutputError(f"{error}; rerun the sweep to rebuild it from its parts") from error
    else:
        rows = read_rows(out_dir)
    if not rows:
        raise OutputError(f"'{out_dir}' holds no sweep results ({TABLE} or {PARTS}/)")
    return pa.Table.from_pylist(rows, schema=schema_of(rows))
