"""Pushing a moving surface (the paper's second application) on the MuJoCo plant."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close, cached_robot
from test_cli import assert_one_line_error

from locoman.applications.push.force_controller import ForceController, ForceSettings
from locoman.applications.push.report import push_flags, push_metrics
from locoman.applications.push.scenario import PushSettings, run_push
from locoman.applications.push.surface import MovingPlate, ToolSettings, ToolTip
from locoman.applications.push.surface_path import SURFACES, SurfacePath
from locoman.cli import main
from locoman.control.qp.tasks import ContactForceTask
from locoman.errors import ParameterError
from locoman.model.reference import arm_configuration, reference_point
from locoman.outputs.physics_report import physics_metrics
from locoman.sim.plants.mujoco_plant import MujocoPlant
from locoman.sim.scenario import PlantSettings

PERIOD = 0.01
F_STAR = 10.0
RUN = 4.0
"""Simulated seconds of each closed-loop test: the ramp, then 3 s at full speed."""


def _pushing_plant(yaw: float = 0.0, surface: str = "away", speed: float = 1e-9):
    """Return (plant, tip settings, arm torques pushing 10 N along +X) with a still plate
    touching the tip at the preferred configuration, the platform held."""
    robot = cached_robot("planar2")
    ref = reference_point(robot)
    q = arm_configuration(robot, ref.arm_configuration)
    tip = robot.frame_placement(q, robot.ee_frame_id).translation
    tool_settings = ToolSettings()
    # the plate's face touches the sphere where its normal (-cos yaw, -sin yaw) meets it
    contact = tip + tool_settings.radius * np.array([math.cos(yaw), math.sin(yaw), 0.0])
    path = SurfacePath(surface, speed, tuple(contact), yaw=yaw)
    tool = ToolTip(robot.ee_frame, tool_settings)
    plant = MujocoPlant(robot, period=PERIOD, scene=(tool, MovingPlate(path, tool)),
                        platform_held=True, arm_damping=0.5)  # fmt: skip
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = ref.arm_configuration
    plant.reset(theta)
    jac = pin.computeFrameJacobian(
        robot.model, robot.model.createData(), q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    )[:3, robot.arm_v]
    torques = np.zeros(2 + robot.n_arm)
    torques[2:] = jac.T @ np.array([F_STAR, 0.0, 0.0])
    return plant, tool_settings, torques


def test_wrist_sensor_reads_the_contact_force_mujoco_reports():
    """Newton on the tip: the arm's force on it (the sensor's reading in its site frame,
    rotated into the world) plus the contact force MuJoCo reports plus its weight is its
    mass times its acceleration: sign and frame of the sensor."""
    plant, tool, torques = _pushing_plant()
    for _ in range(100):
        plant.step(torques, PERIOD)
    reading, extras = plant.read_sensors(), plant.true_state().extras
    m, d = plant.model, plant.data
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "wrist")
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tool_tip")
    rotation = d.site_xmat[site].reshape(3, 3)
    mujoco.mj_rnePostConstraint(m, d)
    acceleration = np.zeros(6)
    mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, body, acceleration, 0)
    contact = extras["contact_force"]
    assert extras["in_contact"] == 1.0
    arm_on_tip = rotation @ reading.wrench[:3]
    # MuJoCo's body acceleration counts gravity as an upward acceleration: m (a - g) = F + C
    assert_close(arm_on_tip + contact, tool.mass * acceleration[3:], 1e-6, "Newton on the tip")
    assert contact[0] < -0.9 * F_STAR  # the plate pushes the tip back, towards the robot


def test_wrist_torque_places_the_normal_on_a_tilted_plate():
    """A plate turned by 0.3 rad: the arm pushes along +X, friction holds the tip, so the
    force is not along the normal; the wrist torque still recovers the plate's normal."""
    yaw = 0.3
    plant, tool, torques = _pushing_plant(yaw=yaw)
    for _ in range(100):
        plant.step(torques, PERIOD)
    reading = plant.read_sensors()
    site = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, "wrist")
    rotation = plant.data.site_xmat[site].reshape(3, 3)
    law = ForceController(plant.robot, ForceSettings(), PERIOD, 0, tool.radius)
    force, normal = law.surface_contact(rotation, reading.wrench)
    truth = np.array([-math.cos(yaw), -math.sin(yaw), 0.0])
    tilt = math.acos(float(force @ truth) / np.linalg.norm(force))
    assert tilt > 0.2  # the force alone would be 0.3 rad off
    # MuJoCo puts the soft contact's point half its penetration (~0.2 mm) inside the
    # sphere, so the lever is a little shorter than r: ~1 % of the 0.3 rad tilt
    assert_close(normal, truth, 5e-3, "normal from the wrist torque")


def test_surface_paths_move_as_stated():
    """Closed forms: distance V (t - ramp/2) after the ramp, the curve's normal turned s/R."""
    origin = (0.6, 0.0, 0.4)
    for kind in SURFACES:
        path = SurfacePath(kind, 0.1, origin, ramp=1.0, radius=1.0)
        assert_close(path.distance(5.0), 0.1 * 4.5, 1e-12, kind)
        h = 1e-6
        speed = [np.linalg.norm(path.pose(t + h)[0] - path.pose(t - h)[0]) / (2 * h)
                 for t in (0.5, 1.0, 3.0)]  # fmt: skip
        assert_close(speed, [0.1 * (3 * 0.25 - 2 * 0.125), 0.1, 0.1], 1e-6, kind)
    curve = SurfacePath("curve", 0.1, origin, radius=1.0)
    turn = curve.distance(6.0)
    assert_close(curve.normal(6.0), [-math.cos(turn), -math.sin(turn), 0.0], 1e-12, "curve")


PUSH_MEASURED = {
    "away": (0.080, 0.9886, 0.0309),
    "towards": (0.086, 0.9948, 0.0211),
    "sideways": (0.019, 0.9934, 0.0437),
    "curve": (0.074, 0.9884, 0.0394),
}
"""Per surface, at 0.1 m/s over RUN s: max |F_n - F*| [N] after the first second, min w/w_max,
max |P_r - tool tip| [m] (the platform's lag behind the late, smoothed joints)."""


@pytest.mark.parametrize("surface", SURFACES)
def test_the_paper_law_keeps_contact_at_the_stated_force(surface):
    """Contact all the time; the force error, the manipulability dip and the platform's lag
    stay at what was measured (PUSH_MEASURED) with a 50 % margin on each."""
    result = run_push(PushSettings(surface=surface).varied(speed=0.1, duration=RUN))
    m = push_metrics(result, F_STAR)
    force, ratio, lag = PUSH_MEASURED[surface]
    assert m["contact_time_fraction"] >= 0.99, m
    assert m["force_error_max_n"] <= 1.5 * force, m
    assert 1.0 - m["min_manipulability_ratio"] <= 1.5 * (1.0 - ratio), m
    assert m["push_tracking_error_max_m"] <= 1.5 * lag, m


@pytest.mark.parametrize("surface", ("away", "towards"))
def test_the_fixed_base_arm_loses_contact_or_runs_into_its_limits(surface):
    """The same plate with the platform bolted down: the arm runs out of reach (away: contact
    lost most of the run, the arm stretched singular; measured 37 % contact, w/w_max 2e-11) or
    is folded past its joint limit with the force out of control (towards; measured 0.58 rad
    past the elbow's limit and a 718 N force error)."""
    held = PushSettings(surface=surface).varied(speed=0.1, duration=RUN + 2.0, platform_held=True)
    result = run_push(held)
    m = push_metrics(result, F_STAR)
    flags = " ".join(push_flags({**m, **physics_metrics(result)}, F_STAR))
    if surface == "away":
        assert m["contact_time_fraction"] < 0.5, m
        assert m["min_manipulability_ratio"] < 1e-6, m
        assert "lost contact" in flags and "singular" in flags, flags
    else:
        assert m["min_joint_limit_margin_rad"] < 0.0, m
        assert m["force_error_max_n"] > 10.0 * F_STAR, m
        assert m["min_manipulability_ratio"] < 1e-2, m
        assert "past its limit" in flags and "was off F*" in flags, flags


def test_the_qp_with_a_contact_force_task_keeps_contact():
    """Measured on the curve at 0.1 m/s: max |F_n - F*| 0.038 N, w/w_max >= 0.9923, platform
    lag 25.9 mm; bounds 50 % above."""
    result = run_push(
        PushSettings(surface="curve").varied(speed=0.1, duration=RUN, controller="qp")
    )
    m = push_metrics(result, F_STAR)
    assert m["contact_time_fraction"] >= 0.99, m
    assert m["force_error_max_n"] <= 1.5 * 0.038, m
    assert 1.0 - m["min_manipulability_ratio"] <= 1.5 * (1.0 - 0.9923), m
    assert m["push_tracking_error_max_m"] <= 1.5 * 0.0259, m


def test_contact_force_task_asks_to_push_harder_when_the_force_is_low():
    """Too little force: the tip is asked to accelerate into the surface (against the
    normal), by (F_c - F_n) / m_a at rest."""
    task = ContactForceTask(frame_id=0, mass=2.0, damping=20.0)

    class AtRest:
        def frame_velocity(self, frame_id):
            return np.zeros(3)

    task.set_target(np.array([-1.0, 0.0, 0.0]), measured=6.0, commanded=10.0)
    assert_close(task.target_acceleration(AtRest()), -2.0, 1e-12, "a*")
    with pytest.raises(ParameterError, match="admittance mass"):
        ContactForceTask(frame_id=0, mass=0.0, damping=1.0)


SPATIAL = [("puma", surface) for surface in SURFACES] + [("panda", "curve")]


@pytest.mark.parametrize(("arm", "surface"), SPATIAL)
def test_a_spatial_arm_pushes_every_surface(arm, surface):
    """The force law on a 6- and a 7-joint arm: the tip held at its contact height, the
    redundant joints at the preferred configuration.  Measured over 10 s at 0.1 m/s (docs):
    contact 1.000 on every surface, max |F_n - F*| after 1 s 0.20-0.64 N (PUMA) and
    0.08-0.60 N (Panda), w/w_max >= 0.927; over these 3 s the same or less.  Bounds:
    contact >= 0.99, |F_n - F*| <= 1 N (the flag's bound, 10 % of F*), w/w_max >= 0.9."""
    result = run_push(PushSettings(surface=surface).varied(arm=arm, duration=3.0))
    m = push_metrics(result, F_STAR)
    assert m["contact_time_fraction"] >= 0.99, m
    assert m["force_error_max_n"] <= 1.0, m
    assert m["min_manipulability_ratio"] >= 0.9, m


def test_bad_push_settings_are_refused():
    with pytest.raises(ParameterError, match="contact force F"):
        ForceSettings(contact_force=-1.0)
    with pytest.raises(ParameterError, match="the platform can follow"):
        PushSettings().varied(speed=2.0)
    with pytest.raises(ParameterError, match="unknown surface path 'up'"):
        PushSettings(surface="up")
    with pytest.raises(ParameterError, match="unknown push controller 'pid'"):
        PushSettings().varied(controller="pid")
    with pytest.raises(ParameterError, match="plant kind 'mujoco' only"):
        PushSettings().varied(plant=PlantSettings(kind="reduced"))


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--surface", "away", "--contact-force", "0"], "contact force F* must be"),
        (["--surface", "away", "--contact-force", "-5"], "contact force F* must be"),
        (["--surface", "spiral"], "invalid choice: 'spiral'"),
        (["--surface", "curve", "--speed", "3"], "what the platform can follow"),
        (["--surface", "towards", "--contact-force", "1e9"], "the arm cannot push that hard"),
        (["--surface", "away", "--duration", "0.02"], "at least 1 s"),
        (["--surface", "away", "--duration", "1e9"], "GB"),
    ],
)
def test_cli_refuses_bad_push_input_before_any_work(capsys, tmp_path, argv, needle):
    out = tmp_path / "out"
    try:
        code = main(["push", *argv, "--out", str(out)])
    except SystemExit as exit_:  # argparse's own refusals exit from the parser
        code = exit_.code
    assert_one_line_error(code, capsys.readouterr().err, needle)
    assert not out.exists()


def test_cli_push_writes_metrics_and_figures(capsys, tmp_path):
    out = tmp_path / "push"
    code = main(["push", "--surface", "sideways", "--duration", "1", "--no-html",
                 "--out", str(out)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    values = json.loads((out / "metrics.json").read_text())
    # measured for this 1 s run: contact 100 %, force error 0.015 N, w/w_max >= 0.9974,
    # lag 15.7 mm, lateral slip 3 µm/s; ideal pose odometry; bounds 50 % above
    assert values["contact_time_fraction"] >= 0.99
    assert values["force_error_rms_n"] <= values["force_error_max_n"] <= 1.5 * 0.0147
    assert 1.0 - values["min_manipulability_ratio"] <= 1.5 * (1.0 - 0.9974)
    assert values["min_manipulability_ratio"] <= values["mean_manipulability_ratio"] <= 1.0
    assert values["push_tracking_error_max_m"] <= 1.5 * 0.0157
    assert values["wheel_slip_lateral_max_mps"] <= 1.5 * 2.9e-6
    assert values["odometry_error_final_m"] == 0.0
    for stem in ("push_force", "push_contact_point", "push_paths", "manipulability"):
        assert (out / f"{stem}.png").is_file()
    table = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    settled = table["t_s"] >= 0.5
    # the plate (face normal -X, sliding along Y) pushes the tip back with F* = 10 N; measured
    # within 0.02 N of it over 10 s (docs/applications.md), stated margin 0.5 N
    assert_close(table["normal_force_N"][settled], 10.0, 0.5, "normal force column")
    assert_close(table["contact_f_x_N"][settled], -10.0, 0.5, "the plate's push along -X")
    assert_close(table["force_error_N"], table["normal_force_N"] - 10.0, 1e-8, "error column")


def test_a_plant_without_a_wrist_sensor_reads_no_wrench():
    plant = MujocoPlant(cached_robot("planar2"), period=PERIOD)
    plant.reset(np.zeros(plant.robot.model.nv))
    reading = plant.read_sensors()
    assert reading.wrench is None
    assert reading.arm_positions.shape == (2,)


def test_the_command_offers_the_library_s_surfaces():
    from locoman.applications.push.choices import SURFACES as OFFERED
    from locoman.applications.push.surface_path import SURFACES

    assert OFFERED == SURFACES
