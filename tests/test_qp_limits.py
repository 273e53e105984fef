"""Limits of the whole-body QP: their bounds, and constructors that name what is wrong."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from conftest import assert_close, cached_robot

from locoman.control.qp import QpSettings, WholeBodyState, actuator_effort
from locoman.control.qp.limits import JointHold, PositionLimit, TorqueLimit, VelocityLimit
from locoman.errors import ParameterError
from locoman.model.reference import reference_point


@functools.cache
def state_at_rest_moving_arm() -> WholeBodyState:
    robot = cached_robot("puma")
    ref = reference_point(robot)
    state = WholeBodyState(robot, ref.position_platform)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = ref.arm_configuration
    nu = np.zeros(state.nx)
    nu[2:] = np.linspace(-1.0, 1.0, robot.n_arm)
    state.update(robot.coordinates.to_configuration(theta), state.S @ nu)
    return state


def test_velocity_bounds_are_the_one_period_look_ahead():
    state = state_at_rest_moving_arm()
    arm = state.arm_v
    limits = np.full(len(arm), 2.0)
    bounds = VelocityLimit(state, arm, limits, period=0.01, scale=0.9).compute_bounds(state)
    rate = state.v[arm]
    assert_close(rate + 0.01 * bounds.upper, 0.9 * limits, 1e-12, "upper reaches the limit")
    assert_close(rate + 0.01 * bounds.lower, -0.9 * limits, 1e-12, "lower reaches -limit")


def test_position_bounds_keep_both_look_aheads_inside():
    state = state_at_rest_moving_arm()
    robot = state.robot
    lower, upper = robot.arm_limits()
    limit = PositionLimit(state, lower, upper, period=0.01, horizon=0.2, margin=0.01)
    bounds = limit.compute_bounds(state)
    q, rate = state.arm_positions(), state.v[state.arm_v]
    for t in (0.01, 0.2):
        for acceleration in (bounds.lower, bounds.upper):
            reached = q + rate * t + 0.5 * acceleration * t**2
            assert np.all(reached <= upper - 0.01 + 1e-12)
            assert np.all(reached >= lower + 0.01 - 1e-12)
    assert np.all(bounds.lower <= bounds.upper)


@pytest.mark.parametrize("seed", range(4))
def test_position_bounds_are_the_tightest_look_ahead_joint_by_joint(seed):
    """Each bound is min (max) over t in {T, H} of 2 (d - qdot t) / t^2, with the distance d to
    the limit's margin clamped at 0: here written joint by joint, with positions inside, on
    and beyond the margins."""
    robot = cached_robot("puma")
    state = WholeBodyState(robot, reference_point(robot).position_platform)
    lower, upper = robot.arm_limits()
    margin, t, h = 0.01, 0.01, 0.2
    limit = PositionLimit(state, lower, upper, period=t, horizon=h, margin=margin)
    rng = np.random.default_rng(seed)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = rng.uniform(lower - 0.05, upper + 0.05)
    theta[robot.arm_v[0]] = upper[0] - margin  # on the margin
    nu = rng.normal(0.0, 1.0, state.nx)
    state.update(robot.coordinates.to_configuration(theta), state.S @ nu)
    bounds = limit.compute_bounds(state)
    q, rate = state.arm_positions(), state.v[state.arm_v]
    for j in range(robot.n_arm):
        up = max(upper[j] - margin - q[j], 0.0)
        down = max(q[j] - lower[j] - margin, 0.0)
        expected_upper = min(2.0 * (up - rate[j] * s) / s**2 for s in (t, h))
        expected_lower = max(-2.0 * (down + rate[j] * s) / s**2 for s in (t, h))
        assert bounds.upper[j] == pytest.approx(expected_upper, rel=1e-12, abs=1e-9)
        assert bounds.lower[j] == pytest.approx(expected_lower, rel=1e-12, abs=1e-9)


def test_torque_limits_drop_unbounded_actuators():
    state = state_at_rest_moving_arm()
    effort = actuator_effort(state.robot, QpSettings())
    assert np.all(np.isinf(effort[:2])), "the generated platform declares no wheel effort"
    bounds = TorqueLimit(state, effort).compute_bounds(state)
    assert bounds.columns == slice(2, state.nx)
    capped = actuator_effort(state.robot, QpSettings(wheel_torque_limit=3.0))
    assert TorqueLimit(state, capped).compute_bounds(state).columns == slice(0, state.nx)


def test_constructors_name_the_bad_value():
    state = state_at_rest_moving_arm()
    lower, upper = state.robot.arm_limits()
    with pytest.raises(ParameterError, match="horizon 0.001 s must be >= the period"):
        PositionLimit(state, lower, upper, period=0.01, horizon=0.001)
    with pytest.raises(ParameterError, match="not wheel or arm joints"):
        JointHold(state, np.array([0, 1, 2]))
    with pytest.raises(ParameterError, match="one finite velocity limit > 0"):
        VelocityLimit(state, state.arm_v, -np.ones(len(state.arm_v)), period=0.01)
    with pytest.raises(ParameterError, match="effort needs"):
        TorqueLimit(state, np.ones(3))
    with pytest.raises(ParameterError, match="wheel_torque_limit"):
        QpSettings(wheel_torque_limit=-1.0)
