"""The push and carry commands keep the metrics they wrote before their runs were rebuilt on the
one loop (``tests/fixtures/baseline``; re-recorded once since, for two physics changes of the
MuJoCo plant, with the metrics under their current names): every number to 1e-9, short runs of
each."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import numbers_of

from locoman.cli import main

pytestmark = pytest.mark.slow  # end to end: run by `-m slow` (CI runs it)

BASELINE = Path(__file__).parent / "fixtures" / "baseline"
RUNS = {
    "push_sideways_3s": ["push", "--surface", "sideways", "--duration", "3"],
    "push_qp_curve_3s": ["push", "--surface", "curve", "--duration", "3", "--controller", "qp"],
    "carry_line_4s": ["carry", "--duration", "4"],
    "carry_curve_fixed_velocity_4s": [
        "carry", "--path", "curve", "--slave", "fixed_velocity", "--duration", "4",
    ],
}  # fmt: skip


@pytest.mark.parametrize("name", list(RUNS))
def test_the_application_keeps_its_baseline_metrics(name, tmp_path):
    out = tmp_path / name
    assert main([*RUNS[name], "--out", str(out), "--no-html"]) == 0
    old = numbers_of(json.loads((BASELINE / f"{name}.json").read_text()))
    new = numbers_of(json.loads((out / "metrics.json").read_text()))
    for key, value in old.items():
        if key.endswith("wall_time_s"):
            continue
        got = new[key]
        assert abs(got - value) <= 1e-9, f"{name}: {key} {got!r} != {value!r}"
