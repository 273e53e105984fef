r"""The motors of a physical plant: a torque limit that falls with speed (a DC motor's line).

Every wheel and arm joint of the full and MuJoCo plants (and of the push and carry
worlds) is driven through a motor with a stall torque :math:`\tau_s` and a no-load speed
:math:`\omega_0`.  Between them runs the torque–speed line of a DC motor fed by a supply
of fixed voltage, capped by its current limit (the stall current):

.. math::
    \tau_{hi}(\omega) = \min\bigl(\tau_s,\ \tau_s (1 - \omega/\omega_0)\bigr), \qquad
    \tau_{lo}(\omega) = \max\bigl(-\tau_s,\ -\tau_s (1 + \omega/\omega_0)\bigr)

so a motor delivers the commanded torque clipped to :math:`[\tau_{lo}, \tau_{hi}]`, and a
free-spinning wheel (nothing to push against) tops out at :math:`\omega_0`, where its
available torque is zero.  Above :math:`\omega_0` the motor brakes.

Ratings (:func:`motor_ratings`) come from the URDF's ``<limit effort velocity>`` where the
joint has them (``effort`` the stall torque, ``velocity`` the no-load speed), otherwise
from :data:`LABMATE_WHEEL` for the driving wheels; ``wheel_torque_limit`` overrides the
wheels' stall torque.  The clipping is plain arithmetic on arrays
(:meth:`MotorRatings.limits`), so a compiled integrator can inline it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from locoman.errors import ParameterError
from locoman.model.robot import MobileManipulator

LABMATE_WHEEL = (20.0, 20.0)
"""(stall torque [N m], no-load speed [rad/s]) of a LABMATE driving wheel: assumed (the
platform's documentation gives none): 20 N m is 262 N of traction on the 76.2 mm wheel,
about μ N at μ = 0.75 with the 347 N each wheel carries; 20 rad/s is 1.52 m/s, so at
the platform's assumed top speed (1 m/s,
:data:`~locoman.model.workspace.ASSUMED_TOP_SPEED`) a third of the stall torque is left."""


@dataclass(frozen=True)
class MotorRatings:
    """Stall torques and no-load speeds of the wheel motors then the arm motors (SI units).

    ``inf`` in both is a joint without a motor limit (a description that gives none).
    """

    stall_torque: np.ndarray
    """(2 + n_arm,) [N m] (or [N] for a prismatic joint)."""
    no_load_speed: np.ndarray
    """(2 + n_arm,) [rad/s] (or [m/s])."""

    def __post_init__(self) -> None:
        tau, omega = np.asarray(self.stall_torque, float), np.asarray(self.no_load_speed, float)
        if tau.shape != omega.shape or np.any(tau <= 0.0) or np.any(omega <= 0.0):
            raise ParameterError(
                f"motor ratings must be positive and one per joint, got stall torques {tau} "
                f"and no-load speeds {omega}"
            )
        if np.any(np.isinf(tau) & np.isfinite(omega)) or np.any(np.isnan(tau + omega)):
            raise ParameterError("an unlimited stall torque needs an unlimited no-load speed")
        object.__setattr__(self, "stall_torque", tau)
        object.__setattr__(self, "no_load_speed", omega)

    @property
    def back_emf(self) -> np.ndarray:
        """Return the slope of the line, tau_s / omega_0 [N m s/rad] (0 where unlimited)."""
        finite = np.isfinite(self.no_load_speed)
        return np.where(finite, self.stall_torque / np.where(finite, self.no_load_speed, 1.0), 0)

    def limits(self, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (lowest, highest) torque each motor can deliver at ``rates``."""
        tau, line = self.stall_torque, 1.0 - rates / self.no_load_speed
        high = np.minimum(tau, tau * line)
        low = np.maximum(-tau, -tau * (2.0 - line))
        return low, high

    def line_slope(self, torques: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Return tau_s / omega_0 [N m s/rad] where ``torques`` are clipped to the line at
        ``rates``, at its sloping part or its corner (rest; the delivered torque falls as the
        joint speeds up in the torque's direction), else 0."""
        low, high = self.limits(rates)
        on_line = ((torques > high) & (rates >= 0.0)) | ((torques < low) & (rates <= 0.0))
        return np.where(on_line, self.back_emf, 0.0)

    def saturate(self, torques: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (the torques the motors deliver at ``rates``, which motors saturate)."""
        low, high = self.limits(rates)
        applied = np.minimum(np.maximum(torques, low), high)
        return applied, applied != torques

    def with_wheel_stall(self, stall: float | None) -> MotorRatings:
        """Return these ratings with the wheels' stall torque ``stall`` [N m] (None: as is)."""
        if stall is None:
            return self
        if not (math.isfinite(stall) and stall > 0.0):
            raise ParameterError(f"the wheel torque limit must be > 0 N m, got {stall!r}")
        tau = self.stall_torque.copy()
        tau[:2] = stall
        omega = self.no_load_speed.copy()
        omega[:2] = np.where(np.isfinite(omega[:2]), omega[:2], LABMATE_WHEEL[1])
        return MotorRatings(tau, omega)


def _bounded(values: np.ndarray) -> np.ndarray:
    return (values > 0.0) & (values < 1e300)


def motor_ratings(robot: MobileManipulator, wheel_torque_limit: float | None = None):
    """Return the :class:`MotorRatings` of ``robot``'s wheels then arm joints.

    A joint with both ``effort`` and ``velocity`` limits in its description takes them as
    stall torque and no-load speed; a driving wheel without them takes
    :data:`LABMATE_WHEEL`; an arm joint without them has no motor limit.
    """
    joints = [*robot.constraints.wheel_v, *robot.arm_v]
    effort = np.array(robot.model.effortLimit, dtype=float)[joints]
    speed = np.array(robot.model.velocityLimit, dtype=float)[joints]
    rated = _bounded(effort) & _bounded(speed)
    tau = np.where(rated, effort, np.inf)
    omega = np.where(rated, speed, np.inf)
    for k in range(2):
        if not rated[k]:
            tau[k], omega[k] = LABMATE_WHEEL
    return MotorRatings(tau, omega).with_wheel_stall(wheel_torque_limit)
