"""Sweep throughput: runs per minute on 1 and 2 local workers, and the per-run overhead.

The SPEC is fixed: the paper's law on planar2, 20 s runs on the line path, a grid over the
delay.  Each cluster is started and its workers warmed (robot loaded) before the clock
starts, so the numbers are those of a long sweep: batches, transfer, Parquet parts.
``sweep_overhead_per_run`` is the sweep's wall time per run on one worker over the same
run's time in this process, minus one; ``sweep_scheduling_overhead`` is that wall time over
the sum of the runs' own times on the worker, minus one (batches, transfer, Parquet only).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path


def _warm() -> None:
    from locoman.sweep.robot_options import loaded_robot

    loaded_robot("planar2", None)


def bench_sweep(runs: int = 16, duration: float = 20.0) -> dict:
    """Return ``sweep_runs_per_min_1_worker``, ``..._2_workers``, their ratio and the
    overheads (fractions of a run's time) for ``runs`` runs."""
    from locoman.sweep import expand, open_client, prepare_dir, run_sweep
    from locoman.sweep.spec import spec_from_dict
    from locoman.sweep.table import read_rows
    from locoman.sweep.worker import run_one

    spec = {"base": {"duration": duration}, "grid": {"delay": list(range(runs))}}
    sweep = expand(spec_from_dict(spec, "bench"))
    _warm()
    serial = statistics.median(
        run_one(r.run_id, r.options)["wall_time_s"] for r in sweep[:3]
    )  # fmt: skip
    results: dict = {"sweep_runs": runs, "sweep_serial_run_s": serial}
    walls = {}
    for workers in (1, 2):
        with open_client(workers) as client, tempfile.TemporaryDirectory() as out:
            client.run(_warm)
            prepare_dir(Path(out), sweep, force=False)
            t0 = time.perf_counter()
            run_sweep(sweep, Path(out), client)
            walls[workers] = time.perf_counter() - t0
            if workers == 1:
                in_runs = sum(row["wall_time_s"] for row in read_rows(Path(out)))
        label = "1_worker" if workers == 1 else f"{workers}_workers"
        results[f"sweep_runs_per_min_{label}"] = 60.0 * runs / walls[workers]
    results["sweep_speedup_2_over_1"] = walls[1] / walls[2]
    results["sweep_overhead_per_run"] = walls[1] / runs / serial - 1.0
    results["sweep_scheduling_overhead"] = walls[1] / in_runs - 1.0
    return results
