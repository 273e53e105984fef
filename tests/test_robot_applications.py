"""push and carry with a published robot (TIAGo; Vega-1 when dexmate-urdf is installed).

Fast: the push's null-space posture accelerates TIAGo's tip not at all (the invariant the
plain projector broke), TIAGo keeps its push for 2 s, and hostile robot options are
refused with one line, exit 2, nothing written.  Marked ``slow``: the documented 10 s
push with both controllers, and Vega-1's short pushes.
"""

from __future__ import annotations

import functools
import importlib.util
import json

import numpy as np
import pinocchio as pin
import pytest
from test_cli import assert_one_line_error

from locoman.applications.push.force_controller import ForceController, ForceSettings
from locoman.applications.push.report import push_flags, push_metrics
from locoman.applications.push.scenario import PushSettings, build_push, run_push
from locoman.cli import main
from locoman.model.reference import arm_configuration, reference_point
from locoman.model.robot_choice import load_chosen_robot
from locoman.model.urdf_generation import urdf_path
from locoman.outputs.physics_report import physics_metrics


@functools.cache
def tiago(lock: tuple[str, ...] = ()):
    return load_chosen_robot("planar2", "tiago", None, None, list(lock), {})


def test_the_push_posture_accelerates_the_tip_not_at_all():
    robot = tiago()
    reference = reference_point(robot)
    law = ForceController(robot, ForceSettings(), 0.01, 5, 0.015)
    rng = np.random.default_rng(7)
    q_arm = reference.arm_configuration + rng.uniform(-0.2, 0.2, robot.n_arm)
    q_arm[0] = reference.arm_configuration[0]  # the torso stays inside its 0.35 m
    q = arm_configuration(robot, q_arm)
    law._q = q
    data = robot.model.createData()
    law.jacobian = pin.computeFrameJacobian(
        robot.model, data, q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    )[:3, robot.arm_v]
    torques = law._posture(q_arm, rng.uniform(-0.5, 0.5, robot.n_arm))
    mass = pin.crba(robot.model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    arm = robot.arm_v
    # the joint and tip accelerations from the posture torques alone (the platform held)
    joints = np.linalg.solve(mass[np.ix_(arm, arm)], torques)
    tip = law.jacobian @ joints
    assert np.linalg.norm(joints) > 1.0  # rad/s^2: the posture acts
    assert np.linalg.norm(tip) <= 1e-9 * np.linalg.norm(law.jacobian, 2) * np.linalg.norm(joints)


def _push(controller: str, duration: float, lock: tuple[str, ...] = ()):
    settings = PushSettings(surface="away").varied(controller=controller, duration=duration)
    result = run_push(build_push(settings, robot=tiago(lock)))
    values = push_metrics(result, settings.force.contact_force)
    values.update(physics_metrics(result))
    return values, push_flags(values, settings.force.contact_force)


def test_tiago_keeps_its_push_on_the_plate():
    # the plain projector shook TIAGo's wrist off the plate at 0.28 s (contact 14.5 %)
    values, _ = _push("paper", 2.0)
    assert values["contact_time_fraction"] >= 0.99  # 1.0 measured
    assert values["force_error_max_n"] <= 1.0  # the flag's bound; 0.12 N measured
    assert values["wheel_slip_longitudinal_max_mps"] < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["paper", "qp"])
def test_tiago_pushes_for_10_s_with_its_wrist_roll_locked(controller):
    values, flags = _push(controller, 10.0, ("arm_7_joint",))
    assert flags == [], flags  # measured: 0.135 / 0.270 N force error, contact 100 %


@pytest.mark.slow
def test_tiago_s_free_wrist_roll_is_rolled_onto_its_stop():
    # the tip sphere rolls on the plate as the tip drifts sideways; the wrist roll
    # (4e-6 kg m^2 about its axis, the tip on that axis) follows it onto its limit
    values, flags = _push("paper", 10.0)
    assert values["contact_time_fraction"] >= 0.99
    assert any("arm_7_joint" in flag for flag in flags), flags


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["paper", "qp"])
def test_vega_1_pushes(tmp_path, capsys, controller):
    if importlib.util.find_spec("dexmate_urdf") is None:
        pytest.skip("dexmate-urdf is not installed (pip install dexmate-urdf)")
    out = tmp_path / "push"
    argv = ["push", "--robot", "vega_1", "--surface", "away", "--controller", controller,
            "--duration", "2", "--no-html", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    values = json.loads((out / "metrics.json").read_text())
    assert values["contact_time_fraction"] >= 0.99  # 1.0 measured with both


PUMA = str(urdf_path("puma.urdf"))


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["push", "--surface", "away", "--robot", PUMA], "has no driving wheels"),
        (["carry", "--robot", PUMA, "--wheels", "puma_joint_2", "puma_joint_3"],
         "it does not roll"),
        (["carry", "--robot", "tiago", "--arms", "puma,planar2"], "--arms (mounted on the"),
        (["carry", "--robot", "tiago", "--arm", "puma"], "either --arm"),
        (["push", "--surface", "away", "--robot", "tiago", "--arm", "puma"], "either --arm"),
        (["carry", "--arm", "puma", "--arms", "puma,planar2"], "not both"),
        (["push", "--surface", "away", "--wheels", "a", "b"], "--wheels is set but --robot"),
        (["carry", "--lock", "puma_joint_1"], "--lock is set but --robot is not"),
        (["push", "--surface", "away", "--robot", "tiago", "--ee", "tool0"], "no frame 'tool0'"),
        (["carry", "--robot", "tiago", "--ee", "tool0"], "no frame 'tool0'"),
        (["push", "--surface", "away", "--robot", "tiago", "--lock", "wheel_right_joint"],
         "cannot be locked"),
        (["carry", "--robot", "tiago", "--lock", "wheel_right_joint"], "cannot be locked"),
        (["push", "--surface", "away", "--robot", "tiago", "--wheels", "wheel_right_joint"],
         "expected 2 arguments"),
        (["carry", "--robot", "tiago", "--wheels", "wheel_right_joint"], "expected 2 arguments"),
    ],
)  # fmt: skip
def test_hostile_robot_options_are_refused_before_any_work(capsys, tmp_path, argv, needle):
    out = tmp_path / "out"
    try:
        code = main([*argv, "--out", str(out)])
    except SystemExit as exit_:  # argparse's own refusals exit from the parser
        code = exit_.code
    assert_one_line_error(code, capsys.readouterr().err, needle)
    assert not out.exists()


def test_a_carry_whose_grasps_start_under_the_floor_is_refused(capsys, tmp_path):
    # Vega-1's left arm at its preferred configuration holds its end effector 0.69 m below
    # its base frame: MuJoCo threw the bar out of the floor and it dropped at 0.00 s (1759 N)
    if importlib.util.find_spec("dexmate_urdf") is None:
        pytest.skip("dexmate-urdf is not installed (pip install dexmate-urdf)")
    out = tmp_path / "out"
    code = main(["carry", "--robot", "vega_1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "starts 0.657 m too low" in lines[0], err
