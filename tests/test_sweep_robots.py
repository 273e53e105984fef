"""A sweep SPEC names a robot with its own base as simulate does (robot, wheels, wheel_radius,
track, lock, package_dir, xacro_arg, ee), as a key or an axis; every run's robot is loaded
and checked before any work, a refusal naming the run's axis values."""

from __future__ import annotations

import pytest
from robot_quirks import B, R, write

from locoman.errors import LocomanError
from locoman.sweep.checks import check_runs
from locoman.sweep.robot_options import ROBOT_KEYS, run_robot
from locoman.sweep.spec import expand, spec_from_dict
from locoman.sweep.table import schema
from locoman.sweep.worker import STATUS_OK, run_one

WHEELS = ["wheel_right_joint", "wheel_left_joint"]
SHORT = {"duration": 0.2, "trajectory": "line", "speed": 0.05}


@pytest.mark.parametrize(
    ("data", "words"),
    [
        ({"base": {"wheels": WHEELS}, "grid": {"delay": [1, 2]}}, "wheels is set but robot is not"),
        ({"base": {"robot": "nobot"}}, "robot 'nobot' is neither a named robot (tiago"),
        ({"base": {"robot": "tiago", "arm": "puma"}}, "either arm (mounted on the LABMATE)"),
        ({"base": {"robot": "tiago", "wheels": ["a"]}}, "wheels must be a list of 2 strings"),
        ({"base": {"robot": "tiago", "lock": "head_1_joint"}}, "lock must be a list of strings"),
        ({"grid": {"track": ["wide"]}}, "track must be a finite number"),
    ],
)
def test_bad_robot_keys_are_refused_naming_the_key(data, words):
    with pytest.raises(LocomanError) as caught:
        expand(spec_from_dict(data, "s.toml"))
    assert words in str(caught.value) and "s.toml" in str(caught.value)


def test_every_run_s_robot_is_checked_before_any_work_naming_its_axis_values(tmp_path):
    good, bare = write(tmp_path), tmp_path / "bare.urdf"
    bare.write_text('<robot name="bare"><link name="base_link"/></robot>')
    spec = spec_from_dict(
        {"base": {**SHORT, "wheels": WHEELS}, "grid": {"robot": [str(good), str(bare)]}}, "s.toml"
    )
    runs = expand(spec)
    with pytest.raises(LocomanError) as caught:
        check_runs(runs, spec)
    message = str(caught.value)
    assert f"s.toml', robot = '{bare}'" in message
    assert "no wheel joint 'wheel_right_joint'" in message


def test_a_track_axis_reaches_the_robot_and_each_run_has_its_columns(tmp_path):
    path = str(write(tmp_path))
    spec = spec_from_dict(
        {"base": {**SHORT, "robot": path, "wheels": WHEELS, "lock": ["head_joint"]},
         "grid": {"track": [0.5, 0.6]}}, "s.toml"
    )  # fmt: skip
    runs = expand(spec)
    assert len(runs) == 2
    check_runs(runs, spec)
    for r in runs:
        robot, _ = run_robot(r.options)
        assert 2.0 * robot.constraints.half_track == pytest.approx(r.options["track"], abs=1e-12)
        assert robot.wheel_radius == pytest.approx(R, abs=1e-12)
    row = run_one(runs[0].run_id, runs[0].options)
    assert row["status"] == STATUS_OK, row["error"]
    assert row["robot"] == path and row["wheels"] == '["wheel_right_joint", "wheel_left_joint"]'
    assert row["lock"] == '["head_joint"]'
    assert set(ROBOT_KEYS) <= set(schema().names)


def test_the_geometry_s_track_is_taken_when_no_track_is_given(tmp_path):
    options = expand(spec_from_dict({"base": {"robot": str(write(tmp_path)), "wheels": WHEELS}}))
    robot, _ = run_robot(options[0].options)
    assert 2.0 * robot.constraints.half_track == pytest.approx(2.0 * (B + 0.01), abs=1e-9)


def test_the_cli_refuses_a_robot_axis_in_one_line_before_any_run(tmp_path, capsys):
    from locoman.cli import main

    arm = tmp_path / "arm.urdf"
    arm.write_text('<robot name="arm"><link name="base_link"/></robot>')
    spec = tmp_path / "robots.toml"
    spec.write_text(f'[base]\nduration = 0.2\n[grid]\nrobot = ["{arm}", "tiago"]\n')
    code = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("locoman: error: sweep spec ") and f"robot = '{arm}'" in err[-1]
    assert "has no driving wheels: it has no moving joint" in err[-1]
    assert not (tmp_path / "out" / "runs.parquet").exists()


def test_a_robot_refusal_in_a_sweep_speaks_of_the_spec_s_keys(tmp_path, capsys):
    from locoman.cli import main

    spec = tmp_path / "robots.toml"
    spec.write_text(f'[base]\nduration = 0.2\n[grid]\nrobot = ["{write(tmp_path)}"]\n')
    code = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and 'needs its driving wheels: wheels = ["RIGHT", "LEFT"]' in err[-1], err
