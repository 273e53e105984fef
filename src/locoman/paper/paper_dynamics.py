r"""The platform's Lagrangian terms of eq. (1): M(q), V(q, q_dot), E, correct and as printed.

Coordinates are the paper's, q = (x_c, y_c, phi, theta_r, theta_l), with (x_c, y_c) the world
position of P_c, the centre of mass of the platform without its driving wheels.  With
t = (cos phi, sin phi) and n = (-sin phi, cos phi), the axle midpoint is P_o = P_c - d t and the
wheel centres are P_o -+ b n (right, left).  The bodies are the chassis (body and casters: mass
m_c at P_c, yaw inertia I_c about P_c) and two wheels (mass m_w at the wheel centre, spin inertia
I_w, diameter inertia I_m).  Their kinetic energy is

.. math::

    T = \tfrac12 m |\dot p_c|^2 + \tfrac12 I \dot\phi^2
        - 2 m_w d \dot\phi (-\dot x_c \sin\phi + \dot y_c \cos\phi)
        + \tfrac12 I_w (\dot\theta_r^2 + \dot\theta_l^2),
    \qquad I = I_c + 2 m_w (d^2 + b^2) + 2 I_m,

and there is no potential energy on flat ground; :meth:`PaperDynamics.mass_matrix` and
:meth:`PaperDynamics.velocity_forces` follow from it.  The matrices printed in section 3.2 mix
this reading with one in the coordinates of P_o (see ``docs/errata.md``); they are kept, as
printed, for comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from locoman.errors import ParameterError
from locoman.model.parameters import LABMATE, PlatformParameters


def checked_vector(name: str, value: object, size: int) -> np.ndarray:
    """Return ``value`` as a finite float vector of shape ``(size,)``, or raise ParameterError."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be a numeric vector of length {size}: {exc}") from None
    if array.shape != (size,):
        raise ParameterError(
            f"{name} must have shape ({size},), got shape {array.shape}; pass {size} numbers"
        )
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite, got {array.tolist()}")
    return array


@dataclass(frozen=True)
class PaperDynamics:
    """M, V and E of eq. (1) for the platform described by ``params``."""

    params: PlatformParameters = LABMATE

    def __post_init__(self) -> None:
        if not isinstance(self.params, PlatformParameters):
            raise ParameterError(
                f"params must be a locoman.PlatformParameters, got {type(self.params).__name__}"
            )

    @staticmethod
    def _phi(q: object) -> float:
        return float(checked_vector("q", q, 5)[2])

    def _phi_and_rate(self, q: object, qdot: object) -> tuple[float, float]:
        return self._phi(q), float(checked_vector("qdot", qdot, 5)[2])

    def _mass_matrix(self, coupling_x: float, coupling_y: float) -> np.ndarray:
        p = self.params
        yaw = p.chassis_yaw_inertia + 2.0 * p.wheel_mass * (p.com_offset**2 + p.half_track**2)
        mass = np.diag([p.total_mass, p.total_mass, yaw + 2.0 * p.wheel_diameter_inertia, 0.0, 0.0])
        mass[3, 3] = mass[4, 4] = p.wheel_spin_inertia
        mass[0, 2] = mass[2, 0] = coupling_x
        mass[1, 2] = mass[2, 1] = coupling_y
        return mass

    def mass_matrix(self, q: object) -> np.ndarray:
        """Return the 5x5 inertia matrix M(q) of eq. (1), derived for P_c coordinates.

        M_13 = 2 m_w d sin(phi), M_23 = -2 m_w d cos(phi), M_33 = I = I_c + 2 m_w (d^2 + b^2)
        + 2 I_m, M_11 = M_22 = m, M_44 = M_55 = I_w.
        """
        phi = self._phi(q)
        lever = 2.0 * self.params.wheel_mass * self.params.com_offset
        return self._mass_matrix(lever * math.sin(phi), -lever * math.cos(phi))

    def velocity_forces(self, q: object, qdot: object) -> np.ndarray:
        """Return V(q, q_dot) of eq. (1): 2 m_w d phi_dot^2 (cos phi, sin phi, 0, 0, 0) [N]."""
        phi, rate = self._phi_and_rate(q, qdot)
        scale = 2.0 * self.params.wheel_mass * self.params.com_offset * rate**2
        return np.array([scale * math.cos(phi), scale * math.sin(phi), 0.0, 0.0, 0.0])

    def input_matrix(self) -> np.ndarray:
        """Return the 5x2 input matrix E of eq. (1): the wheel torques act on theta_r, theta_l."""
        return np.vstack([np.zeros((3, 2)), np.eye(2)])

    def printed_mass_matrix(self, q: object) -> np.ndarray:
        """Return M(q) exactly as printed in section 3.2, reading I_c as the yaw inertia about P_c.

        The printed (2,3) entry, -m_c d cos(phi), breaks the symmetry with the (3,2) entry.
        """
        phi = self._phi(q)
        lever = self.params.chassis_mass * self.params.com_offset
        mass = self._mass_matrix(-lever * math.sin(phi), lever * math.cos(phi))
        mass[1, 2] = -lever * math.cos(phi)
        return mass

    def printed_velocity_forces(self, q: object, qdot: object) -> np.ndarray:
        """Return V(q, q_dot) as printed in section 3.2: -m_c d phi_dot^2 (cos, sin, 0, 0, 0)."""
        phi, rate = self._phi_and_rate(q, qdot)
        scale = -self.params.chassis_mass * self.params.com_offset * rate**2
        return np.array([scale * math.cos(phi), scale * math.sin(phi), 0.0, 0.0, 0.0])

    def printed_lagrange_residuals(
        self, q: object, qdot: object, qddot: object, multipliers: object, tau: object
    ) -> np.ndarray:
        """Return the left minus right sides of the printed Lagrange equations (26)-(30).

        ``multipliers`` = (lambda_1, lambda_2, lambda_3) [N], ``tau`` = (tau_r, tau_l) [N m];
        I_c is read as in :meth:`printed_mass_matrix`.
        """
        phi, rate = self._phi_and_rate(q, qdot)
        xdd, ydd, phidd, thrdd, thldd = checked_vector("qddot", qddot, 5)
        lam1, lam2, lam3 = checked_vector("multipliers", multipliers, 3)
        tau_r, tau_l = checked_vector("tau", tau, 2)
        p = self.params
        mcd = p.chassis_mass * p.com_offset
        s, c = math.sin(phi), math.cos(phi)
        yaw = self.printed_mass_matrix(q)[2, 2]
        return np.array(
            [
                p.total_mass * xdd - mcd * (phidd * s + rate**2 * c) - lam1 * s - (lam2 + lam3) * c,
                p.total_mass * ydd - mcd * (phidd * c - rate**2 * s) + lam1 * c - (lam2 + lam3) * s,
                -mcd * (xdd * s - ydd * c)
                + yaw * phidd
                - p.com_offset * lam1
                + p.half_track * (lam3 - lam2),
                p.wheel_spin_inertia * thrdd + lam2 * p.wheel_radius - tau_r,
                p.wheel_spin_inertia * thldd + lam3 * p.wheel_radius - tau_l,
            ]
        )
