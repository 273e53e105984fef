"""The command line with robots that bring their own base: --robot, --wheels, --lock,
--package-dir, the notes they print and the one-line refusals."""

from __future__ import annotations

import json

import pytest
from robot_quirks import write

from locoman.cli import main
from locoman.model.robot import load_robot

WHEELS = ["wheel_right_joint", "wheel_left_joint"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line(code, err, *needles):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("locoman: error:"), err
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_info_lists_the_named_robots(capsys):
    code, out, _ = run(capsys, "info")
    assert code == 0 and "tiago" in out and "own base" in out


def test_simulate_a_robot_with_its_own_base(capsys, tmp_path):
    path = write(tmp_path)
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, "simulate", "--robot", path, "--wheels", *WHEELS,
                         "--duration", "0.5", "--out", out_dir)  # fmt: skip
    assert code == 0, err
    assert (
        "locked at neutral (neither wheels nor on the chain to 'arm_tool_link'): head_joint" in out
    )
    assert "end effector 'arm_tool_link'" in out
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["max_limit_violation"] <= 1e-9


def test_reproduce_with_a_named_robot(capsys, tmp_path):
    code, out, err = run(capsys, "reproduce", "--robot", "tiago", "--scenario", "line",
                         "--out", tmp_path / "rep")  # fmt: skip
    assert code == 0, err
    assert "saturate at the description's effort limit 6 N m" in out
    assert json.loads((tmp_path / "rep" / "line" / "metrics.json").read_text())["qp_failures"] == 0


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["simulate", "--robot", "bot.urdf"], ["'bot.urdf'", "does not exist"]),
        (["simulate", "--robot", "tiago", "--arm", "puma"], ["either --arm", "--robot"]),
        (["simulate", "--robot", "nope"], ["unknown robot 'nope'", "tiago"]),
        (["simulate", "--robot", "tiago", "--package-dir", "x"], ["'x' must read NAME=DIR"]),
    ],
    ids=["missing-file", "arm-and-robot", "unknown-robot", "bad-package-dir"],
)
def test_bad_robot_options_are_one_line(capsys, tmp_path, argv, needles):
    code, _, err = run(capsys, *argv, "--out", tmp_path / "o")
    one_line(code, err, *needles)
    assert not (tmp_path / "o").exists()


def test_a_robot_file_without_wheels_named_lists_the_joints_that_could_be_wheels(capsys, tmp_path):
    path = write(tmp_path)
    code, _, err = run(capsys, "simulate", "--robot", path, "--out", tmp_path / "o")
    one_line(code, err, "needs its driving wheels: --wheels RIGHT LEFT", *sorted(WHEELS))
    assert not (tmp_path / "o").exists()


def test_a_missing_package_names_the_flag_on_the_command_line(capsys, tmp_path):
    path = write(tmp_path, wheel_geometry="mesh")
    code, _, err = run(capsys, "check-urdf", path, "--wheels", *WHEELS)
    one_line(code, err, "package 'quirkbot_meshes' not found", "--package-dir quirkbot_meshes=DIR")


def test_further_wheels_name_the_base_and_advise_nothing_wrong(capsys, tmp_path):
    code, _, err = run(capsys, "check-urdf", write(tmp_path, extra_wheels=2), "--wheels", *WHEELS)
    one_line(code, err, "not a differential drive", "four-wheel or skid-steer base",
             "extra_wheel_0_joint, extra_wheel_1_joint")  # fmt: skip
    assert "--lock" not in err
    code, out, _ = run(capsys, "check-urdf", write(tmp_path, extra_wheels=2), "--wheels", *WHEELS,
                       "--lock", "extra_wheel_0_joint", "extra_wheel_1_joint")  # fmt: skip
    assert code == 0 and "warning: wheels extra_wheel_0_joint, extra_wheel_1_joint rest" in out
    code, _, err = run(capsys, "check-urdf", write(tmp_path, rollers=True), "--wheels", *WHEELS)
    one_line(code, err, "rollers on the wheels, roller_joint: a mecanum or omni-wheel base")


def test_the_same_wheel_twice_is_named_as_such(capsys, tmp_path):
    path = write(tmp_path)
    code, _, err = run(capsys, "check-urdf", path, "--wheels", WHEELS[0], WHEELS[0],
                       "--lock", "head_joint")  # fmt: skip
    one_line(code, err, f"the right and the left driving wheel are the same joint '{WHEELS[0]}'")


def test_check_urdf_takes_the_names_simulate_takes(capsys):
    code, out, err = run(capsys, "check-urdf", "tiago")
    assert code == 0, err
    assert "wheel radius r: 0.0985 m   track 2b: 0.4044 m" in out


def test_check_urdf_fails_when_the_report_is_meaningless(capsys, tmp_path):
    # the head frame sits on its own vertical axis, above the axle: only the lift moves it
    path = write(tmp_path, head_x=0.05)
    code, out, err = run(capsys, "check-urdf", path, "--wheels", *WHEELS, "--ee", "head_link")
    assert "maximal manipulability w_max: 0" in out  # the report is printed, then refused
    one_line(code, err, "w_max = 0 is below 1e-06", "from the wheel axle (less than 0.01 m)")


def test_a_whole_robot_given_as_an_arm(capsys, tmp_path):
    code, _, err = run(capsys, "simulate", "--arm", write(tmp_path), "--ee", "arm_tool_link",
                       "--out", tmp_path / "o")  # fmt: skip
    one_line(code, err, "looks like a whole mobile robot", "--robot PATH --wheels RIGHT LEFT")


def test_a_published_arm_by_path_loads_with_its_frames(capsys):
    import example_robot_data

    path = example_robot_data.getModelPath("ur_description/urdf/ur5_robot.urdf")
    path = f"{path}/ur_description/urdf/ur5_robot.urdf"
    robot = load_robot(path, ee="tool0")
    assert robot.n_arm == 6
    assert any("taken as frames" in n and "tool0" in n for n in robot.notes)
    code, _, err = run(capsys, "simulate", "--arm", path, "--ee", "base_link", "--out", "x")
    one_line(code, err, "'base_link'", "not moved by any arm joint")
