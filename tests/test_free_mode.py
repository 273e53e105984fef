"""The free-mode arm: its null-space hold leaves the end point free, its walls hold the limits.

Truth: Pinocchio's articulated-body algorithm on the arm with the platform bolted down
(a second algorithm, not the mass matrix the hold is built from), the paper's free mode
(gravity only) where the arm has no redundancy, and a pulled run whose joint reaches the
walls' band on both plants.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from locoman.control.free_mode import FreeModeArm, PostureHold
from locoman.control.gravity_compensation import GravityCompensation
from locoman.errors import ParameterError
from locoman.model.reference import reference_point
from locoman.model.robots import load_named_robot
from locoman.outputs.flags import LIMIT_TOLERANCE
from locoman.outputs.report import metrics
from locoman.sim.scenario import run
from locoman.sim.scenario_options import scenario_from_options
from tests.conftest import cached_robot

_NAMED: dict = {}


def _robot(name: str):
    if name not in _NAMED:
        robot = load_named_robot(name) if name.startswith("tiago") else cached_robot(name)
        _NAMED[name] = robot, reference_point(robot)
    return _NAMED[name]


def _bolted_arm(robot, q: np.ndarray) -> pin.Model:
    """Return the arm alone: every joint that is not an arm joint locked at ``q``."""
    model = robot.model
    locked = [j for j in range(1, model.njoints) if model.names[j] not in robot.arm_joints]
    arm = pin.buildReducedModel(model, locked, q)
    assert tuple(arm.names[1:]) == tuple(robot.arm_joints)
    arm.gravity.linear[:] = 0.0  # the hold's torques alone
    return arm


@pytest.mark.parametrize("name", ["tiago", "panda"])
def test_the_hold_accelerates_no_end_point_coordinate(name, rng):
    robot, reference = _robot(name)
    free = FreeModeArm(robot, reference.arm_configuration)
    lower, upper = robot.arm_limits()
    for _ in range(3):
        arm = reference.arm_configuration + rng.uniform(-0.2, 0.2, robot.n_arm)
        arm = np.clip(arm, np.maximum(lower, -3), np.minimum(upper, 3))
        tau = free.null_space_torques(arm, rng.uniform(-0.5, 0.5, robot.n_arm))
        theta = robot.neutral_coordinates()
        theta[robot.arm_v] = arm
        q = robot.coordinates.to_configuration(theta)
        bolted = _bolted_arm(robot, q)
        data = bolted.createData()
        q_arm = np.array([q[robot.model.joints[robot.model.getJointId(j)].idx_q]
                          for j in robot.arm_joints])  # fmt: skip
        qdd = pin.aba(bolted, data, q_arm, np.zeros(bolted.nv), tau)
        frame = bolted.getFrameId(robot.model.frames[robot.guided_frame_id].name)
        jacobian = pin.computeFrameJacobian(bolted, data, q_arm, frame, pin.LOCAL_WORLD_ALIGNED)
        tip = jacobian[:3] @ qdd
        assert np.linalg.norm(qdd) > 0.1  # the hold does move the arm (in its null space)
        assert np.linalg.norm(tip) < 1e-9 * np.linalg.norm(qdd), (tip, qdd)


def test_an_arm_without_redundancy_is_the_paper_free_mode(rng):
    robot, reference = _robot("planar2")
    free, gravity = FreeModeArm(robot, reference.arm_configuration), GravityCompensation(robot)
    for _ in range(5):
        arm = reference.arm_configuration + rng.uniform(-0.3, 0.3, 2)
        rates = rng.uniform(-0.3, 0.3, 2)
        expected = gravity.torques(arm, rates)
        np.testing.assert_allclose(free.torques(arm, rates), expected, atol=1e-9)


def test_the_hold_refuses_bad_gains_and_a_wrong_configuration():
    robot, reference = _robot("planar2")
    with pytest.raises(ParameterError, match="frequency"):
        PostureHold(frequency=float("nan"))
    with pytest.raises(ParameterError, match="2 joints"):
        FreeModeArm(robot, np.zeros(3))


def test_a_pull_into_the_walls_band_passes_no_limit_on_either_plant():
    robot, reference = _robot("tiago_dual")
    upper = robot.arm_limits()[1][1] - PostureHold().wall_band
    runs = {}
    for plant in ("full", "mujoco"):
        options = dict(controller="paper", plant=plant, trajectory="curve", duration=3.0,
                       operator="pull", wheel_torque_limit=robot.wheel_effort_limit)  # fmt: skip
        result = run(scenario_from_options(options), robot=robot, reference=reference)
        runs[plant] = metrics(result)
        # the shoulder is preferred 0.01 rad below its limit: the pull carries it into the band
        assert result.series["arm"][:, 1].max() > upper
        assert runs[plant]["max_limit_violation"] <= LIMIT_TOLERANCE
    full, mj = (runs[p]["max_tracking_error_m"] for p in ("full", "mujoco"))
    assert mj <= 1.05 * full, (mj, full)
