"""The Pinocchio-derived nonholonomic model agrees with the paper's closed forms and with itself.

Independent truths used: the paper's A (22), S, s3, s4, M and Phi in closed form
(locoman.paper.paper_model, itself checked against a sympy Lagrangian in
test_paper_model.py), finite differences through pin.integrate, and the
invariants A v = 0 and phi - c (theta_r - theta_l) = const.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close, cached_robot, random_coordinates

from locoman import LABMATE
from locoman.control.platform_law import Gains, LinearizingLaw
from locoman.errors import SingularityError
from locoman.model.constraints import WheelConstraints
from locoman.model.platform_dynamics import platform_dynamics_for
from locoman.paper.paper_model import PaperModel, lie_bracket

PAPER = PaperModel(LABMATE)


@pytest.fixture(scope="module")
def dynamics():
    return platform_dynamics_for(cached_robot("planar2"))


def paper_coordinates(dyn, theta: np.ndarray) -> np.ndarray:
    """Return (x_c, y_c, phi, theta_r, theta_l) from the platform model's coordinates."""
    return theta[[0, 1, 2, *dyn.constraints.wheel_v]]


def paper_velocity_map(dyn, theta: np.ndarray) -> np.ndarray:
    """Return L with paper q_dot = L v (v: Pinocchio velocity of the platform model)."""
    g = dyn.coordinates.velocity_map(theta)
    return g[[0, 1, 2, *dyn.constraints.wheel_v]]


def test_null_space_basis_annihilates_constraints(any_robot, rng):
    for _ in range(20):
        q = any_robot.coordinates.to_configuration(random_coordinates(any_robot, rng))
        a = any_robot.constraints.constraint_matrix(q)
        s = any_robot.constraints.null_space_basis(q)
        assert a.shape == (3, any_robot.model.nv)
        assert np.linalg.matrix_rank(s) == any_robot.model.nv - 3
        assert_close(a @ s, 0.0, 1e-12, "A S")


def test_constraints_are_derived_at_each_configuration(any_robot, rng):
    """The cached A equals the rows derived afresh from the wheel Jacobians at random q."""
    cons = any_robot.constraints
    for _ in range(10):
        q = any_robot.coordinates.to_configuration(random_coordinates(any_robot, rng))
        full = cons.full_constraint_matrix(q)
        assert np.linalg.matrix_rank(full, tol=1e-9) == 3
        assert_close(full[cons.rows], cons.constraint_matrix(q), 1e-12, "A(q) vs cached A")
        # The dropped row is a combination of the kept ones (coaxial wheels' lateral rows).
        residual = full - full @ np.linalg.pinv(full[cons.rows]) @ full[cons.rows]
        assert_close(residual, 0.0, 1e-12, "row space")


def test_pinocchio_constraints_span_the_papers_rows(dynamics, rng):
    for _ in range(20):
        theta = rng.uniform(-4, 4, 5)
        q = dynamics.configuration(theta)
        a_pin = dynamics.constraints.constraint_matrix(q)
        a_paper = PAPER.constraint_matrix(paper_coordinates(dynamics, theta))
        # Both describe the same velocities: A_paper L v = 0 iff A_pin v = 0.
        mapped = a_paper @ paper_velocity_map(dynamics, theta)
        assert np.linalg.matrix_rank(np.vstack([a_pin, mapped]), tol=1e-9) == 3
        assert_close(mapped @ dynamics.S, 0.0, 1e-12, "A_paper L S")


def test_null_space_basis_maps_to_the_papers_s(dynamics, rng):
    """With nu = wheel rates, L S equals the paper's S(q) column by column."""
    for _ in range(20):
        theta = rng.uniform(-4, 4, 5)
        mapped = paper_velocity_map(dynamics, theta) @ dynamics.S
        assert_close(
            mapped,
            PAPER.null_space_basis(paper_coordinates(dynamics, theta)),
            1e-12,
            "L S vs paper S",
        )


def test_drift_matches_finite_differences(any_robot, rng):
    """A_dot v from wheel accelerations equals d/dt (A(q(t)) v) along q(t) = q + t v."""
    cons = any_robot.constraints
    h = 1e-6
    for _ in range(5):
        q = any_robot.coordinates.to_configuration(random_coordinates(any_robot, rng))
        v = rng.normal(size=any_robot.model.nv)
        plus = cons.full_constraint_matrix(pin.integrate(any_robot.model, q, h * v))[cons.rows]
        minus = cons.full_constraint_matrix(pin.integrate(any_robot.model, q, -h * v))[cons.rows]
        assert_close(cons.drift(q, v), (plus - minus) @ v / (2 * h), 1e-7, "A_dot v")


def test_drift_in_paper_coordinates_matches_closed_form(rng):
    """The paper's A depends on phi; its A_dot q_dot agrees with finite differences."""
    for _ in range(10):
        q, qdot = rng.normal(size=5), rng.normal(size=5)
        h = 1e-6
        fd = (PAPER.constraint_matrix(q + h * qdot) - PAPER.constraint_matrix(q - h * qdot)) @ qdot
        assert_close(
            PAPER.constraint_matrix_derivative_times_velocity(q, qdot),
            fd / (2 * h),
            1e-8,
            "paper A_dot q_dot",
        )


def _pinocchio_fields(dyn):
    """Vector fields s_i(theta) = G(theta) S e_i in the paper's coordinate order."""
    order = [0, 1, 2, *dyn.constraints.wheel_v]
    inverse = np.argsort(order)

    def field(i):
        def s(x):
            theta = x[inverse]
            return (dyn.coordinates.velocity_map(theta) @ dyn.S[:, i])[order]

        return s

    return field(0), field(1)


def test_lie_brackets_of_pinocchio_fields_match_the_paper(dynamics, rng):
    s1, s2 = _pinocchio_fields(dynamics)
    for _ in range(5):
        x = rng.uniform(-3, 3, 5)
        s3 = lie_bracket(s1, s2, x)
        assert_close(s3, PAPER.lie_bracket_s3(x), 1e-8, "s3")
        s4 = lie_bracket(s1, lambda y: lie_bracket(s1, s2, y), x, eps=1e-4)
        assert_close(s4, PAPER.lie_bracket_s4(x), 1e-6, "s4")
        dist = np.column_stack([s1(x), s2(x), s3, s4])
        assert np.linalg.matrix_rank(dist, tol=1e-6) == 4
        # Exactly one integrable constraint: the annihilator is d(phi - c(theta_r - theta_l)).
        _, _, vt = np.linalg.svd(dist.T)
        normal = vt[-1] / vt[-1][2]
        assert_close(normal, [0, 0, 1, -LABMATE.c, LABMATE.c], 1e-7, "annihilator")


def test_integrated_motion_keeps_holonomic_relation(dynamics, rng):
    """Under random wheel torques the plant keeps A v = 0 and phi - c(theta_r - theta_l)."""
    theta, nu = np.zeros(5), np.zeros(2)
    right, left = dynamics.constraints.wheel_v
    for k in range(2000):
        t = 0.005 * k
        tau = np.array([1.0 + np.sin(1.3 * t), -1.0 + np.sin(2.1 * t)]) + 0.1 * rng.normal(size=2)
        theta, nu = dynamics.integrate(theta, nu, tau, 0.005, 1)
        q = dynamics.configuration(theta)
        assert dynamics.constraints.violation(q, dynamics.S @ nu) < 1e-12
    assert abs(theta[2]) > 1.0, "the platform should have turned for the test to mean anything"
    assert abs(theta[2] - LABMATE.c * (theta[right] - theta[left])) < 1e-9


def test_mass_matrix_and_bias_match_the_derived_paper_dynamics(dynamics, rng):
    """CRBA and RNEA of the URDF, mapped to paper coordinates, equal the derived M and V."""
    model, data = dynamics.model, dynamics.data
    for _ in range(20):
        theta = rng.uniform(-4, 4, 5)
        rates = rng.normal(size=5)
        q = dynamics.configuration(theta)
        ell = np.linalg.inv(paper_velocity_map(dynamics, theta))  # v = ell @ q_dot(paper)
        v = ell @ rates
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        # d(ell)/dt q_dot by finite differences in phi
        h = 1e-6
        dphi = np.zeros(5)
        dphi[2] = h
        ell_dot = (
            (
                np.linalg.inv(paper_velocity_map(dynamics, theta + dphi))
                - np.linalg.inv(paper_velocity_map(dynamics, theta - dphi))
            )
            / (2 * h)
            * rates[2]
        )
        bias = pin.nonLinearEffects(model, data, q, v)
        m_paper = ell.T @ mass @ ell
        v_paper = ell.T @ (bias + mass @ ell_dot @ rates)
        x = paper_coordinates(dynamics, theta)
        assert_close(m_paper, PAPER.mass_matrix(x), 1e-10, "M")
        assert_close(v_paper, PAPER.velocity_forces(x, rates), 1e-7, "V")


def test_decoupling_matrix_from_pinocchio_matches_eqs_34_to_38(dynamics, rng):
    for point in ([0.6243, 0.0], [0.3, -0.2], [-0.5, 0.4]):
        law = LinearizingLaw(dynamics, np.array(point))
        for _ in range(5):
            theta = rng.uniform(-4, 4, 5)
            nu = rng.normal(size=2)
            q = dynamics.configuration(theta)
            y = law.output(q)
            out = law.evaluate(q, nu, y, np.zeros(2), np.zeros(2))
            x = paper_coordinates(dynamics, theta)
            assert_close(out.decoupling, PAPER.decoupling_matrix(x, point), 1e-12, "Phi")
            det = (
                -(LABMATE.wheel_radius**2)
                * (LABMATE.com_offset + point[0])
                / (2 * LABMATE.half_track)
            )
            assert abs(np.linalg.det(out.decoupling) - det) < 1e-12


def test_law_refuses_reference_point_on_the_wheel_axis(dynamics):
    with pytest.raises(SingularityError, match="wheel axis"):
        LinearizingLaw(dynamics, np.array([-LABMATE.com_offset, 0.3]))


def test_linearizing_torques_match_the_papers_closed_form(dynamics, rng):
    """eqs. (39)-(40) from Pinocchio equal the closed form with the derived M and V."""
    point = np.array([0.6243, 0.05])
    law = LinearizingLaw(dynamics, point, Gains())
    for _ in range(20):
        theta = rng.uniform(-4, 4, 5)
        nu = rng.normal(size=2)
        q = dynamics.configuration(theta)
        y_d, yd_d, ydd_d = rng.normal(size=(3, 2))
        out = law.evaluate(q, nu, y_d, yd_d, ydd_d)
        x = paper_coordinates(dynamics, theta)
        tau = PAPER.linearizing_torque(x, nu, out.outer, point)
        assert_close(out.torques, tau, 1e-9, "tau")


def test_wheel_constraints_refuse_non_coaxial_wheels():
    from locoman.errors import JointError
    from locoman.model.robot import platform_models

    model = platform_models().model.copy()
    jid = model.getJointId(LABMATE.left_wheel_joint)
    placement = model.jointPlacements[jid].copy()
    placement.translation = placement.translation + np.array([0.05, 0.0, 0.0])
    model.jointPlacements[jid] = placement
    with pytest.raises(JointError, match="not coaxial"):
        WheelConstraints(model, LABMATE.right_wheel_joint, LABMATE.left_wheel_joint, 0.0762)


def test_fast_integrator_matches_the_array_form_of_rk4(dynamics, rng):
    """integrate() (float arithmetic) equals RK4 written on state_derivative's arrays."""
    theta, nu = rng.normal(size=5), rng.normal(size=2)
    tau = rng.normal(size=2)
    h = 0.004
    f = dynamics.state_derivative
    k1 = f(theta, nu, tau)
    k2 = f(theta + h / 2 * k1[0], nu + h / 2 * k1[1], tau)
    k3 = f(theta + h / 2 * k2[0], nu + h / 2 * k2[1], tau)
    k4 = f(theta + h * k3[0], nu + h * k3[1], tau)
    expected_theta = theta + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    expected_nu = nu + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    got_theta, got_nu = dynamics.integrate(theta, nu, tau, h, 1)
    assert_close(got_theta, expected_theta, 1e-13, "theta")
    assert_close(got_nu, expected_nu, 1e-13, "nu")


def test_lopsided_wheel_falls_back_to_the_general_dynamics(rng):
    """A wheel whose centre of mass is off its axle breaks the constant-mass and
    quadratic-bias structure: the dynamics must notice and take the general path."""
    from locoman.model.platform_dynamics import PlatformDynamics
    from locoman.model.robot import platform_models

    model = platform_models().model.copy()
    jid = model.getJointId(LABMATE.right_wheel_joint)
    inertia = model.inertias[jid]
    model.inertias[jid] = pin.Inertia(inertia.mass, np.array([0.03, 0.0, 0.01]), inertia.inertia)
    cons = WheelConstraints(model, LABMATE.right_wheel_joint, LABMATE.left_wheel_joint, 0.0762)
    dyn = PlatformDynamics(model, cons)
    assert dyn._constant_mass is None and dyn._bias_forms is None
    theta, nu, tau = rng.normal(size=5), rng.normal(size=2), rng.normal(size=2)
    h = 0.004
    k1 = dyn.state_derivative(theta, nu, tau)
    k2 = dyn.state_derivative(theta + h / 2 * k1[0], nu + h / 2 * k1[1], tau)
    k3 = dyn.state_derivative(theta + h / 2 * k2[0], nu + h / 2 * k2[1], tau)
    k4 = dyn.state_derivative(theta + h * k3[0], nu + h * k3[1], tau)
    got_theta, got_nu = dyn.integrate(theta, nu, tau, h, 1)
    assert_close(got_nu, nu + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]), 1e-12, "nu")
    assert_close(got_theta, theta + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]), 1e-12, "th")
