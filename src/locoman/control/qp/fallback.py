r"""The safe command when the QP fails: brake the wheels, hold the arm against gravity.

.. math::
    \tau_{wheel} = -r\,\mathrm{diag}(S^T M S)\,\dot\theta_{wheel}, \qquad
    \tau_{arm} = (S^T g)_{arm} - r\,\mathrm{diag}(S^T M S)\,\dot\theta_{arm},

clipped to the torque limits.  Scaling the damping by each joint's own inertia
makes every joint slow down with the same rate ``r`` [1/s], light wrists as well
as the heavy base, without the chatter a fixed damping gain gives a light joint
under a zero-order hold.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.control.qp.limits.limit import check_positive

from .state import WholeBodyState


class SafeStop:
    """Braking and gravity-holding torques for a failed control step.

    :param state: the whole-body state.
    :param effort: torque limit per actuator [N m] (inf for none).
    :param rate: the deceleration rate r [1/s] (r times the period should stay well below 2).
    """

    def __init__(self, state: WholeBodyState, effort: np.ndarray, rate: float = 10.0) -> None:
        self.effort = np.asarray(effort, dtype=float)
        self.rate = check_positive("fallback", "rate", rate)

    def torques(self, state: WholeBodyState) -> np.ndarray:
        """Return the safe torques [N m] at the state's (q, v)."""
        gravity = pin.computeGeneralizedGravity(state.model, state.data, state.q)
        hold = state.St @ gravity
        hold[:2] = 0.0  # the wheels are braked, not held: on flat ground gravity does not turn them
        nu = state.v[state.actuated_v]
        damping = self.rate * np.diag(state.reduced_mass) * nu
        return np.clip(hold - damping, -self.effort, self.effort)
