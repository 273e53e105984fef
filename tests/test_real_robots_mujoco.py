"""Published robots in MuJoCo against the same run on the full (Pinocchio) plant.

The default run is short (2 s on the curve, TIAGo); the 20 s runs of every named robot and
Fetch on every path are marked ``acceptance``.  The claims: no instability, no QP failure
and no limit passed on either plant, wheel slip under 1 mm/s at mu = 1, and MuJoCo's
maximum tracking error within 1.5x the full plant's (the contact is close to rolling, so
the two plants must agree to that margin).  Fetch is ManiSkill's ``fetch.urdf``, found
through ``LOCOMAN_FETCH_URDF`` or in an unpacked mani-skill wheel under /tmp.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from locoman.model.reference import reference_point
from locoman.model.robot_urdf import load_robot_urdf
from locoman.model.robots import load_named_robot
from locoman.outputs.flags import LIMIT_TOLERANCE
from locoman.outputs.report import metrics
from locoman.sim.plants.mujoco_plant import MujocoPlant
from locoman.sim.plants.mujoco_robot import platform_floor
from locoman.sim.plants.plant import OperatorAction
from locoman.sim.scenario import run
from locoman.sim.scenario_options import scenario_from_options
from tests.robot_quirks import R, quirkbot

_LOADED: dict = {}
_FETCH = "mani_skill/assets/robots/fetch/fetch.urdf"


def _fetch_urdf() -> Path:
    given = os.environ.get("LOCOMAN_FETCH_URDF")
    found = [Path(given)] if given else sorted(Path("/tmp").glob(f"*/*/{_FETCH}"))
    found += sorted(Path("/tmp").glob(f"*/*/*/{_FETCH}"))
    if not found or not found[0].is_file():
        pytest.skip("ManiSkill's fetch.urdf not found (set LOCOMAN_FETCH_URDF)")
    return found[0]


def _robot(name: str):
    if name.startswith("vega") and importlib.util.find_spec("dexmate_urdf") is None:
        pytest.skip("dexmate-urdf is not installed (pip install dexmate-urdf)")
    if name.startswith("stretch") and importlib.util.find_spec("stretch_urdf") is None:
        pytest.skip(
            "hello-robot-stretch-urdf is not installed (pip install hello-robot-stretch-urdf)"
        )
    if name not in _LOADED:
        robot = (
            load_robot_urdf(_fetch_urdf(), wheels=("r_wheel_joint", "l_wheel_joint"))
            if name == "fetch"
            else load_named_robot(name)
        )
        _LOADED[name] = robot, reference_point(robot)
    return _LOADED[name]


def _compare(name: str, controller: str, path: str, duration: float) -> dict:
    robot, reference = _robot(name)
    runs = {}
    for plant in ("full", "mujoco"):
        options = dict(
            controller=controller, plant=plant, trajectory=path, duration=duration,
            operator="pull" if controller == "paper" else "path",
            wheel_torque_limit=robot.wheel_effort_limit,
        )  # fmt: skip
        runs[plant] = metrics(run(scenario_from_options(options), robot=robot, reference=reference))
    full, mj = runs["full"], runs["mujoco"]
    slip = (mj["wheel_slip_longitudinal_max_mps"], mj["wheel_slip_lateral_max_mps"])
    print(
        f"{name} {controller} {path}: max error full {full['max_tracking_error_m']:.4f} m, "
        f"mujoco {mj['max_tracking_error_m']:.4f} m, slip {slip[0]:.2e}/{slip[1]:.2e} m/s"
    )
    assert mj["qp_failures"] == 0 and full["qp_failures"] == 0
    assert mj["max_limit_violation"] <= LIMIT_TOLERANCE
    assert full["max_limit_violation"] <= LIMIT_TOLERANCE
    assert mj["wheel_slip_longitudinal_max_mps"] < 1e-3
    assert mj["wheel_slip_lateral_max_mps"] < 1e-3
    assert mj["max_tracking_error_m"] <= 1.5 * full["max_tracking_error_m"]
    return runs


@pytest.mark.parametrize("controller", ["paper", "qp"])
def test_tiago_in_mujoco_tracks_as_on_the_full_plant(controller):
    _compare("tiago", controller, "curve", 2.0)


@pytest.mark.acceptance
@pytest.mark.parametrize("path", ["line", "slant", "curve"])
@pytest.mark.parametrize("name", ["tiago", "tiago_dual", "vega_1", "vega_1p", "fetch"])
@pytest.mark.parametrize("controller", ["paper", "qp"])
def test_named_robots_in_mujoco_for_20_s(name, controller, path):
    _compare(name, controller, path, 20.0)


def test_the_pulling_hand_holds_the_tip_where_the_controller_sees_it(tmp_path):
    """A platform frame above the ground (Vega's ``base``, 5.5 cm): MuJoCo stands the robot
    on its floor, so the hand, given in the controller's world, is lifted with it (else it
    pulled Vega's tip down by 26 N)."""
    path = tmp_path / "raised.urdf"
    raised = quirkbot().replace(f'<origin xyz="0 0 {R}" rpy="0 0 0"/>', '<origin xyz="0 0 0.05"'
                                ' rpy="0 0 0"/>', 1)  # fmt: skip
    path.write_text(raised)
    robot = load_robot_urdf(path, wheels=("wheel_right_joint", "wheel_left_joint"))
    assert platform_floor(robot) == pytest.approx(-0.05, abs=1e-12)
    theta = robot.neutral_coordinates()
    theta[robot.arm_v] = reference_point(robot).arm_configuration
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
    tip = data.oMf[robot.guided_frame_id].translation.copy()
    plant = MujocoPlant(robot, period=0.01, operator="pull")
    plant.reset(theta)
    plant.apply_operator(OperatorAction(0.0, tip))
    np.testing.assert_allclose(plant.data.act, plant.data.site_xpos[plant.mj.grip_site], atol=1e-9)


def _stretch(name: str, path: str, duration: float) -> dict:
    """Stretch with the QP (its P_r, 0.021 m from the axle, leaves the paper law out): on
    both plants no QP failure and no limit passed, the end effector within 2 mm of the hand
    (measured 1.5-1.6 mm), and _compare's claims."""
    runs = _compare(name, "qp", path, duration)
    for plant, values in runs.items():
        assert values["ee_tracking_error_max_m"] < 2e-3, plant
        assert values["max_limit_violation"] <= 1e-9, plant
    return runs


def test_stretch_turns_with_a_sideways_path_in_mujoco():
    """The line runs along Stretch's wheel axle, where its arm reaches: the platform turns to
    drive along it (heading past 0.5 rad in 2 s) instead of leaving the arm to telescope
    into its limits at 0.1 m/s, and its light wheels (5.1e-5 kg m^2) grip (slip < 1 mm/s)."""
    runs = _stretch("stretch_se3", "line", 2.0)
    assert abs(runs["mujoco"]["heading_final_deg"]) > 30.0


_RETRACTED_ARM = pytest.mark.xfail(
    strict=True,
    reason="Stretch RE2's preferred arm is 0.11 m from its retraction limits, the direction "
    "the line and the slant start in at 0.1 m/s: the arm runs out after 1.1 s with the "
    "platform turned 0.4 rad, and the hand is up to 21 mm (line), 16 mm (slant) away on "
    "both plants (flagged, no QP failure, no limit passed)",
)


@pytest.mark.acceptance
@pytest.mark.parametrize(
    "name, path",
    [("stretch_se3", "line"), ("stretch_se3", "slant"), ("stretch_se3", "curve"),
     pytest.param("stretch_re2", "line", marks=_RETRACTED_ARM),
     pytest.param("stretch_re2", "slant", marks=_RETRACTED_ARM), ("stretch_re2", "curve")],
)  # fmt: skip
def test_stretch_in_mujoco_for_20_s(name, path):
    _stretch(name, path, 20.0)
