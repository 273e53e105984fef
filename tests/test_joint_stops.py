"""The full plant's joint stops: a critically damped stop of MuJoCo's static stiffness.

Truth: the closed form of a critically damped oscillator hit at speed v (deepest
penetration v / (omega e) at t = 1 / omega), and MuJoCo's
soft joint limit's static sink (1 - d) a / (d k) that the stiffness is derived from.
"""

from __future__ import annotations

import math

import numpy as np

from locoman.sim.operator_spring import OperatorSpring
from locoman.sim.plants.full_plant import FullPlant
from locoman.sim.plants.joint_stops import STOP_FREQUENCY
from tests.conftest import cached_robot


def test_the_stop_stiffness_sinks_as_far_as_mujoco_s_default_limit():
    d, d_max, timeconst, push = 0.9, 0.95, 0.02, 3.0  # MuJoCo's defaults; a0 [rad/s^2]
    k = d / (d_max * timeconst) ** 2
    assert math.isclose(push / STOP_FREQUENCY**2, (1 - d) * push / (d * k), rel_tol=1e-12)
    assert 149.0 < STOP_FREQUENCY < 151.0


def test_a_joint_hitting_its_stop_is_caught_as_a_critically_damped_oscillator():
    robot = cached_robot("planar2")
    plant = FullPlant(robot, substeps=2, spring=OperatorSpring())  # pulled, no hand yet
    theta = robot.neutral_coordinates()
    elbow = robot.arm_v[1]
    upper = robot.arm_limits()[1][1]
    theta[elbow] = upper
    plant.reset(theta)
    speed = 0.05  # [rad/s] into the stop
    plant.nu[3] = speed
    depth, dt = [], 1e-4
    for _ in range(400):  # 40 ms, six time constants
        plant.step(np.zeros(2 + robot.n_arm), dt)
        depth.append(plant.theta[elbow] - upper)
    depth = np.array(depth)
    deepest = speed / (STOP_FREQUENCY * math.e)
    assert math.isclose(depth.max(), deepest, rel_tol=0.03), (depth.max(), deepest)
    assert math.isclose((depth.argmax() + 1) * dt, 1 / STOP_FREQUENCY, rel_tol=0.05)
    assert depth[-1] < 0.0  # released: the rest of the arm and the platform took the momentum
