r"""Joint velocity limits, expressed on the acceleration by a one-period look-ahead.

.. math:: -\dot q_{max} \le \dot q + \ddot q\,T \le \dot q_{max}
"""

from __future__ import annotations

import numpy as np

from locoman.control.qp.blocks import Bounds
from locoman.control.qp.state import WholeBodyState, as_index
from locoman.errors import ParameterError

from .limit import Limit, check_actuated, check_positive


class VelocityLimit(Limit):
    """|qdot_i + qddot_i T| <= scale * qdot_max_i for chosen joints.

    :param state: the whole-body state.
    :param indices: velocity indices (wheel or arm joints).
    :param limits: qdot_max per index [rad/s] (> 0, finite).
    :param period: the look-ahead T [s], the control period.
    :param scale: fraction of the limit the QP may use (margin for the torque hold).
    :param name: limit name.
    """

    def __init__(
        self,
        state: WholeBodyState,
        indices: np.ndarray,
        limits: np.ndarray,
        period: float,
        scale: float = 0.95,
        name: str = "velocity",
    ) -> None:
        super().__init__(name)
        self.indices = check_actuated(state, name, indices)
        limits = np.asarray(limits, dtype=float)
        if limits.shape != self.indices.shape or not np.all(np.isfinite(limits) & (limits > 0)):
            raise ParameterError(
                f"limit '{name}': needs one finite velocity limit > 0 per index, got {limits}"
            )
        self.limits = limits
        self.period = check_positive(name, "period", period)
        self.scale = check_positive(name, "scale", scale)
        self._columns = state.columns_of(self.indices)
        self._rates = as_index(self.indices)
        self._inverse_period = 1.0 / self.period
        self._reach_high = self.scale * limits / self.period
        self._reach_low = -self._reach_high

    def compute_bounds(self, state: WholeBodyState) -> Bounds:
        """Return ((-qdot_max - qdot)/T, (qdot_max - qdot)/T) on the joints' accelerations."""
        scaled = state.v[self._rates] * self._inverse_period
        return Bounds(
            "acceleration", self._columns, self._reach_low - scaled, self._reach_high - scaled
        )
