"""Manipulability, its gradient, the preferred configuration and the reference point."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close, cached_robot, fd_gradient, random_coordinates

from locoman.model.manipulability import (
    Manipulability,
    manipulability_gradient_of_jacobian,
    manipulability_of_jacobian,
)
from locoman.model.reference import arm_configuration, preferred_configuration, reference_point
from locoman.paper.paper_model import planar2_manipulability, planar2_reference_point


def test_planar2_manipulability_is_eq_45(rng):
    robot = cached_robot("planar2")
    for _ in range(20):
        theta = random_coordinates(robot, rng)
        q = robot.coordinates.to_configuration(theta)
        t2 = theta[robot.arm_v[1]]
        assert_close(
            robot.reference_manipulability.value(q),
            planar2_manipulability(0.3, 0.3, t2),
            1e-12,
            "w planar2",
        )


def test_yoshikawa_definitions_agree(rng):
    for shape in ((3, 6), (2, 2), (6, 7), (3, 2)):
        jac = rng.normal(size=shape)
        m, n = shape
        gram = jac @ jac.T if m <= n else jac.T @ jac
        assert_close(manipulability_of_jacobian(jac), math.sqrt(np.linalg.det(gram)), 1e-10, "w")


def test_gradient_formula_matches_trace_of_pseudo_inverse(rng):
    """SVD form of dw equals w tr(J^+ dJ) for a full-rank J."""
    for shape in ((3, 6), (3, 3), (3, 2)):
        jac = rng.normal(size=shape)
        d_jac = rng.normal(size=shape + (4,))
        w, grad = manipulability_gradient_of_jacobian(jac, d_jac)
        expected = [w * np.trace(np.linalg.pinv(jac) @ d_jac[:, :, k]) for k in range(4)]
        assert_close(grad, expected, 1e-10, "gradient")


def test_kinematic_hessian_layout_matches_finite_differences(rng):
    """Guards the reshape of Pinocchio's Hessian tensor (column-major through the binding)."""
    robot = cached_robot("panda")
    manip = Manipulability(robot.model, robot.ee_frame_id, robot.arm_v, "full")
    q = robot.coordinates.to_configuration(random_coordinates(robot, rng))
    h = 1e-6
    d_jac = manip.jacobian_derivatives(q)
    for k, iv in enumerate(robot.arm_v):
        e = np.zeros(robot.model.nv)
        e[iv] = h
        fd = (
            manip.jacobian(pin.integrate(robot.model, q, e))
            - manip.jacobian(pin.integrate(robot.model, q, -e))
        ) / (2 * h)
        assert_close(d_jac[:, :, k], fd, 1e-7, f"dJ/dq_{k}")


@pytest.mark.parametrize("task", ["translational", "full"])
def test_gradient_matches_finite_differences_for_every_arm(any_robot, rng, task):
    if any_robot.task == "planar" and task == "full":
        task = "planar"
    manip = Manipulability(any_robot.model, any_robot.ee_frame_id, any_robot.arm_v, task)
    for _ in range(3):
        q = any_robot.coordinates.to_configuration(random_coordinates(any_robot, rng))
        w, grad = manip.value_and_gradient(q)
        assert w >= 0.0
        fd = fd_gradient(manip.value, any_robot.model, q, any_robot.arm_v)
        assert_close(grad, fd, 1e-7 * max(1.0, float(np.max(np.abs(fd)))), f"grad w ({task})")


def test_planar2_reference_point_is_eqs_46_47():
    robot = cached_robot("planar2")
    ref = reference_point(robot)
    assert_close(np.degrees(ref.arm_configuration), [-45.0, 90.0], 1e-12, "preferred")
    expected = planar2_reference_point((0.20, 0.0), 0.3, 0.3, -math.pi / 4, math.pi / 2)
    assert_close(ref.position_platform, expected, 1e-12, "P_r")
    assert_close(ref.manipulability, 0.09, 1e-12, "w_max = L1 L2")


@pytest.mark.parametrize("arm", ["puma", "ur5", "panda", "kinova", "z1"])
def test_preferred_configuration_is_a_maximum_within_limits(arm, rng):
    robot = cached_robot(arm)
    best, w_best = preferred_configuration(robot)
    lo, hi = robot.arm_limits()
    assert np.all(best >= np.where(np.isfinite(lo), lo, -np.inf) - 1e-9)
    assert np.all(best <= np.where(np.isfinite(hi), hi, np.inf) + 1e-9)
    manip = robot.reference_manipulability
    k = robot.manipulability_joints
    for _ in range(200):
        trial = best.copy()
        trial[:k] = best[:k] + rng.normal(scale=0.05, size=k)
        trial = np.clip(
            trial, np.where(np.isfinite(lo), lo, -10), np.where(np.isfinite(hi), hi, 10)
        )
        assert manip.value(arm_configuration(robot, trial)) <= w_best + 1e-9
    ref = reference_point(robot)
    assert abs(ref.position_platform[1]) < 1e-6, "the first joint turns P_r straight ahead"
    assert ref.position_platform[0] > robot.constraints.axle_midpoint[0]
