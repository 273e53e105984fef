"""Smoke tests of the QP benchmark and of the controller comparison (the long runs are theirs)."""

from __future__ import annotations

import pytest

from locoman.bench.qp_step import bench_qp_step
from locoman.sim.comparison import CONTROLLERS, compare_controllers, render_markdown


def test_bench_qp_step_reports_the_step_and_its_floor():
    result = bench_qp_step("puma", repeats=30)
    for key in ("qp_step_us", "qp_floor_us", "compute_all_terms_us", "bare_solve_us"):
        assert result[key] > 0.0
    assert result["qp_floor_us"] == pytest.approx(
        result["compute_all_terms_us"] + result["bare_solve_us"]
    )
    assert result["qp_step_over_floor"] == pytest.approx(
        result["qp_step_us"] / result["qp_floor_us"]
    )
    assert result["failures"] == 0 and result["variables"] == 8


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
