r"""The arm's mechanical joint stops on the full plant: a stiff, damped, one-sided spring.

MuJoCo holds a joint at its limit by a soft constraint; a pulled arm on the full plant had
no stop at all, so the two plants ran different arms once a joint reached a limit.  Beyond
a limit by :math:`\delta_i` (m or rad) the stop applies

.. math::
    \tau_i = -m_i\,\bigl(\omega_s^2\,\delta_i + 2\zeta_s\omega_s\,\dot q_i\bigr),
    \qquad m_i = 1/(A^{-1})_{ii}, \quad A = S^T M S

(pushing only out of the stop), with :math:`m_i` the joint's inertia with the platform and
the other joints free, so that every stop decelerates its joint alike.  :math:`\omega_s`
gives the static penetration of MuJoCo's default joint limit (``solref`` = (0.02, 1),
``solimp`` d = 0.9 at the limit, d_max = 0.95): MuJoCo's limit satisfies
:math:`\ddot r + d b\dot r + d k r = (1 - d) a_0` with :math:`k = d/(d_{max}^2 t_c^2)`, so a
steady push :math:`a_0` sinks it by :math:`(1 - d) a_0 / (d k)`, which a spring of
:math:`\omega_s^2 = d k / (1 - d)` matches: :math:`\omega_s` = 150 rad/s.  Critically damped,
its eigenvalue (-150 1/s, double) times the full plant's 5 ms RK4 step is 0.75, well inside
RK4's stability bound (2.8).  A stop the free mode's walls keep a joint away from is never
touched: the runs of ``docs/robots.md`` pass no limit.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from locoman.model.robot import MobileManipulator

_D, _D_MAX, _TIMECONST = 0.9, 0.95, 0.02
"""MuJoCo's default joint-limit impedance at the limit, its maximum and its time constant."""
STOP_FREQUENCY = math.sqrt(_D * _D / (_D_MAX**2 * _TIMECONST**2) / (1.0 - _D))
"""omega_s [rad/s]: the stop's static stiffness per unit of joint inertia (about 150)."""
STOP_DAMPING_RATIO = 1.0
"""zeta_s: critically damped, as MuJoCo's default ``solref`` damping ratio."""


class JointStops:
    """The arm joints' stops as a generalized force on the plant's (theta, nu).

    :param robot: the robot (its arm joints, limits, coordinates, constraint basis).
    :param model: the plant's Pinocchio model (its masses).
    """

    def __init__(self, robot: MobileManipulator, model: pin.Model) -> None:
        self.robot, self.model = robot, model
        self.data = model.createData()
        self.lower, self.upper = robot.arm_limits()
        self.S = robot.constraints.null_space_basis(None)

    def __call__(self, theta: np.ndarray, nu: np.ndarray) -> np.ndarray | None:
        """Return the stops' generalized force [N m] at (theta, nu), or None if no arm joint
        is beyond a limit."""
        arm = theta[self.robot.arm_v]
        depth = np.maximum(arm - self.upper, 0.0) + np.minimum(arm - self.lower, 0.0)
        if not depth.any():
            return None
        q = self.robot.coordinates.to_configuration(theta)
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        inertia = 1.0 / np.diag(np.linalg.inv(self.S.T @ mass @ self.S))[2:]
        w, zeta = STOP_FREQUENCY, STOP_DAMPING_RATIO
        push = -inertia * (w * w * depth + 2.0 * zeta * w * nu[2:])
        push = np.where(depth > 0.0, np.minimum(push, 0.0), np.maximum(push, 0.0))
        out = np.zeros_like(nu)
        out[2:] = np.where(depth != 0.0, push, 0.0)
        return out
