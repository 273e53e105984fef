r"""The platform's reference point P_r follows the paper law's commanded acceleration."""

from __future__ import annotations

import numpy as np

from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError

from .point_task import PointTask


class ReferencePointTask(PointTask):
    r"""P_r's world (x, y) acceleration equals the outer-loop command: :math:`\ddot y = v`.

    With :math:`J_h` the Jacobian of P_r (eq. (33)) and :math:`v` from
    :class:`~locoman.control.platform_law.LinearizingLaw` (``LawOutput.outer``, eqs.
    (41)-(42)), the error is :math:`e = \dot J_h \dot q - v`.  Alone, with the
    arm held, the QP's solution is the law's :math:`u = \Phi^{-1}(v - \dot\Phi\nu)`
    (eq. (40)): two rows, two wheel accelerations.

    :param state: the whole-body state (its P_r frame is used).
    :param weight: cost weight.
    :param name: task name.
    """

    def __init__(self, state: WholeBodyState, weight: float = 1.0, name: str = "platform") -> None:
        super().__init__(name, state.reference_frame_id, (0, 1), weight)
        self.outer = np.zeros(2)

    def set_target(self, outer: np.ndarray) -> None:
        """Set v, the commanded acceleration of P_r [m/s^2] (the law's ``outer``)."""
        outer = np.asarray(outer, dtype=float)
        if outer.shape != (2,) or not np.all(np.isfinite(outer)):
            raise ParameterError(
                f"task '{self.name}': the P_r acceleration must be 2 finite numbers, got {outer}"
            )
        self.outer = outer

    def target_acceleration(self, state: WholeBodyState) -> np.ndarray:
        """Return v [m/s^2]."""
        return self.outer
