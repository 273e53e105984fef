"""The motors' torque-speed line, against its closed form, on the full and MuJoCo plants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_close, cached_robot

from locoman.errors import ParameterError
from locoman.model.reference import reference_point
from locoman.sim.plants.full_plant import FullPlant
from locoman.sim.plants.motors import LABMATE_WHEEL, MotorRatings, motor_ratings
from locoman.sim.plants.mujoco_model import ContactSettings
from locoman.sim.plants.mujoco_plant import MujocoPlant

PERIOD = 0.01
STALL, NO_LOAD = LABMATE_WHEEL


def test_the_line_runs_from_the_stall_torque_to_zero_at_the_no_load_speed():
    """tau_hi = min(tau_s, tau_s (1 - w/w0)), tau_lo = max(-tau_s, -tau_s (1 + w/w0))."""
    ratings = MotorRatings(np.full(5, 10.0), np.full(5, 4.0))
    low, high = ratings.limits(np.array([0.0, 2.0, 4.0, 8.0, -2.0]))
    assert_close(high, [10.0, 5.0, 0.0, -10.0, 10.0], 1e-15, "upper limit")
    assert_close(low, [-10.0, -10.0, -10.0, -10.0, -5.0], 1e-15, "lower limit")
    applied, saturated = ratings.saturate(np.array([3.0, 6.0, 1.0, 0.0, -7.0]), np.zeros(5) + 2.0)
    assert_close(applied, [3.0, 5.0, 1.0, 0.0, -7.0], 1e-15, "clipped at w = 2")
    assert saturated.tolist() == [False, True, False, False, False]


def test_ratings_come_from_the_urdf_limits_and_the_labmate_wheels():
    """PUMA: the URDF's effort and velocity per joint; the wheels have none: the LABMATE's."""
    ratings = motor_ratings(cached_robot("puma"))
    assert_close(ratings.stall_torque, [STALL, STALL, 100, 190, 90, 25, 20, 20], 0.0, "tau_s")
    assert_close(ratings.no_load_speed, [NO_LOAD, NO_LOAD, 2.5, 2.5, 2.5, 5, 5, 5], 0.0, "w0")
    override = motor_ratings(cached_robot("puma"), wheel_torque_limit=7.0)
    assert_close(override.stall_torque[:2], [7.0, 7.0], 0.0, "--wheel-torque-limit")
    with pytest.raises(ParameterError, match="must be > 0"):
        motor_ratings(cached_robot("puma"), wheel_torque_limit=-1.0)


def test_a_rolling_platform_tops_out_at_the_wheels_no_load_speed():
    """Full plant (ideal rolling), both wheels commanded 5 x their stall torque from rest: the
    line alone limits them, tau = tau_s (1 - w/w0) against the platform's reflected inertia,
    so w -> w0 with a time constant of about 0.3 s (3 s: within 1e-3) and does not pass it
    by more than the integrator's step across the line's kink (measured 3.8e-4 relative)."""
    robot = cached_robot("planar2")
    plant = FullPlant(robot, substeps=2)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference_point(robot).arm_configuration
    plant.reset(theta)
    command = np.concatenate([[5 * STALL, 5 * STALL], np.zeros(robot.n_arm)])
    peak = 0.0
    for _ in range(300):
        plant.step(command, PERIOD)
        peak = max(peak, float(np.abs(plant.nu[:2]).max()))
    assert peak <= NO_LOAD * (1.0 + 1e-3)
    assert_close(plant.nu[:2], [NO_LOAD, NO_LOAD], 1e-3 * NO_LOAD, "wheel rates after 3 s")
    assert plant.true_state().extras["motor_saturation"][0]


def test_a_wheel_spinning_on_ice_settles_below_its_no_load_speed():
    """MuJoCo at mu = 0.001: the wheel slides, so only the line and the kinetic friction's
    torque r mu N act on it: it settles at w0 (1 - r mu N / tau_s) and never passes w0."""
    robot = cached_robot("planar2")
    mu = 0.001
    plant = MujocoPlant(robot, ContactSettings(friction=mu), period=PERIOD, arm_damping=1e3)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference_point(robot).arm_configuration
    plant.reset(theta)
    command = np.concatenate([[STALL, STALL], np.zeros(robot.n_arm)])
    rates = []
    for _ in range(100):
        plant.step(command, PERIOD)
        rates.append(plant.read_sensors().wheel_rates.copy())
    rates = np.array(rates)
    load = robot.wheel_radius * mu * 350.0  # N about 347 N a wheel at rest (docs/physics.md)
    assert rates.max() <= NO_LOAD * (1.0 + 1e-6)
    assert_close(rates[-1], [NO_LOAD * (1 - load / STALL)] * 2, 2e-3 * NO_LOAD, "settled")
    assert math.isfinite(float(np.abs(plant.wheel_slip()).max()))


def test_a_light_joint_on_its_line_settles_at_its_no_load_speed_with_the_plants_step():
    """A light arm joint whose motor's line is stiff against its inertia (planar2's elbow and
    shoulder at 1000 N m and 1 rad/s: the elbow's time constant I / (tau_s / w0) is 12 µs
    against the plant's 5 ms RK4 step, as Stretch's wrist is on its URDF ratings), driven at
    5 x its stall torque from rest: it reaches w0 and never passes it, and the whole robot
    moves as a 400-substep RK4 finds (measured: within 1.1e-3 rad/s), where the explicit
    stages diverged (rates of 1e2 rad/s in the first period, then NaN)."""
    robot = cached_robot("planar2")
    ratings = MotorRatings(np.r_[STALL, STALL, 1e3, 1e3], np.r_[NO_LOAD, NO_LOAD, 1.0, 1.0])
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference_point(robot).arm_configuration
    command = np.r_[0.0, 0.0, 0.0, 5e3]
    coarse, fine = FullPlant(robot, 2, ratings=ratings), FullPlant(robot, 400, ratings=ratings)
    for plant in (coarse, fine):
        plant.reset(theta)
    peak = 0.0
    for _ in range(20):
        for plant in (coarse, fine):
            plant.step(command, PERIOD)
        peak = max(peak, abs(float(coarse.nu[3])))
    assert peak <= 1.0 + 1e-3
    assert_close(coarse.nu, fine.nu, 2e-3, "rates after 0.2 s, against 400 substeps")
