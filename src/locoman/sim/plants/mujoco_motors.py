r"""The motors of a robot in MuJoCo: the commanded torque within the line, the line beyond.

Each motor (:class:`~locoman.sim.plants.motors.MotorRatings`) is set once a control period
in one of two modes:

* **torque**: MuJoCo applies the commanded torque for the period (gain 1, no bias), the
  current-controlled drive of a motor well inside its limits;
* **voltage**: the drive applies the voltage that gives the commanded torque at the
  period's expected mean speed ω̄ (the starting speed ω_k moved on by half the last
  period's change), clipped to the supply, and MuJoCo computes the torque every physics
  step from the joint's own speed ω,

  .. math:: \tau = \tau_s u - (\tau_s/\omega_0)\,\omega, \quad
            u = \mathrm{clip}\bigl((\tau_c + (\tau_s/\omega_0)\,\bar\omega)/\tau_s,
            -1, 1\bigr), \quad |\tau| \le \tau_s,

  an affine velocity bias that the ``implicitfast`` integrator treats implicitly.

An arm motor is in voltage mode when its command lies beyond the line at ω_k.  A wheel
motor is in voltage mode also when it has lost its grip (it slips faster than
:data:`GRIP_SLIP` at the period's start, or its grip is not known) and, free (its own
inertia only), could reach the line within the period under the command: with the line
applied once a period from ω_k, such a wheel (2.9e-3 kg m², 20 N m) would overshoot by
τ_s T / I = 69 rad/s and oscillate; in voltage mode it settles at ω_0 and never passes
it.  A gripping wheel has the platform's inertia behind it and stays in torque mode: the
implicit bias of voltage mode acts on the wheel's own inertia in MuJoCo's velocity update,
h τ_s/ω_0 = 1e-3 kg m² at a 1 ms physics step, twenty times Stretch's 5.1e-5 kg m² wheel,
so the floor's friction, solved for the true inertia, no longer held it: it slipped at
0.4 m/s at μ = 1.  Within a voltage-mode period the torque differs from the command by
(τ_s/ω_0)(ω̄ − ω): on the floor, with the platform's inertia behind the wheel, a few per
cent of it, about zero on average over the period; a wheel in the air spins up only to
about τ_c ω_0 / τ_s.
"""

from __future__ import annotations

import mujoco
import numpy as np

from locoman.sim.plants.motors import MotorRatings

GRIP_SLIP = 0.02
"""[m/s] A wheel slipping slower than this at its floor contact grips."""


class MujocoMotors:
    """The motor actuators ``actuators`` of ``model`` on the dofs ``dofs``, rated ``ratings``.

    :param model: the compiled model (its motor actuators' gains and biases are set here).
    :param actuators: (n,) actuator ids, in the order of the torques.
    :param dofs: (n,) the dofs they drive, same order.
    :param ratings: one rating per actuator.
    :param free_inverse_inertia: (n,) [1/(kg m^2)] how fast each joint accelerates per unit
        torque with nothing behind it (a slipping wheel); 0: do not predict (arm joints).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        actuators: np.ndarray,
        dofs: np.ndarray,
        ratings: MotorRatings,
        free_inverse_inertia: np.ndarray,
        period: float,
    ) -> None:
        self.model, self.ids, self.dofs, self.ratings = model, actuators, dofs, ratings
        self._swing = period * np.asarray(free_inverse_inertia, dtype=float)
        self._slope = ratings.back_emf
        self._stall = np.where(np.isfinite(ratings.stall_torque), ratings.stall_torque, 0.0)
        limited = np.isfinite(ratings.stall_torque)
        model.actuator_biastype[actuators] = mujoco.mjtBias.mjBIAS_AFFINE
        model.actuator_forcelimited[actuators] = limited
        model.actuator_forcerange[actuators] = np.column_stack((-self._stall, self._stall))
        model.actuator_ctrllimited[actuators] = 0
        self.enabled = np.ones(len(actuators), dtype=bool)
        self.reset()

    def reset(self) -> None:
        """Forget the last period's speeds (the robot is put at rest)."""
        self._last = None

    def apply(
        self, data: mujoco.MjData, torques: np.ndarray, gripping: np.ndarray | None = None
    ) -> np.ndarray:
        """Set the motors for the next control period; return which of them saturate.

        Motors that are not :attr:`enabled` (a bolted-down platform's wheels) get nothing;
        ``gripping`` (one flag per motor; None: none known to grip) marks the wheels that
        grip the floor, whose free spin-up is not predicted.
        """
        m, ids = self.model, self.ids
        torques = np.where(self.enabled, torques, 0.0)
        rates = data.qvel[self.dofs]
        _, saturated = self.ratings.saturate(torques, rates)
        swing = self._swing if gripping is None else np.where(gripping, 0.0, self._swing)
        _, reach = self.ratings.saturate(torques, rates + swing * torques)
        voltage = (saturated | reach) & (self._stall > 0.0)
        gain = np.where(voltage, self._stall, 1.0)
        m.actuator_gainprm[ids, 0] = np.where(self.enabled, gain, 0.0)
        m.actuator_biasprm[ids, 2] = np.where(voltage & self.enabled, -self._slope, 0.0)
        change = 0.0 if self._last is None else rates - self._last
        self._last = rates.copy()
        middle = rates + 0.5 * change  # the period's mean speed if it changes as the last did
        data.ctrl[ids] = np.where(voltage, self._supply(torques, middle), torques)
        return saturated & self.enabled

    def _supply(self, torques, rates) -> np.ndarray:
        stall = np.where(self._stall > 0.0, self._stall, 1.0)
        return np.clip((torques + self._slope * rates) / stall, -1.0, 1.0)


def wheel_inverse_inertia(model: mujoco.MjModel, dofs: np.ndarray) -> np.ndarray:
    """Return (len(dofs),) [1/(kg m^2)]: the first two dofs' (the wheels') own inverse
    inertia, (M^-1)_ii at the model's reference pose, then zeros (the arm's)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    out = np.zeros(len(dofs))
    for k, dof in enumerate(dofs[:2]):
        unit, column = np.zeros((1, model.nv)), np.zeros((1, model.nv))
        unit[0, dof] = 1.0
        mujoco.mj_solveM(model, data, column, unit)
        out[k] = column[0, dof]
    return out


def wheels_grip(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    wheel_geoms: np.ndarray,
    radius: np.ndarray,
    slip: np.ndarray,
    torques: np.ndarray,
) -> np.ndarray:
    """Return (2,) True for the wheels that grip the floor now: each slips (``slip``, (2, 2)
    [m/s]) slower than GRIP_SLIP and its commanded traction |tau| / r lies within the
    friction mu N of its contact (a wheel MuJoCo has not loaded does not grip)."""
    capacity, force = np.zeros(2), np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        for k, geom in enumerate(wheel_geoms[:2]):
            if geom in (contact.geom1, contact.geom2):
                mujoco.mj_contactForce(model, data, i, force)
                capacity[k] += contact.friction[0] * max(force[0], 0.0)
    slow = np.abs(slip).max(axis=1) <= GRIP_SLIP
    return slow & (np.abs(torques[:2]) <= radius[:2] * capacity)
