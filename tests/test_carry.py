"""Two robots carry one object: physics of the welds, the slave's law against its baselines."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close, cached_robot
from test_cli import assert_one_line_error, run
from test_visualize import clips, track

from locoman.applications.carry import run as carry_run
from locoman.applications.carry.animation import carry_html
from locoman.applications.carry.load_share import GRAVITY, LoadShareCompensation
from locoman.applications.carry.metrics import carry_metrics
from locoman.applications.carry.parking_brake import ParkingBrake
from locoman.applications.carry.report import carry_summary
from locoman.applications.carry.run import internal_force, run_carry
from locoman.applications.carry.scenario import CARRY_PATHS, CarryScenario, build_carry
from locoman.applications.carry.world import CarriedObject
from locoman.control.gravity_compensation import GravityCompensation
from locoman.control.settings import ControllerSettings
from locoman.errors import ParameterError

BASE = CarryScenario()
WEIGHT = BASE.obj.weight


def _run(scenario: CarryScenario):
    parts = build_carry(scenario)
    result = run_carry(parts)
    return parts, result, carry_metrics(result, scenario.obj.weight, scenario.grip.limit)


@pytest.fixture(scope="module")
def short_run():
    """A 1 s run on the slant path: parts and record."""
    parts = build_carry(BASE.varied(trajectory="slant", duration=1.0))
    return parts, run_carry(parts)


@pytest.fixture(scope="module")
def paper_runs():
    return {path: _run(BASE.varied(trajectory=path)) for path in CARRY_PATHS}


@pytest.mark.slow
@pytest.mark.parametrize("path", CARRY_PATHS)
def test_paper_law_carries_within_bounds(paper_runs, path):
    """(c) on every path at 0.1 m/s: internal force <= 20 % of the weight, no drop, both arms
    near their preferred configuration (w / w_max >= 0.9), the slave's P_r under its hand."""
    _, record, m = paper_runs[path]
    assert m["duration_s"] == pytest.approx(BASE.duration)
    assert not m["dropped"]
    assert m["internal_force_max_n"] <= 0.2 * WEIGHT, m
    assert m["grasp_force_max_n"] <= BASE.grip.limit
    assert m["slave_min_manipulability_ratio"] >= 0.9, m
    assert m["master_min_manipulability_ratio"] >= 0.9, m
    assert m["slave_max_tracking_error_m"] <= 0.05, m
    assert m["object_pose_error_max_m"] <= 0.05, m


def test_parked_slave_fails_physically_and_is_flagged():
    """(a): the slave held still cannot follow (the line at 0.2 m/s for 10 s): its arm is
    stretched to a singularity and the internal force leaves its bound, so the run is
    flagged.  The stretched arm then drags the braked platform along on its frictionless
    casters (measured over 20 s at 0.1 m/s: grasps at most 131 N, within the 200 N grip):
    with motors that have limits nothing blows up and nothing is dropped."""
    parts, record, _ = _run(BASE.varied(trajectory="line", slave="held", speed=0.2, duration=10.0))
    m = carry_summary(parts, record)
    assert not m["within_bound"] and m["slave_min_manipulability_ratio"] < 0.01, m
    assert any("internal force" in f for f in m["flags"]), m["flags"]
    assert any("slave's arm reached a singular" in f for f in m["flags"]), m["flags"]
    assert m["grasp_force_max_n"] <= BASE.grip.limit


def test_a_grasp_past_its_limit_lets_go_and_the_object_falls():
    """40 kg: each hand holds 196 N at rest and the start's dynamics push one grasp past the
    200 N grip (measured: the slave's, at 0.03 s, 200.1 N).  It lets go in the physics step
    it passes the limit (under 1.1 x the limit), the drop is a time and a force, the
    force maxima are those before it, and the object falls to the floor, finite."""
    heavy = BASE.varied(obj=CarriedObject(mass=40.0), duration=1.0)
    parts, record, m = _run(heavy)
    limit = heavy.grip.limit
    assert m["dropped"] and limit < m["drop_force_n"] <= 1.1 * limit, m
    assert m["grasp_force_max_n"] <= limit < 1.1 * limit
    released = record.info["releases"][0]
    after = record.time > released.time + heavy.scenario.loop.period
    forces = record.grasp_force.reshape(-1, 2, 3)
    grasp = np.linalg.norm(forces[:, released.hand], axis=1)
    assert np.all(grasp[after] == 0.0)  # the weld is off: it transmits nothing
    assert np.all(np.isfinite(record.object_centre))
    assert record.object_centre[-1, 2] < record.object_centre[0, 2]  # it fell


def test_fixed_velocity_slave_fails_where_the_path_bends():
    """(b): a slave that copies the path's mean velocity leaves the bound on a 4 m curve (its
    S's lateral swing grows with its length; 0.2 m/s for 20 s): its arm is stretched to a
    singularity.  The paper's law on the same run stays at 6.8 N (docs/applications.md;
    ``scripts/carry_limits.py``)."""
    _, _, fixed = _run(BASE.varied(trajectory="curve", speed=0.2, slave="fixed_velocity"))
    assert fixed["internal_force_max_n"] > 0.2 * WEIGHT, fixed
    assert fixed["slave_min_manipulability_ratio"] < 0.5, fixed
    assert fixed["slave_max_tracking_error_m"] > 0.5, fixed


def test_grasps_hold_the_weight_at_rest():
    """Newton for the object at rest: the two weld forces sum to its weight, upwards, and the
    hands share it evenly (a symmetric object, mirrored robots)."""
    parts = build_carry(BASE.varied(duration=1.0, speed=1e-6))
    result = run_carry(parts)
    forces = result.grasp_force[-1].reshape(2, 3)
    assert_close(forces.sum(axis=0), [0.0, 0.0, WEIGHT], 0.01 * WEIGHT, "sum of grasp forces")
    assert_close(forces[:, 2], [WEIGHT / 2] * 2, 0.03 * WEIGHT, "shares")
    assert abs(result.internal_force[-1]) < 0.01 * WEIGHT


def test_internal_force_is_half_the_difference_along_the_axis():
    """Two hands pushing towards each other by 5 N squeeze the object by +5 N; a common force
    along the axis (accelerating it) adds nothing."""
    axis = np.tile([1.0, 0.0, 0.0], (4, 1))
    forces = np.zeros((4, 6))
    forces[:, 0], forces[:, 3] = 5.0 + 3.0, -5.0 + 3.0
    assert_close(internal_force(forces, axis), np.full(4, 5.0), 1e-12, "f_int")


def test_world_weighs_both_robots_and_the_object(short_run):
    """The prefixed specs bring every body: MuJoCo's world mass is both Pinocchio models'
    masses plus the object's."""
    parts = short_run[0]
    robots = sum(sum(i.mass for i in r.model.inertias) for r in parts.robots)
    assert_close(parts.world.model.body_mass.sum(), robots + BASE.obj.mass, 1e-9, "mass")
    for view, robot in zip(parts.world.robots, parts.robots, strict=True):
        assert len(set(view.mj.motors)) == 2 + robot.n_arm
    assert not set(parts.world.robots[0].mj.motors) & set(parts.world.robots[1].mj.motors)


def test_layout_puts_the_grasps_one_object_length_apart(paper_runs):
    parts, record, _ = paper_runs["line"]
    master, slave = (record.robots[role].grasp_point[0] for role in ("master", "slave"))
    assert_close(np.linalg.norm(slave[:2] - master[:2]), BASE.obj.length, 1e-9, "L")
    # the line goes to +Y: the mirror image faces the master along X
    assert_close(parts.initial[1][2], math.pi, 1e-12, "slave heading")


def test_load_share_is_the_virtual_work_of_the_held_force():
    """tau_share . dq = f . dp for a small joint motion dq (finite differences of the grasp)."""
    robot = cached_robot("puma")
    mass = 4.0
    share = LoadShareCompensation(robot, mass)
    plain = GravityCompensation(robot)
    arm = np.array([0.3, 0.5, -2.0, 0.4, 0.6, -0.2])
    extra = share.torques(arm, np.zeros(6)) - plain.torques(arm, np.zeros(6))
    theta = robot.neutral_coordinates()
    h = 1e-6
    for i, column in enumerate(robot.arm_v):
        ends = []
        for sign in (1.0, -1.0):
            theta[robot.arm_v] = arm
            theta[column] += sign * h
            q = robot.coordinates.to_configuration(theta)
            ends.append(robot.frame_placement(q, robot.ee_frame_id).translation[2])
        work = mass * GRAVITY * (ends[0] - ends[1]) / (2 * h)
        assert_close(extra[i], work, 1e-6, f"joint {i}")


def _pinocchio_data(obj, depth: int = 3) -> set[int]:
    """Return the ids of every pin.Data reachable from ``obj``'s attributes."""
    found: set[int] = set()
    if isinstance(obj, pin.Data):
        return {id(obj)}
    if depth == 0 or not hasattr(obj, "__dict__"):
        return found
    for value in vars(obj).values():
        found |= _pinocchio_data(value, depth - 1)
    return found


def test_two_robots_share_no_pinocchio_model_or_data(short_run):
    parts = short_run[0]
    master, slave = parts.controllers
    assert parts.robots[0].model is not parts.robots[1].model
    found = [_pinocchio_data(master), _pinocchio_data(slave)]
    assert len(found[0]) >= 3 and len(found[1]) >= 3  # estimator, law, arm compensation
    assert not found[0] & found[1]


def test_animation_moves_both_robots_as_recorded(short_run):
    """The page's last frame puts each platform where the record ends and the object at its
    recorded centre."""
    parts, record = short_run
    animated = clips(carry_html(record, parts.robots, 2.0 * BASE.obj.half_sizes(), fps=10.0))
    for role, node in (("master", "locoman/robot/"), ("slave", "locoman/slave/slave_")):
        _, positions = track(animated[f"{node}root_joint"], "position")
        assert_close(positions[-1][:2], record.robots[role].platform[-1, :2], 1e-6, role)
        robot = parts.robots[0 if role == "master" else 1]
        joints = {name for name in animated if name.startswith(node)}
        assert len(joints) == robot.model.njoints - 1, "every joint of the robot moves"
    _, centres = track(animated["locoman/object"], "position")
    assert_close(centres[-1], record.object_centre[-1], 1e-6, "object")


def test_parking_brake_holds_the_wheels(short_run):
    brake = ParkingBrake(GravityCompensation(cached_robot("puma")), stiffness=100.0, damping=10.0)
    parts = short_run[0]
    reading = parts.world.robots[1].read_sensors()
    brake.reset(np.zeros(3), reading)
    moved = reading._replace(
        wheel_angles=reading.wheel_angles + (0.1, -0.2), wheel_rates=np.array([0.5, 0.0])
    )
    assert_close(brake.step(0.0, moved, None).torques[:2], [-15.0, 20.0], 1e-12, "brake")


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (("--arms", "puma"), ("two arms",)),
        (("--arms", "puma,nope"), ("nope",)),
        (("--mass", "0"), ("mass", "> 0 kg")),
        (("--mass", "-3"), ("mass",)),
        (("--length", "5"), ("5.0 m", "shorter")),
        (("--path", "curve", "--length", "0.5"), ("clearance",)),
        (("--mass", "1e6"), ("grip limit", "cannot be lifted")),
        (("--mass", "80"), ("392.4 N", "grip limit 200 N")),
        (("--speed", "1000"), ("faster than the platforms",)),
        (("--delay", "1000000"), ("delay of 1000000 samples",)),
        (("--duration", "1e9"), ("GB", "duration <=")),
    ],
)
def test_bad_input_is_one_line_before_any_work(capsys, tmp_path, monkeypatch, argv, needles):
    def no_simulation(parts):
        raise AssertionError("the run started")

    monkeypatch.setattr(carry_run, "run_carry", no_simulation)
    out = tmp_path / "out"
    code, _, err = run(capsys, "carry", "--out", str(out), *argv)
    assert_one_line_error(code, err, *needles)
    assert not out.exists()


def test_cli_flags_a_dropped_object(capsys, tmp_path):
    """A drop is an outcome, flagged: exit 3, one warning line per flag, the flags and the
    release in metrics.json (40 kg: a grasp passes its limit at the start)."""
    out = tmp_path / "carry"
    code, _, err = run(capsys, "carry", "--mass", "40", "--duration", "0.5", "--no-html",
                       "--out", str(out))  # fmt: skip
    assert code == 3, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["dropped"] and metrics["releases"][0]["force_n"] <= 1.1 * 200.0
    lines = err.strip().splitlines()
    assert any("the object was dropped at" in line for line in lines), err
    assert sum(line.startswith("locoman: warning:") for line in lines) == len(metrics["flags"]) + 1


def test_library_errors_do_not_name_flags():
    with pytest.raises(ParameterError) as error:
        CarriedObject(mass=-1.0)
    assert "--" not in str(error.value)
    with pytest.raises(ParameterError, match=r"controller kind \('paper', 'qp'\) only"):
        BASE.varied(controller=ControllerSettings(kind="nope"))


def test_cli_writes_metrics_figures_and_animation(capsys, tmp_path):
    out = tmp_path / "carry"
    code, stdout, _ = run(capsys, "carry", "--path", "slant", "--duration", "1", "--out", str(out))
    assert code == 0, stdout
    metrics = json.loads((out / "metrics.json").read_text())
    # measured for this 1 s slant: internal force 2.48 N max, 0.87 N rms; object 11.5 mm
    # off its path; w/w_max >= 0.9995 (slave), 0.9968 (master); slave lag 7.8 mm; grasp
    # force 53.6 N (half the 10 kg bar's weight, 49 N, plus the start); bounds 50 % above
    assert metrics["dropped"] is False
    assert metrics["internal_force_rms_n"] <= metrics["internal_force_max_n"] <= 1.5 * 2.48
    assert metrics["object_pose_error_max_m"] <= 1.5 * 0.0115
    assert 1.0 - metrics["slave_min_manipulability_ratio"] <= 1.5 * (1.0 - 0.9995)
    assert 1.0 - metrics["master_min_manipulability_ratio"] <= 1.5 * (1.0 - 0.9968)
    assert metrics["slave_max_tracking_error_m"] <= 1.5 * 0.0078
    assert 10.0 * 9.81 / 2 <= metrics["grasp_force_max_n"] <= 1.5 * 53.6
    assert metrics["path"] == "slant" and metrics["arms"] == ["puma", "puma"]
    for stem in ("carry_paths", "carry_internal_force", "carry_manipulability"):
        assert (out / f"{stem}.png").stat().st_size > 10_000
    table = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    grasps = [
        np.column_stack([table[f"{role}_grasp_{a}_m"] for a in "xyz"])
        for role in ("master", "slave")
    ]
    # both hands are welded to the ends of a rigid 1.5 m bar: the soft welds give a few mm
    span = np.linalg.norm(grasps[1] - grasps[0], axis=1)
    assert_close(span, BASE.obj.length, 0.01, "grasp to grasp")
    assert np.all(table["master_x_c_m"] != table["slave_x_c_m"])
    animated = clips((out / "carry.html").read_text())
    assert {"locoman/robot/root_joint", "locoman/slave/slave_root_joint", "locoman/object"} <= set(
        animated
    )
    code, _, err = run(capsys, "carry", "--duration", "1", "--out", str(out))
    assert_one_line_error(code, err, "--force")
