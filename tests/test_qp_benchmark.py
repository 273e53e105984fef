"""Smoke tests of the QP benchmark and of the controller comparison (the long runs are theirs)."""

from __future__ import annotations

from locoman.bench.qp_step import bench_qp_step
from locoman.sim.comparison import CONTROLLERS, compare_controllers, render_markdown


def test_bench_qp_step_times_real_solves_of_the_puma_qp():
    """The benchmark's step is the controller's real step: every timed step found a
    solution, and the QP it times has the PUMA's size (2 wheels + 6 joints)."""
    result = bench_qp_step("puma", repeats=30)
    assert result["failures"] == 0 and result["variables"] == 8
    assert result["repeats"] == 30


def test_compare_controllers_produces_the_table():
    result = compare_controllers("panda", duration=1.0, paths=("curve",), transient=0.5)
    rows = result["rows"]
    assert [r["controller"] for r in rows] == list(CONTROLLERS)
    for row in rows:
        assert 0.9 < row["min_ratio"] <= row["mean_ratio"] <= 1.001  # w_max: a numerical optimum
        assert row["qp_failures"] == 0
    markdown = result["markdown"]
    assert markdown.count("| curve |") == len(CONTROLLERS)
    assert render_markdown(rows) in markdown
    assert set(result["targets"]) >= {"(c) mean w/w_max >= 0.95 on every path"}
