"""The arm's reach against sampled forward kinematics, the path checks against paths built at,
just inside and just beyond each limit, and the flags of a completed run."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import ALL_ARMS, cached_robot, random_coordinates

from locoman.errors import TrajectoryError
from locoman.model.robot import load_robot
from locoman.model.workspace import ASSUMED_TOP_SPEED, Workspace, _travel, arm_reach, workspace
from locoman.outputs.flags import LIMIT_TOLERANCE, REACH_TOLERANCE, SINGULAR_RATIO, run_flags
from locoman.sim.feasibility import check_jump, check_path
from locoman.sim.paths import CsvPath, line_path


def _sampled_distances(robot, frame_id: int, base_joint: int, rng, count: int) -> np.ndarray:
    data = robot.model.createData()
    out = []
    for _ in range(count):
        q = robot.coordinates.to_configuration(random_coordinates(robot, rng))
        pin.framesForwardKinematics(robot.model, data, q)
        out.append(
            np.linalg.norm(data.oMf[frame_id].translation - data.oMi[base_joint].translation)
        )
    return np.array(out)


@pytest.mark.parametrize("arm", ALL_ARMS)
def test_no_configuration_gets_beyond_the_reach(arm, rng):
    robot = cached_robot(arm)
    for frame in {robot.guided_frame_id, robot.ee_frame_id}:
        base, reach = arm_reach(robot, frame)
        distances = _sampled_distances(robot, frame, base, rng, 300)
        assert distances.max() <= reach + 1e-12, (distances.max(), reach)


def test_the_planar_arm_stretched_out_comes_within_half_a_millimetre_of_the_bound():
    """L1 = L2 = 0.3 m and the tool 0.02 m above the links: stretched out, the tool is
    sqrt(0.6^2 + 0.02^2) m from the base; the bound adds the 0.02 m offset to L2 instead."""
    robot = cached_robot("planar2")
    base, reach = arm_reach(robot, robot.guided_frame_id)
    data = robot.model.createData()
    theta = robot.neutral_coordinates()  # both joints at 0: stretched out
    pin.framesForwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
    stretched = np.linalg.norm(
        data.oMf[robot.guided_frame_id].translation - data.oMi[base].translation
    )
    assert stretched == pytest.approx(np.hypot(0.6, 0.02), abs=1e-12)
    assert stretched <= reach <= stretched + 5e-4


def test_a_prismatic_joint_adds_its_travel_and_a_free_joint_is_unbounded():
    model = pin.Model()
    slider = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "slider")
    model.lowerPositionLimit[:] = -0.2
    model.upperPositionLimit[:] = 0.5
    assert _travel(model, slider) == pytest.approx(0.5)
    spin = model.addJoint(slider, pin.JointModelRX(), pin.SE3.Identity(), "spin")
    assert _travel(model, spin) == 0.0
    free = model.addJoint(spin, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "free")
    assert _travel(model, free) == np.inf


def test_top_speed_is_the_wheel_limit_times_the_radius_or_the_assumption():
    robot = load_robot("planar2")
    assert workspace(robot, robot.guided_frame_id).top_speed == ASSUMED_TOP_SPEED
    for name in (robot.right_wheel, robot.left_wheel):
        robot.model.velocityLimit[robot.model.joints[robot.model.getJointId(name)].idx_v] = 5.0
    assert workspace(robot, robot.guided_frame_id).top_speed == pytest.approx(5.0 * 0.0762)


SPACE = Workspace(base=np.array([0.2, 0.0, 0.4]), reach=0.5, top_speed=1.0)


def _csv(times, points) -> CsvPath:
    return CsvPath(np.asarray(times, float), np.asarray(points, float), source="p.csv")


def test_a_path_within_reach_and_speed_passes_at_the_limits():
    check_path(line_path((0.6, 0.0, 0.4), speed=0.1, duration=20.0), SPACE, 20.0, 0.01)
    check_path(_csv([0, 1], [[0.7, 0, 0.4], [0.7, 0, 0.9]]), SPACE, 1.0, 0.01)  # z at reach
    check_path(_csv([0, 1], [[0.7, 0, 0.4], [0.7, 1.0, 0.4]]), SPACE, 1.0, 0.01)  # 1 m/s


@pytest.mark.parametrize(
    ("times", "points", "words"),
    [
        ([0, 1], [[0.702, 0, 0.4], [0.7, 0.1, 0.4]], "0.502 m from the arm's base"),
        ([0, 1], [[0.7, 0, 0.4], [0.7, 0, 0.902]], "height z = 0.902 m at t = 1.00 s"),
        ([0, 1], [[0.7, 0, 0.4], [0.7, 1.02, 0.4]], "moves at 1.02 m/s"),
        (
            [0, 2, 2.01, 3],
            [[0.7, 0, 0.4], [0.7, 0, 0.4], [0.7, 1, 0.4], [0.7, 1, 0.4]],
            "t = 2.00 s",
        ),
    ],
)
def test_a_path_just_beyond_a_limit_is_refused(times, points, words):
    with pytest.raises(TrajectoryError, match=f"the path in p.csv .*{words}"):
        check_path(_csv(times, points), SPACE, times[-1], 0.01)


def test_a_step_across_a_block_of_samples_is_found_at_its_time():
    """The path is checked in blocks of samples: a step between two blocks (at 655.35 s at
    0.01 s, the 65 536th sample) and a height past the reach in a later block are found
    at their own times."""
    stay = [0.7, 0, 0.4]
    step = _csv([0, 655.35, 655.36, 700], [stay, stay, [0.7, 0.0101, 0.4], [0.7, 0.0101, 0.4]])
    with pytest.raises(TrajectoryError, match="moves at 1.01 m/s at t = 655.35 s"):
        check_path(step, SPACE, 700.0, 0.01)
    high = _csv([0, 900, 901, 1000], [stay, stay, [0.7, 0, 0.95], [0.7, 0, 0.95]])
    with pytest.raises(TrajectoryError, match="height z = 0.950 m at t = 901.00 s"):
        check_path(high, SPACE, 1000.0, 0.01)


def test_checking_an_hour_of_path_takes_a_few_megabytes():
    """An hour at 1 ms is 3.6 million samples, 86 MB as one array of positions."""
    import tracemalloc

    path = line_path((0.6, 0.0, 0.4), speed=0.1, duration=3600.0)
    tracemalloc.start()
    check_path(path, SPACE, 3600.0, 0.001)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 20e6, peak


def test_a_hand_jump_longer_than_the_reach_is_refused():
    check_jump(np.array([0.3, 0.4, 0.0]), SPACE)
    with pytest.raises(TrajectoryError, match="hand jump of 0.501 m"):
        check_jump(np.array([0.501, 0.0, 0.0]), SPACE)


def test_flags_name_each_reason_past_its_threshold():
    clean = {
        "ee_tracking_error_max_m": REACH_TOLERANCE,
        "min_manipulability_ratio": SINGULAR_RATIO,
        "qp_failures": 0,
        "max_limit_violation": LIMIT_TOLERANCE,
    }
    assert run_flags(clean) == []
    bad = {
        "ee_tracking_error_max_m": 0.02,
        "min_manipulability_ratio": 0.0,
        "qp_failures": 4,
        "max_limit_violation": 0.1,
    }
    words = ["0.02 m from the hand", "w/w_max = 0", "at 4 control step", "by up to 0.1"]
    flags = run_flags(bad)
    assert len(flags) == 4 and all(w in f for w, f in zip(words, flags, strict=True))
