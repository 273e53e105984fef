r"""Posture regularization: the arm's joints drift back to a nominal configuration."""

from __future__ import annotations

import numpy as np

from locoman.control.platform_law import Gains
from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError

from .joint_task import JointTask


class PostureTask(JointTask):
    r"""The arm's accelerations follow :math:`K_p(q^* - q) - K_d\dot q` (joint space).

    Low-weight, it fixes what the other tasks leave free (the arm's self-motion,
    a wrist that moves no task point) and keeps the QP's Hessian positive definite.

    :param state: the whole-body state.
    :param target: the nominal arm configuration [rad], one value per arm joint.
    :param gains: natural frequency and damping of the joint error dynamics.
    :param weight: cost weight.
    :param name: task name.
    """

    def __init__(
        self,
        state: WholeBodyState,
        target: np.ndarray,
        gains: Gains,
        weight: float = 1e-3,
        name: str = "posture",
    ) -> None:
        super().__init__(name, state, state.arm_v, weight)
        target = np.asarray(target, dtype=float)
        n = len(state.arm_v)
        if target.shape != (n,) or not np.all(np.isfinite(target)):
            raise ParameterError(
                f"task '{name}': the posture target needs {n} finite arm joint values, got "
                f"{target.shape}"
            )
        self.target = target
        self.gains = gains

    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`K_d\dot q - K_p(q^* - q)` [rad/s^2]."""
        g = self.gains
        return g.kd * state.v[self.indices] - g.kp * (self.target - state.arm_positions())
