"""Run a sweep on ``dask.distributed``: an embedded LocalCluster or an existing scheduler.

Runs go to the workers in batches (a few per worker, so scheduling costs little next to a
run); each finished batch is a Parquet part at once.  Rerunning the same runs into the
same directory runs only the ids not yet written.  A worker that dies mid-batch has its
batch redone by Dask on another worker; rows are kept once per run id.  A batch Dask
gives up on (its worker died again and again) is recorded as failed rows.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import math
import os
import shutil
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from locoman.errors import LocomanError, OutputError

from .spec import Run
from .table import PARTS, TABLE, consolidate, read_rows, write_part
from .worker import STATUS_FAILED, parameter_columns, run_batch

MARKER = ".locoman-sweep"
"""The file that marks a directory as a sweep's (holding the id of its set of runs)."""


@dataclass(frozen=True)
class SweepStatus:
    """Where a sweep stands: runs done (this time and before), failed, total, elapsed [s]."""

    done: int
    failed: int
    total: int
    resumed: int
    elapsed_s: float


def sweep_id(runs: list[Run]) -> str:
    """Return the id of a set of runs (the hash of their sorted run ids)."""
    return hashlib.sha256(",".join(sorted(r.run_id for r in runs)).encode()).hexdigest()[:16]


def prepare_dir(out_dir: Path, runs: list[Run], force: bool) -> None:
    """Return None once ``out_dir`` is ready for the sweep of ``runs``.

    A directory marked for the same runs is resumed; a sweep directory of other runs is
    cleared of its results only with ``force``; a non-empty directory that is not a sweep's
    is written into only with ``force``.

    :raises OutputError: as above without ``force``, or ``out_dir`` is a file.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"sweep output '{out_dir}' is a file; choose a directory for out_dir")
    marker, wanted = out_dir / MARKER, sweep_id(runs)
    if marker.is_file():
        if json.loads(marker.read_text()).get("sweep_id") != wanted:
            if not force:
                raise OutputError(
                    f"'{out_dir}' holds the results of a different sweep; pass force=True to "
                    "replace them or choose another out_dir", parameter="out_dir",
                )  # fmt: skip
            shutil.rmtree(out_dir / PARTS, ignore_errors=True)
            (out_dir / TABLE).unlink(missing_ok=True)
    elif out_dir.is_dir() and any(out_dir.iterdir()) and not force:
        raise OutputError(
            f"'{out_dir}' is not empty and not a sweep directory; pass force=True to write "
            "into it or choose another out_dir", parameter="out_dir",
        )  # fmt: skip
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        marker.write_text(json.dumps({"sweep_id": wanted, "runs": len(runs)}) + "\n")
    except OSError as error:
        raise OutputError(f"cannot write to '{out_dir}': {error.strerror or error}") from error


@contextlib.contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None) -> Iterator:
    """Yield a ``dask.distributed.Client``: of the scheduler at ``scheduler``
    (``tcp://HOST:PORT``), or of an embedded LocalCluster of ``workers`` processes with one
    thread each (default: one per core), closed afterwards.

    :raises LocomanError: the scheduler cannot be reached, or ``workers`` < 1.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=15)
        except (OSError, TimeoutError) as error:
            raise LocomanError(
                f"cannot reach the Dask scheduler at {scheduler!r}: {error}"
            ) from error
        with client:
            yield client
        return
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise LocomanError(f"workers must be an integer >= 1, got {workers!r}", parameter="workers")
    # The workers' statistical profiler samples the running task every 10 ms: ~6 % of a run.
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True,
            dashboard_address=None, silence_logs=logging.CRITICAL,
        )  # fmt: skip
    with cluster, Client(cluster) as client:
        yield client


def _batches(runs: list[Run], size: int) -> list[list[Run]]:
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def batch_size(pending: int, workers: int) -> int:
    """Return the runs per batch: about four batches per worker, 1 to 64 runs each."""
    return max(1, min(64, math.ceil(pending / (4 * max(workers, 1)))))


def _failed_rows(batch: list[Run], error: BaseException) -> list[dict]:
    text = f"{type(error).__name__}: {error}"
    return [
        {"run_id": r.run_id, **parameter_columns(r.options), "status": STATUS_FAILED,
         "error": text, "wall_time_s": 0.0}
        for r in batch
    ]  # fmt: skip


def pending_runs(runs: list[Run], out_dir: Path) -> list[Run]:
    """Return the runs of ``runs`` that ``out_dir`` holds no row of yet."""
    written = {row["run_id"] for row in read_rows(out_dir)}
    return [r for r in runs if r.run_id not in written]


def run_sweep(
    runs: list[Run],
    out_dir: Path,
    client=None,
    *,
    size: int | None = None,
    progress: Callable[[SweepStatus], None] | None = None,
) -> SweepStatus:
    """Return the final status after running on ``client`` every run of ``runs`` that
    ``out_dir`` (prepared by :func:`prepare_dir`) does not hold yet, then writing
    ``runs.parquet``.

    ``size`` is the runs per batch (default :func:`batch_size`); ``client`` may be None
    when no run is pending (:func:`pending_runs`).
    """
    from dask.distributed import as_completed

    out_dir = Path(out_dir)
    written = {row["run_id"]: row["status"] for row in read_rows(out_dir)}
    pending = [r for r in runs if r.run_id not in written]
    resumed = len(runs) - len(pending)
    failed = sum(1 for r in runs if written.get(r.run_id) == STATUS_FAILED)
    if pending and client is None:
        raise LocomanError(f"{len(pending)} runs are pending and no Dask client was given")
    workers = max(len(client.scheduler_info().get("workers", {})), 1) if pending else 1
    batches = _batches(pending, size or batch_size(len(pending), workers))
    t0, done = time.perf_counter(), resumed

    def status() -> SweepStatus:
        return SweepStatus(done, failed, len(runs), resumed, time.perf_counter() - t0)

    if progress:
        progress(status())
    futures = {
        client.submit(run_batch, [(r.run_id, r.options) for r in batch], pure=False): batch
        for batch in batches
    }
    for future in as_completed(futures):
        batch = futures[future]
        try:
            rows = future.result()
        except Exception as error:  # Dask gave up on the batch (e.g. its workers kept dying)
            rows = _failed_rows(batch, error)
        write_part(out_dir, rows)
        done += len(rows)
        failed += sum(1 for row in rows if row["status"] == STATUS_FAILED)
        future.release()
        if progress:
            progress(status())
    consolidate(out_dir, [r.run_id for r in runs])
    return status()
