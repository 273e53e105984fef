"""A step of the operator's hand under the whole-body QP: MuJoCo against the full plant.

A step has no finite derivative.  Differenced across it, a 0.2 mm step read as 1 m/s and
2e4 m/s^2 of feed-forward; the QP asked 660 N m of the wheels for one period and MuJoCo's
wheels spun on the floor (0.68 m/s of slip, the arm thrown 0.19 rad past a joint limit),
while the full plant (no floor) only swung.  The step enters the tracking error alone
(:meth:`locoman.sim.faults.HandJerk.targets`); the PD law of the end-effector task absorbs
it, and the QP keeps the wheels within their motors' stall torque.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from locoman.cli import main
from locoman.control.settings import ControllerSettings
from locoman.sim.faults import HandJerk
from locoman.sim.paths import make_path
from locoman.sim.plants.motors import LABMATE_WHEEL
from locoman.sim.scenario import FaultSettings, PlantSettings, Scenario, run

JUMP = (1.0, 2e-4, 0.0)  # at 1 s, 0.2 mm along x
DURATION = 1.3


def test_the_step_moves_the_target_not_its_derivatives():
    speed = 0.1
    line = make_path("line", np.zeros(3), speed, 5.0)  # along y
    jerk = HandJerk(line, 1.0, np.array([2e-4, 0.0, 0.0]))
    for t in (0.99995, 1.0, 1.00005):
        position, velocity, acceleration = jerk.targets(t)
        after = 2e-4 if t >= 1.0 else 0.0
        np.testing.assert_allclose(position, [after, speed * t, 0.0], atol=1e-12)
        np.testing.assert_allclose(velocity, [0.0, speed, 0.0], atol=1e-9)
        np.testing.assert_allclose(acceleration, 0.0, atol=1e-4)


def jump_run(plant: str, jump=JUMP):
    scenario = Scenario(
        arm="planar2",
        trajectory="line",
        duration=DURATION,
        controller=ControllerSettings(kind="qp"),
        plant=PlantSettings(kind=plant),
        faults=FaultSettings(hand_jump=jump),
    )
    return run(scenario)


@pytest.fixture(scope="module")
def runs():
    return {plant: jump_run(plant) for plant in ("mujoco", "full")}


def tracking_error(result) -> np.ndarray:
    return np.linalg.norm(result.arm_tip - result.hand, axis=1)


def test_a_small_step_is_absorbed_alike_on_mujoco_and_the_full_plant(runs):
    after = runs["full"].time >= JUMP[0]
    for plant, result in runs.items():
        error = tracking_error(result)
        # the step is seen, and the error never exceeds it plus the nominal lag (25 um)
        assert 0.5 * JUMP[1] < error[after].max() < JUMP[1] + 5e-5, plant
        # the PD's answer to 0.2 mm (K_p 0.2 mm = 0.08 m/s^2): a fraction of a N m
        assert np.abs(result.torques[after]).max() < 1.0, plant
        assert np.abs(result.arm_torques[after]).max() < 0.1, plant
        assert not result.qp_failed.any(), plant
    slip = np.abs(runs["mujoco"].wheel_slip[after]).max()
    assert slip < 1e-3  # m/s; 6e-6 measured, 0.68 with the differenced step
    gap = np.linalg.norm(runs["mujoco"].arm_tip - runs["full"].arm_tip, axis=1)
    assert gap.max() < 0.3e-3  # contact and slip on MuJoCo only: 0.14 mm measured


def test_a_step_beyond_the_motors_stays_within_their_stall_torque():
    result = jump_run("mujoco", (1.0, 0.2, 0.0))
    assert np.all(np.isfinite(result.platform))
    assert np.abs(result.torques).max() <= LABMATE_WHEEL[0] + 1e-9
    assert not result.qp_failed.any()
    assert tracking_error(result).max() > 0.19  # the hand left the arm: the flag's reason


@pytest.mark.parametrize(
    ("jump", "status", "flag"),
    [
        ("0.0002", 0, None),
        pytest.param("0.2", 3, "the hand left the arm's reach", marks=pytest.mark.slow),
    ],
)
def test_the_exit_status_of_a_jump_on_mujoco(tmp_path, capsys, jump, status, flag):
    out = tmp_path / "run"
    argv = ["simulate", "--controller", "qp", "--plant", "mujoco", "--duration", str(DURATION),
            "--hand-jump", "1", jump, "0", "--out", str(out)]  # fmt: skip
    assert main(argv) == status
    err = capsys.readouterr().err
    assert "Traceback" not in err and "instab" not in err
    flags = json.loads((out / "metrics.json").read_text())["flags"]
    if flag is None:
        assert flags == []
    else:
        assert any(flag in f for f in flags), flags


def test_the_qp_is_told_the_wheel_motors_stall_torque():
    from locoman.model.robot import load_robot
    from locoman.sim.registry import rated_wheels

    robot = load_robot("planar2")
    qp = ControllerSettings().qp
    assert rated_wheels(qp, robot, PlantSettings()).wheel_torque_limit == LABMATE_WHEEL[0]
    limited = PlantSettings(wheel_torque_limit=5.0)
    assert rated_wheels(qp, robot, limited).wheel_torque_limit == 5.0
    given = replace(qp, wheel_torque_limit=3.0)
    assert rated_wheels(given, robot, limited).wheel_torque_limit == 3.0
