"""Encoder odometry against a closed-form circle and the ideal rolling plant."""

from __future__ import annotations

import math

import numpy as np
from conftest import assert_close, cached_robot

from locoman.control.odometry import EncoderOdometry
from locoman.control.signals import SensorReading
from locoman.model.platform_dynamics import platform_dynamics_for


def _reading(wheels) -> SensorReading:
    """Return a reading of the encoders only."""
    zero = np.zeros(2)
    return SensorReading(0.0, np.asarray(wheels, dtype=float), zero, zero, zero)


def _odometry(constraints, pose, wheels) -> EncoderOdometry:
    odometry = EncoderOdometry(constraints)
    odometry.reset(np.asarray(pose, dtype=float), _reading(wheels))
    return odometry


def _circle_pose(constraints, rates: tuple[float, float], t: float, phi0: float) -> np.ndarray:
    """Return the exact pose after ``t`` s of constant wheel rates (an arc of P_o)."""
    r, b = constraints.radius, constraints.half_track
    speed = 0.5 * r * (rates[0] + rates[1])
    omega = r * (rates[0] - rates[1]) / (2.0 * b)
    phi = phi0 + omega * t
    axle = np.asarray(constraints.axle_midpoint)[:2]

    def rotate(angle: float) -> np.ndarray:
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, -s], [s, c]]) @ axle

    start = rotate(phi0)  # P_o at t = 0 with the platform origin at (0, 0)
    arc = speed / omega * np.array([math.sin(phi) - math.sin(phi0), math.cos(phi0) - math.cos(phi)])
    origin = start + arc - rotate(phi)
    return np.array([origin[0], origin[1], phi])


def test_constant_wheel_rates_give_the_exact_arc_at_any_sampling():
    """An arc of constant curvature is integrated exactly even with 0.5 s between readings."""
    constraints = cached_robot("planar2").constraints
    rates, phi0 = (3.0, 1.0), 0.4
    odometry = _odometry(constraints, [0.0, 0.0, phi0], [2.0, -1.0])
    for k in range(1, 9):
        t = 0.5 * k
        pose = odometry.update(_reading([2.0 + rates[0] * t, -1.0 + rates[1] * t]))
        assert_close(pose, _circle_pose(constraints, rates, t, phi0), 1e-12, f"pose at {t} s")


def test_straight_line_and_turn_on_the_spot():
    constraints = cached_robot("planar2").constraints
    r, b = constraints.radius, constraints.half_track
    odometry = _odometry(constraints, np.zeros(3), np.zeros(2))
    assert_close(odometry.update(_reading([10.0, 10.0])), [10.0 * r, 0.0, 0.0], 1e-12, "line")
    turn = odometry.update(_reading([11.0, 9.0]))
    assert_close(turn[2], r / b, 1e-12, "heading of a turn on the spot (eq. (25))")
    axle = np.asarray(constraints.axle_midpoint)[:2]
    c, s = math.cos(r / b), math.sin(r / b)
    expected = np.array([10.0 * r, 0.0]) + axle - np.array([[c, -s], [s, c]]) @ axle
    assert_close(turn[:2], expected, 1e-12, "the origin swings about the axle midpoint")


def test_odometry_follows_the_ideal_rolling_plant():
    """Rolling without slip: dead reckoning from 10 ms encoder samples tracks the true pose;
    the only error is the rates' change within a sample (measured 3.5e-6 m over 1 m)."""
    robot = cached_robot("puma")
    dynamics = platform_dynamics_for(robot, np.zeros(robot.n_arm))
    right, left = dynamics.constraints.wheel_v
    theta, nu = np.zeros(5), np.zeros(2)
    odometry = _odometry(robot.constraints, theta[:3], theta[[right, left]])
    for k in range(300):
        t = 0.01 * k
        turn = 2.0 * math.sin(2.0 * t)
        torques = np.array([1.0 + turn, 1.0 - turn])
        theta, nu = dynamics.integrate(theta, nu, torques, 0.005, 2)
        pose = odometry.update(_reading(theta[[right, left]]))
    assert np.linalg.norm(theta[:2]) > 0.5 and abs(theta[2]) > 0.5
    assert_close(pose[2], theta[2], 1e-9, "heading")
    assert_close(pose[:2], theta[:2], 1e-5, "position")
