r"""Damp the platform's turning: the maneuverability criterion of the paper's future work.

.. math:: \ddot\phi^* = -k_\phi\,\dot\phi

Weighted against the platform task, it lets P_r lag the operator where that saves
sharp turns; the arm's redundancy (and the manipulability task) absorbs the
difference.  Off (weight 0) unless asked for.
"""

from __future__ import annotations

import numpy as np

from locoman.control.qp.state import WholeBodyState

from .task import Task, check_gain


class YawDampingTask(Task):
    r"""The platform's yaw acceleration :math:`\dot\omega` follows :math:`-k_\phi\,\omega`.

    :param state: the whole-body state (velocity index 2 is the planar root's yaw rate).
    :param damping: :math:`k_\phi` [1/s].
    :param weight: cost weight [per (rad/s^2)^2].
    :param name: task name.
    """

    def __init__(
        self,
        state: WholeBodyState,
        damping: float = 2.0,
        weight: float = 0.0,
        name: str = "yaw_damping",
    ) -> None:
        super().__init__(name, weight)
        self.damping = check_gain(name, "damping", damping)
        self._jacobian = np.zeros((1, state.nv))
        self._jacobian[0, 2] = 1.0

    def compute_jacobian(self, state: WholeBodyState) -> np.ndarray:
        """Return the selection of the root's yaw acceleration (1 x nv)."""
        return self._jacobian

    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`k_\phi\,\omega` [rad/s^2]."""
        return self.damping * state.v[2:3]
