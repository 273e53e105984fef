"""The full plant's compiled RK4 equals its Python RK4 (the oracle)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ALL_ARMS, assert_close, cached_robot

from locoman.model.reference import reference_point
from locoman.sim.plants.full_plant import WholeBodyDynamics
from locoman.sim.plants.motors import MotorRatings


@pytest.mark.parametrize("arm", ALL_ARMS)
def test_the_compiled_rk4_equals_the_python_rk4(arm, rng):
    """Ten 5 ms steps from the preferred arm, moving, under torques; then with a state- and
    time-dependent external force (as the pulling operator and joint damping add) and motors
    whose torque-speed line clips the wheels' torques."""
    robot = cached_robot(arm)
    dynamics = WholeBodyDynamics(robot)
    nx = dynamics.S.shape[1]
    theta = np.zeros(robot.model.nv)
    theta[:3] = rng.normal(0.0, 1.0, 3)
    theta[robot.arm_v] = reference_point(robot).arm_configuration
    nu, tau = rng.normal(0.0, 0.5, nx), rng.normal(0.0, 1.0, nx)

    def pull(s, theta, nu):
        return 0.1 * np.sin(theta[2] + 10.0 * s) * np.tanh(nu)

    arm = np.full(nx - 2, 1.0)  # a stiff line on the light wrists: its implicit drag too
    motors = MotorRatings(np.r_[0.5, 0.5, 50.0 * arm], np.r_[20.0, 20.0, 0.5 * arm])
    for external, ratings in ((None, None), (pull, motors)):
        fast, slow = (theta, nu), (theta, nu)
        for _ in range(10):
            fast = dynamics.integrate(*fast, tau, 0.0025, 2, external, ratings)
            slow = dynamics.integrate_python(*slow, tau, 0.0025, 2, external, ratings)
        assert_close(fast[0], slow[0], 1e-12, f"theta ({arm})")
        assert_close(fast[1], slow[1], 1e-12 * max(1.0, np.max(np.abs(slow[1]))), f"nu ({arm})")


@pytest.mark.parametrize("arm", ["planar2", "puma"])
def test_the_compiled_platform_rk4_equals_the_float_rk4(arm, rng):
    """The reduced plant's structured dynamics: 200 periods under changing torques."""
    from locoman.model.platform_dynamics import platform_dynamics_for

    dynamics = platform_dynamics_for(cached_robot(arm))
    assert dynamics._structured_params is not None
    fast = slow = (np.r_[rng.normal(0.0, 1.0, 3), 0.0, 0.0], np.zeros(2))
    for _ in range(200):
        tau = rng.normal(0.0, 2.0, 2)
        fast = dynamics.integrate(*fast, tau, 0.005, 2)
        slow = dynamics.integrate_floats(*slow, tau, 0.005, 2)
    assert_close(fast[0], slow[0], 1e-12, "platform coordinates")
    assert_close(fast[1], slow[1], 1e-12, "wheel rates")


@pytest.mark.parametrize("arm", ["puma", "panda"])
def test_the_compiled_acceleration_equals_pinocchio_solved_by_numpy(arm, rng, monkeypatch):
    from locoman.model.jit import COMPILED_ENV

    robot = cached_robot(arm)
    fast = WholeBodyDynamics(robot)
    monkeypatch.setenv(COMPILED_ENV, "0")
    slow = WholeBodyDynamics(robot)
    nx = fast.S.shape[1]
    for _ in range(5):
        theta = rng.uniform(-1.0, 1.0, robot.model.nv)
        nu, tau = rng.normal(0.0, 1.0, nx), rng.normal(0.0, 2.0, nx)
        expected = slow.acceleration(theta, nu, tau)
        scale = max(1.0, np.max(np.abs(expected)))
        assert_close(fast.acceleration(theta, nu, tau), expected, 1e-11 * scale, "d nu/dt")
