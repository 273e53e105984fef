r"""Damp the platform's turning: the maneuverability criterion of the paper's future work.

.. math:: \ddot\phi^* = -k_\phi\,(\dot\phi - \omega_d) + k_h\,(\phi_d - \phi)

Weighted against the platform task, it lets P_r lag the operator where that saves
sharp turns; the arm's redundancy (and the manipulability task) absorbs the
difference.  Off (weight 0) unless asked for.  Without a heading (the default) it
only damps, :math:`\omega_d = 0, k_h = 0`; given one (:meth:`YawDampingTask.set_heading`),
the platform turns with the operator's path, which a robot whose P_r lies near its
wheel axle needs: its arm alone moves the hand across the platform's heading, so
without turning the arm would run into its limits on any bend.
"""

from __future__ import annotations

import math

import numpy as np

from locoman.control.qp.state import WholeBodyState

from .task import Task, check_gain


class YawDampingTask(Task):
    r"""The platform's yaw acceleration :math:`\dot\omega` follows
    :math:`-k_\phi(\omega - \omega_d) + k_h\,(\phi_d - \phi)` (without a heading,
    :math:`-k_\phi\omega`).

    :param state: the whole-body state (velocity index 2 is the planar root's yaw rate).
    :param damping: :math:`k_\phi` [1/s].
    :param weight: cost weight [per (rad/s^2)^2].
    :param name: task name.
    :param heading_gain: :math:`k_h` [1/s^2], used while a heading is set.
    """

    def __init__(
        self,
        state: WholeBodyState,
        damping: float = 2.0,
        weight: float = 0.0,
        name: str = "yaw_damping",
        heading_gain: float = 1.0,
    ) -> None:
        super().__init__(name, weight)
        self.damping = check_gain(name, "damping", damping)
        self.heading_gain = check_gain(name, "heading_gain", heading_gain)
        self._jacobian = np.zeros((1, state.nv))
        self._jacobian[0, 2] = 1.0
        self._root_q = state.model.joints[1].idx_q
        self.heading: tuple[float, float] | None = None
        """(phi_d [rad], omega_d [rad/s]) or None: damping only."""

    def set_heading(self, heading: float | None, rate: float = 0.0) -> None:
        """Turn with the heading ``heading`` [rad] turning at ``rate`` [rad/s]; None: damp only."""
        self.heading = None if heading is None else (float(heading), float(rate))

    def target_acceleration(self, q: np.ndarray) -> float:
        r"""Return :math:`k_\phi\omega_d + k_h\,(\phi_d - \phi)` [rad/s^2] at ``q`` (0 without a
        heading); the heading error wrapped to (-pi, pi]."""
        if self.heading is None:
            return 0.0
        heading, rate = self.heading
        i = self._root_q
        phi = math.atan2(q[i + 3], q[i + 2])
        error = math.remainder(heading - phi, 2.0 * math.pi)
        return self.damping * rate + self.heading_gain * error

    def compute_jacobian(self, state: WholeBodyState) -> np.ndarray:
        """Return the selection of the root's yaw acceleration (1 x nv)."""
        return self._jacobian

    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`k_\phi\,\omega - k_\phi\omega_d - k_h(\phi_d - \phi)` [rad/s^2]."""
        return self.damping * state.v[2:3] - self.target_acceleration(state.q)
