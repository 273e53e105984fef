"""Actuator torque limits: |tau_j| <= tau_max_j for the wheels and every arm joint."""

from __future__ import annotations

import numpy as np

from locoman.control.qp.blocks import Bounds
from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError

from .limit import Limit


class TorqueLimit(Limit):
    """|tau| <= effort, one entry per actuator (right wheel, left wheel, arm joints).

    Infinite entries (the generated platform declares no wheel effort) are dropped.
    In the reduced formulation these rows read |S^T M S nu_dot + S^T h| <= effort.

    :param state: the whole-body state.
    :param effort: the limit per actuator [N m] (> 0, inf for none).
    :param name: limit name.
    """

    def __init__(self, state: WholeBodyState, effort: np.ndarray, name: str = "torque") -> None:
        super().__init__(name)
        effort = np.asarray(effort, dtype=float)
        if effort.shape != (state.nx,) or np.any(np.isnan(effort)) or np.any(effort <= 0.0):
            raise ParameterError(
                f"limit '{name}': effort needs {state.nx} values > 0 (inf for none), one per "
                f"actuator, got {effort}"
            )
        self.effort = effort
        finite = np.flatnonzero(np.isfinite(effort))
        columns = state.columns_of(state.actuated_v[finite])
        self._bounds = Bounds("torque", columns, -effort[finite], effort[finite])

    def compute_bounds(self, state: WholeBodyState) -> Bounds:
        """Return the constant bounds -effort <= tau <= effort on the limited actuators."""
        return self._bounds
