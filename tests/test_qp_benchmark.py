"""Smoke tests of the QP benchmark and of the controller comparison (the long runs are theirs)."""

from __future__ import annotations

import numpy as np
import pytest
from test_qp_problem import controller_at, setup

from locoman.bench.qp_step import _cold_iterations, _samples, _snapshot, bench_qp_step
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


def test_a_warm_start_takes_fewer_iterations_than_a_cold_one_along_a_run():
    """On the benchmark's cycle of nearby states (PUMA, torque limits, manipulability on),
    DAQP warm-started from the last active set, with sides, against each QP solved cold."""
    controller, _, _ = controller_at("puma", 1, wheel_torque_limit=1.0)
    state = controller.state
    samples = _samples(state.robot, setup("puma")[1], state, 60, seed=0)
    copies, warm = [], []
    for q, v in samples:
        command = controller.step(q, v)
        assert command.found
        warm.append(command.solution.extras["iterations"])
        copies.append(_snapshot(controller.qp))
    cold = _cold_iterations(copies)
    assert cold > 2.0, "constraints are active along the cycle"
    assert np.mean(warm[1:]) < 0.5 * cold
