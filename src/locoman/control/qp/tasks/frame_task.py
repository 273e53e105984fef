r"""The end effector follows the operator's path: a PD law on a frame origin's position."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from locoman.control.platform_law import Gains
from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError

from .point_task import PointTask


class FrameTask(PointTask):
    r"""A frame origin tracks :math:`p_d(t)` with the acceleration

    .. math:: a^* = \ddot p_d + K_d(\dot p_d - \dot p) + K_p(p_d - p),

    :math:`K_p = \omega_n^2`, :math:`K_d = 2\zeta\omega_n` on every axis.

    :param frame_id: the tracked frame (the end effector).
    :param gains: natural frequency and damping of the error dynamics.
    :param axes: world axes tracked (default: 3D position).
    :param weight: cost weight.
    :param name: task name.
    """

    def __init__(
        self,
        frame_id: int,
        gains: Gains,
        axes: Sequence[int] = (0, 1, 2),
        weight: float = 1.0,
        name: str = "end_effector",
    ) -> None:
        super().__init__(name, frame_id, axes, weight)
        self.gains = gains
        self.position: np.ndarray | None = None
        self.velocity: np.ndarray | None = None
        self.acceleration: np.ndarray | None = None
        self._feedforward: np.ndarray | None = None

    def set_target(
        self, position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> None:
        """Set p_d [m], dp_d/dt [m/s], d2p_d/dt2 [m/s^2], each 3D (world)."""
        values = [np.asarray(x, dtype=float) for x in (position, velocity, acceleration)]
        for x in values:
            if x.shape != (3,) or not np.all(np.isfinite(x)):
                raise ParameterError(
                    f"task '{self.name}': targets must be 3 finite numbers, got {x}"
                )
        self.position, self.velocity, self.acceleration = (x[self._rows] for x in values)
        g = self.gains
        position, velocity, acceleration = values  # the part of a* fixed by the target, 3D
        self._feedforward = acceleration + g.kd * velocity + g.kp * position

    def _require_target(self) -> None:
        if self._feedforward is None:
            raise ParameterError(f"task '{self.name}' has no target: call set_target first")

    def position_error(self, state: WholeBodyState) -> np.ndarray:
        """Return p_d - p on ``axes`` [m]."""
        self._require_target()
        return self.position - state.frame_position(self.frame_id)[self._rows]

    def target_acceleration(self, state: WholeBodyState) -> np.ndarray:
        """Return the PD acceleration a* [m/s^2] (the feed-forward part is set with the target)."""
        self._require_target()
        g = self.gains
        rate = state.frame_velocity(self.frame_id)[self._rows]
        position = state.frame_position(self.frame_id)[self._rows]
        return self._feedforward[self._rows] - g.kd * rate - g.kp * position

    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`\dot J v - a^*` on ``axes`` [m/s^2], in one pass over the terms."""
        if self._feedforward is None:
            self._require_target()
        g, frame = self.gains, self.frame_id
        error = state.frame_velocity(frame) * g.kd
        error += state.frame_drift(frame)
        error += g.kp * state.frame_position(frame)
        error -= self._feedforward
        return error if self._all_axes else error[self._rows]
