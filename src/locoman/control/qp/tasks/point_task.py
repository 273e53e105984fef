r"""The acceleration of a point fixed on a body, over chosen world axes."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError

from .task import Task


class PointTask(Task):
    r"""Base of tasks on a frame origin's acceleration :math:`\ddot p = J\dot v + \dot J v`.

    Subclasses say what :math:`\ddot p` should be (:meth:`target_acceleration`);
    the error is :math:`e = \dot J v - a^*` on the chosen world axes.

    :param name: task name.
    :param frame_id: the frame of :class:`~locoman.control.qp.state.WholeBodyState`'s model.
    :param axes: world axes (0 = x, 1 = y, 2 = z) the task constrains.
    :param weight: cost weight.
    """

    def __init__(self, name: str, frame_id: int, axes: Sequence[int], weight: float) -> None:
        super().__init__(name, weight)
        axes = tuple(int(a) for a in axes)
        if not axes or any(a not in (0, 1, 2) for a in axes) or len(set(axes)) != len(axes):
            raise ParameterError(
                f"task '{name}': axes must be distinct values among 0 (x), 1 (y), 2 (z), got {axes}"
            )
        self.frame_id = int(frame_id)
        self.axes = np.array(axes)
        contiguous = axes == tuple(range(axes[0], axes[0] + len(axes)))
        self._rows = slice(axes[0], axes[0] + len(axes)) if contiguous else self.axes
        self._all_axes = axes == (0, 1, 2)

    def target_acceleration(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`a^*` on ``axes`` [m/s^2]."""
        raise NotImplementedError

    def compute_jacobian(self, state: WholeBodyState) -> np.ndarray:
        """Return the frame's linear Jacobian rows on ``axes`` (LOCAL_WORLD_ALIGNED)."""
        return state.frame_jacobian(self.frame_id)[self._rows]

    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`\dot J v - a^*` on ``axes`` [m/s^2]."""
        return state.frame_drift(self.frame_id)[self._rows] - self.target_acceleration(state)
