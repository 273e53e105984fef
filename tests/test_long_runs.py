"""Soak tests: one simulated hour of operator motion (marked ``long``: run by .ci/run).

Run them with ``python -m pytest -m long -s`` (``-s`` shows the throughput).
"""

from __future__ import annotations

import resource

import pytest
from conftest import cached_robot, paper_scenario, qp_scenario

from locoman.model.reference import reference_point
from locoman.sim.paths import random_smooth_path
from locoman.sim.scenario import build, run, start_of_path

HOUR = 3600.0

pytestmark = pytest.mark.long


def _max_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _soak(scenario, arm: str, tip: str, seed: int, warm_up: float, record_property, label: str):
    """Return the hour's RunSummary after a warm-up run; check memory stays flat."""
    robot = cached_robot(arm)
    ref = reference_point(robot)
    start = start_of_path(robot, ref, tip)
    warm = run(
        scenario,
        robot=robot,
        path=random_smooth_path(start, duration=warm_up, seed=seed),
        reference=ref,
        summary_only=True,
    )
    assert warm.finite
    # build() checks the whole hour of path up front (reach, speed), in blocks of samples
    # (tests/test_workspace.py keeps that to a few MB); the run itself must not grow
    parts = build(
        scenario,
        robot=robot,
        path=random_smooth_path(start, duration=HOUR, seed=seed),
        reference=ref,
        record=False,
    )
    before = _max_rss_mb()
    summary = run(parts, summary_only=True)
    growth = _max_rss_mb() - before
    throughput = HOUR / summary.wall_time_s
    record_property(f"{label}_hour_realtime_factor", throughput)
    print(
        f"\n{label}: 1 h simulated in {summary.wall_time_s:.1f} s ({throughput:.1f}x real "
        f"time); peak RSS growth {growth:.1f} MB; max |A v| "
        f"{summary.max_constraint_violation:.2e} m/s; holonomic drift "
        f"{summary.holonomic_drift_rad:.2e} rad; max P_r error "
        f"{summary.max_tracking_error_m * 1e3:.1f} mm; max end-effector error "
        f"{summary.max_end_effector_error_m * 1e3:.2f} mm; info {summary.info}"
    )
    assert summary.samples == round(HOUR / 0.01) + 1
    assert summary.finite, f"non-finite value at sample {summary.first_nonfinite_sample}"
    assert summary.max_constraint_violation <= 1e-9
    assert summary.holonomic_drift_rad <= 1e-8
    # a run 30-60x longer than the warm-up must not need memory: the summary keeps no series
    assert growth < 20.0
    return summary


def test_one_hour_with_the_paper_law(record_property):
    run = _soak(paper_scenario(), "planar2", "guided", 7, 120.0, record_property, "paper")
    assert run.max_tracking_error_m < 0.05


def test_one_hour_with_the_qp(record_property):
    run = _soak(qp_scenario(), "puma", "ee", 11, 60.0, record_property, "qp")
    assert run.info["max_constraint_residual"] <= 1e-9
    assert run.info["qp_failures"] == 0
    assert run.info["max_limit_violation"] <= 1e-9
    assert run.max_end_effector_error_m < 0.01
