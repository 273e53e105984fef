"""Hold joints: their accelerations are zero (an equality, e.g. to lock the arm)."""

from __future__ import annotations

import numpy as np

from locoman.control.qp.blocks import Bounds
from locoman.control.qp.state import WholeBodyState

from .limit import Limit, check_actuated


class JointHold(Limit):
    """qddot_i = 0 for chosen wheel or arm joints: with qdot_i = 0 they stay put.

    The consistency tests hold the arm this way, so that the QP with only the
    platform task solves the same problem as the paper's law on the
    platform + locked-arm model.

    :param state: the whole-body state.
    :param indices: velocity indices of the held joints.
    :param name: limit name.
    """

    def __init__(self, state: WholeBodyState, indices: np.ndarray, name: str = "hold") -> None:
        super().__init__(name)
        self.indices = check_actuated(state, name, indices)
        zero = np.zeros(len(self.indices))
        self._bounds = Bounds(
            "acceleration", state.columns_of(self.indices), zero, zero, equality=True
        )

    def compute_bounds(self, state: WholeBodyState) -> Bounds:
        """Return the equality bounds 0 <= qddot_i <= 0."""
        return self._bounds
