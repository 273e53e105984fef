"""The paper's analytic platform model: constraints, null space, state space, output, control.

Sections 2-4 of Yamamoto & Yun in their coordinates q = (x_c, y_c, phi, theta_r, theta_l):
(x_c, y_c) is the world position of P_c, the centre of mass of the platform without its driving
wheels; the axle midpoint P_o is a distance d behind P_c; the right wheel is at lateral -b, the
left at +b.  The wheel rates nu = (theta_r_dot, theta_l_dot) parameterize the admissible
velocities, q_dot = S(q) nu (eq. (5)).  The dynamics (M, V, E) come from
:class:`locoman.paper.paper_dynamics.PaperDynamics`; the printed typos are listed in
``docs/errata.md``.
All arrays are numpy, in SI units and radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from locoman.errors import ParameterError, SingularityError

from .paper_dynamics import PaperDynamics, checked_vector

SINGULARITY_TOLERANCE = 1e-6
"""Smallest |d + x_r^c| [m] for which the decoupling matrix (34) counts as invertible."""

# The planar blocks of A, S and Phi rotate with phi, so their phi-derivative is OMEGA times them.
OMEGA = np.array([[0.0, -1.0], [1.0, 0.0]])

VectorField = Callable[[np.ndarray], np.ndarray]


def _positive(name: str, value: float) -> float:
    number = checked_vector(name, [value], 1)[0]
    if not number > 0.0:
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    return float(number)


def lie_bracket(f: VectorField, g: VectorField, q: object, eps: float = 1e-6) -> np.ndarray:
    """Return the Lie bracket [f, g](q) = (dg/dq) f - (df/dq) g by central differences (sec. 2.3).

    ``f`` and ``g`` map R^n to R^n; ``eps`` [same unit as q] is the difference step.
    """
    if not (callable(f) and callable(g)):
        raise ParameterError("f and g must be callables mapping a vector q to a vector")
    shape = np.shape(q)
    if len(shape) != 1 or shape[0] == 0:
        raise ParameterError(f"q must be a non-empty vector, got shape {shape}")
    n = shape[0]
    point = checked_vector("q", q, n)
    step = _positive("eps", eps)

    def jacobian(field: VectorField, name: str) -> tuple[np.ndarray, np.ndarray]:
        value = checked_vector(f"{name}(q)", field(point), n)
        columns = [
            (
                checked_vector(f"{name}(q + eps e_i)", field(point + step * e), n)
                - checked_vector(f"{name}(q - eps e_i)", field(point - step * e), n)
            )
            / (2.0 * step)
            for e in np.eye(n)
        ]
        return value, np.column_stack(columns)

    f_value, f_jac = jacobian(f, "f")
    g_value, g_jac = jacobian(g, "g")
    return g_jac @ f_value - f_jac @ g_value


def planar2_reference_point(
    flange_xy: object, L1: float, L2: float, theta1r: float, theta2r: float
) -> np.ndarray:
    """Return (x_r^c, y_r^c), the 2-link arm's end point at its preferred angles, eqs. (46)-(47).

    ``flange_xy`` = (x_b^c, y_b^c) is the arm base in the platform frame [m]; ``L1``, ``L2`` the
    link lengths [m]; ``theta1r``, ``theta2r`` the preferred joint angles [rad].
    """
    base = checked_vector("flange_xy", flange_xy, 2)
    link1, link2 = _positive("L1", L1), _positive("L2", L2)
    angle1, angle2 = checked_vector("(theta1r, theta2r)", (theta1r, theta2r), 2)
    return (
        base
        + link1 * np.array([math.cos(angle1), math.sin(angle1)])
        + link2 * np.array([math.cos(angle1 + angle2), math.sin(angle1 + angle2)])
    )


def planar2_manipulability(L1: float, L2: float, theta2: float) -> float:
    """Return the planar 2-link arm's manipulability w = L1 L2 |sin theta2| [m^2], eq. (45)."""
    angle = checked_vector("theta2", [theta2], 1)[0]
    return _positive("L1", L1) * _positive("L2", L2) * abs(math.sin(angle))


@dataclass(frozen=True)
class PaperModel(PaperDynamics):
    """The platform of section 3 with the output of section 3.3, for ``params`` (LABMATE)."""

    lie_bracket = staticmethod(lie_bracket)
    planar2_reference_point = staticmethod(planar2_reference_point)
    planar2_manipulability = staticmethod(planar2_manipulability)

    # Section 3.1: constraints and their null space.
    def constraint_matrix(self, q: object) -> np.ndarray:
        """Return the 3x5 constraint matrix A(q) of eq. (22), A(q) q_dot = 0."""
        phi = checked_vector("q", q, 5)[2]
        p = self.params
        s, c = math.sin(phi), math.cos(phi)
        b, r, d = p.half_track, p.wheel_radius, p.com_offset
        return np.array([[-s, c, -d, 0.0, 0.0], [-c, -s, -b, r, 0.0], [-c, -s, b, 0.0, r]])

    def constraint_matrix_derivative_times_velocity(self, q: object, qdot: object) -> np.ndarray:
        """Return A_dot(q, q_dot) q_dot (3,), the velocity term of the differentiated eq. (22)."""
        velocity = checked_vector("qdot", qdot, 5)
        planar = self.constraint_matrix(q)[:, :2] @ OMEGA.T
        return velocity[2] * planar @ velocity[:2]

    def _basis_and_rotated_planar_block(self, q: object) -> tuple[np.ndarray, np.ndarray]:
        phi = checked_vector("q", q, 5)[2]
        c, b, d = self.params.c, self.params.half_track, self.params.com_offset
        s_, c_ = math.sin(phi), math.cos(phi)
        basis = np.array(
            [
                [c * (b * c_ - d * s_), c * (b * c_ + d * s_)],
                [c * (b * s_ + d * c_), c * (b * s_ - d * c_)],
                [c, -c],
                [1.0, 0.0],
                [0.0, 1.0],
            ]
        )
        return basis, OMEGA @ basis[:2]

    def null_space_basis(self, q: object) -> np.ndarray:
        """Return the 5x2 null-space basis S(q) = [s1 s2] of section 3.1, q_dot = S nu (eq. (5))."""
        return self._basis_and_rotated_planar_block(q)[0]

    def null_space_basis_derivative(self, q: object, qdot: object) -> np.ndarray:
        """Return S_dot(q, q_dot) (5x2), the time derivative of S along q_dot (used in eq. (6))."""
        phidot = checked_vector("qdot", qdot, 5)[2]
        derivative = np.zeros((5, 2))
        derivative[:2] = phidot * self._basis_and_rotated_planar_block(q)[1]
        return derivative

    def lie_bracket_s3(self, q: object) -> np.ndarray:
        """Return s3 = [s1, s2] = r c (-sin phi, cos phi, 0, 0, 0) as printed in section 3.1."""
        phi = checked_vector("q", q, 5)[2]
        scale = self.params.wheel_radius * self.params.c
        return np.array([-scale * math.sin(phi), scale * math.cos(phi), 0.0, 0.0, 0.0])

    def lie_bracket_s4(self, q: object) -> np.ndarray:
        """Return s4 = [s1, s3] = -r c^2 (cos phi, sin phi, 0, 0, 0) as printed in section 3.1."""
        phi = checked_vector("q", q, 5)[2]
        scale = -self.params.wheel_radius * self.params.c**2
        return np.array([scale * math.cos(phi), scale * math.sin(phi), 0.0, 0.0, 0.0])

    def accessibility_distribution(self, q: object) -> np.ndarray:
        """Return the 5x4 matrix [s1 s2 s3 s4] whose columns span Delta* of eq. (23)."""
        return np.column_stack(
            [self.null_space_basis(q), self.lie_bracket_s3(q), self.lie_bracket_s4(q)]
        )

    def holonomic_constraint(self, q: object) -> float:
        """Return phi - c (theta_r - theta_l), zero on the holonomic constraint (25) [rad]."""
        _, _, phi, theta_r, theta_l = checked_vector("q", q, 5)
        return float(phi - self.params.c * (theta_r - theta_l))

    # Sections 2.2 and 3.2: the reduced dynamics and the state-space form (8).
    def reduced_mass_matrix(self, q: object) -> np.ndarray:
        """Return S^T M S (2x2) [kg m^2], the inertia seen by the wheel rates, eq. (6)."""
        basis = self.null_space_basis(q)
        return basis.T @ self.mass_matrix(q) @ basis

    def reduced_bias(self, q: object, nu: object) -> np.ndarray:
        """Return S^T (M S_dot nu + V) (2,) [N m], the velocity terms of eq. (6)."""
        rates = checked_vector("nu", nu, 2)
        basis = self.null_space_basis(q)
        qdot = basis @ rates
        bias = self.mass_matrix(q) @ self.null_space_basis_derivative(q, qdot) @ rates
        return basis.T @ (bias + self.velocity_forces(q, qdot))

    def drift(self, q: object, nu: object) -> np.ndarray:
        """Return f2 = -(S^T M S)^-1 (S^T M S_dot nu + S^T V) (2,) [rad/s^2], eq. (8)."""
        return -np.linalg.solve(self.reduced_mass_matrix(q), self.reduced_bias(q, nu))

    def reduced_input_matrix(self, q: object) -> np.ndarray:
        """Return (S^T M S)^-1 S^T E (2x2), the input matrix of the nu rows of eq. (8)."""
        basis = self.null_space_basis(q)
        return np.linalg.solve(self.reduced_mass_matrix(q), basis.T @ self.input_matrix())

    def state_derivative(self, x: object, tau: object) -> np.ndarray:
        """Return x_dot = (S nu, f2 + (S^T M S)^-1 S^T E tau) (7,) for x = (q, nu), eq. (8)."""
        state = checked_vector("x", x, 7)
        torque = checked_vector("tau", tau, 2)
        q, nu = state[:5], state[5:]
        nudot = self.drift(q, nu) + self.reduced_input_matrix(q) @ torque
        return np.concatenate([self.null_space_basis(q) @ nu, nudot])

    # Section 3.3: the output, its decoupling matrix and the linearizing law.
    def _reference_point(self, reference_point: object) -> tuple[float, float]:
        x_r, y_r = checked_vector("reference_point", reference_point, 2)
        return float(x_r), float(y_r)

    def reference_output(self, q: object, reference_point: object) -> np.ndarray:
        """Return y = h(q) = (x_r, y_r) [m], the world position of P_r, eqs. (31)-(33)."""
        x_c, y_c, phi = checked_vector("q", q, 5)[:3]
        x_r, y_r = self._reference_point(reference_point)
        s, c = math.sin(phi), math.cos(phi)
        return np.array([x_c + x_r * c - y_r * s, y_c + x_r * s + y_r * c])

    def output_jacobian(self, q: object, reference_point: object) -> np.ndarray:
        """Return J_h = dh/dq (2x5) of the output (33), used in eq. (12)."""
        phi = checked_vector("q", q, 5)[2]
        x_r, y_r = self._reference_point(reference_point)
        s, c = math.sin(phi), math.cos(phi)
        return np.array(
            [[1.0, 0.0, -x_r * s - y_r * c, 0.0, 0.0], [0.0, 1.0, x_r * c - y_r * s, 0.0, 0.0]]
        )

    def decoupling_matrix(self, q: object, reference_point: object) -> np.ndarray:
        """Return Phi(q) = J_h S (2x2) [m/rad], eqs. (34)-(38); the printed (38) is Phi_22."""
        phi = checked_vector("q", q, 5)[2]
        x_r, y_r = self._reference_point(reference_point)
        p = self.params
        ahead, right, left = p.com_offset + x_r, p.half_track - y_r, p.half_track + y_r
        s, c = math.sin(phi), math.cos(phi)
        return p.c * np.array(
            [
                [right * c - ahead * s, left * c + ahead * s],
                [right * s + ahead * c, left * s - ahead * c],
            ]
        )

    def decoupling_matrix_derivative(
        self, q: object, qdot: object, reference_point: object
    ) -> np.ndarray:
        """Return Phi_dot(q, q_dot) (2x2), the time derivative of eq. (34) used in eq. (40)."""
        phidot = checked_vector("qdot", qdot, 5)[2]
        return phidot * OMEGA @ self.decoupling_matrix(q, reference_point)

    def decoupling_determinant(self, reference_point: object) -> float:
        """Return det Phi = -r^2 (d + x_r^c) / (2 b) [m^2/rad^2], independent of q (sec. 3.3)."""
        x_r, _ = self._reference_point(reference_point)
        p = self.params
        return -(p.wheel_radius**2) * (p.com_offset + x_r) / (2.0 * p.half_track)

    def require_nonsingular_decoupling(
        self, reference_point: object, tol: float = SINGULARITY_TOLERANCE
    ) -> None:
        """Raise SingularityError if P_r lies within ``tol`` [m] of the wheel axis x_r^c = -d."""
        x_r, _ = self._reference_point(reference_point)
        gap = self.params.com_offset + x_r
        if abs(gap) <= _positive("tol", tol):
            raise SingularityError(
                f"the decoupling matrix Phi is singular: reference point x_r^c = {x_r!r} m lies "
                f"on the wheel axis x_r^c = -d = {-self.params.com_offset!r} m "
                f"(|d + x_r^c| = {abs(gap):.3g} m <= {tol:g} m, "
                f"det Phi = {self.decoupling_determinant(reference_point) + 0.0:.3g}); "
                "move P_r off the wheel axis, e.g. ahead of it (x_r^c > -d)"
            )

    def linearizing_torque(
        self, q: object, nu: object, v: object, reference_point: object
    ) -> np.ndarray:
        """Return the wheel torques tau = (tau_r, tau_l) [N m] of eqs. (39)-(40).

        tau = (S^T M S) u + S^T M S_dot nu + S^T V with u = Phi^-1 (v - Phi_dot nu); since
        S^T E = I, the output then obeys y_ddot = v [m/s^2].
        """
        rates = checked_vector("nu", nu, 2)
        command = checked_vector("v", v, 2)
        self.require_nonsingular_decoupling(reference_point)
        qdot = self.null_space_basis(q) @ rates
        phi_dot_nu = self.decoupling_matrix_derivative(q, qdot, reference_point) @ rates
        u = np.linalg.solve(self.decoupling_matrix(q, reference_point), command - phi_dot_nu)
        return self.reduced_mass_matrix(q) @ u + self.reduced_bias(q, rates)
