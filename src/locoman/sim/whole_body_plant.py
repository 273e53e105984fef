r"""The plant of the QP mode: the full constrained dynamics of platform + arm.

.. math::
    \dot\theta = G(\theta)\,S\nu, \qquad
    \dot\nu = (S^T M S)^{-1}(\tau - S^T h) \qquad \text{(eqs. (5), (6), } \dot S = 0)

integrated by fixed-step RK4 with the torques held, so the nonholonomic
constraints hold by construction.  :func:`locked_arm_dynamics` gives the
platform with the arm locked as a payload: the model on which the paper's law
and the QP with a held arm are the same controller.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.model.platform_dynamics import PlatformDynamics
from locoman.model.robot import MobileManipulator


class WholeBodyPlant:
    """Constrained dynamics of platform + arm in the coordinates (theta, nu).

    :param robot: the mobile manipulator (its full model, arm included).
    """

    def __init__(self, robot: MobileManipulator) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.coordinates = robot.coordinates
        self.S = robot.constraints.null_space_basis(None)
        self.St = np.ascontiguousarray(self.S.T)

    def acceleration(self, theta: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        r"""Return :math:`\dot\nu = (S^T M S)^{-1}(\tau - S^T h)` (eq. (6))."""
        q = self.coordinates.to_configuration(theta)
        return self._acceleration(q, self.S @ nu, tau)

    def _acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        bias = pin.nonLinearEffects(self.model, self.data, q, v)
        return np.linalg.solve(self.St @ mass @ self.S, tau - self.St @ bias)

    def derivative(
        self, theta: np.ndarray, nu: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (d theta/dt, d nu/dt) with the torques ``tau`` [N m]."""
        q = self.coordinates.to_configuration(theta)
        v = self.S @ nu
        return self.coordinates.rates_from_velocity(theta, v), self._acceleration(q, v, tau)

    def integrate(
        self, theta: np.ndarray, nu: np.ndarray, tau: np.ndarray, dt: float, steps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (theta, nu) after ``steps`` classical RK4 steps of ``dt`` with ``tau`` held."""
        f = self.derivative
        half, sixth = 0.5 * dt, dt / 6.0
        for _ in range(steps):
            k1t, k1n = f(theta, nu, tau)
            k2t, k2n = f(theta + half * k1t, nu + half * k1n, tau)
            k3t, k3n = f(theta + half * k2t, nu + half * k2n, tau)
            k4t, k4n = f(theta + dt * k3t, nu + dt * k3n, tau)
            theta = theta + sixth * (k1t + 2.0 * (k2t + k3t) + k4t)
            nu = nu + sixth * (k1n + 2.0 * (k2n + k3n) + k4n)
        return theta, nu


def locked_arm_dynamics(robot: MobileManipulator, arm: np.ndarray) -> PlatformDynamics:
    """Return the platform's reduced dynamics with the arm locked, as a payload, at ``arm``."""
    from .simulation import platform_dynamics_for

    return platform_dynamics_for(robot, locked_arm=arm)
