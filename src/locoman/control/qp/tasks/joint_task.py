r"""The base of tasks on joint accelerations: :math:`J` selects some wheel or arm joints.

For such a task :math:`J\dot v = \dot\nu_I` (the joints' entries of
:math:`\dot\nu`), so its cost adds :math:`w` to the diagonal of the reduced
Hessian and :math:`w e` to its linear term: :func:`locoman.control.qp.problem.build_qp`
does that directly instead of multiplying a selection matrix by ``S``.
"""

from __future__ import annotations

import numpy as np

from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError

from .task import Task


class JointTask(Task):
    """A task whose Jacobian selects the joints with velocity indices ``indices``.

    :param name: task name.
    :param state: the whole-body state.
    :param indices: velocity indices of wheel or arm joints.
    :param weight: cost weight.
    """

    def __init__(
        self, name: str, state: WholeBodyState, indices: np.ndarray, weight: float
    ) -> None:
        super().__init__(name, weight)
        self.indices = np.asarray(indices, dtype=int)
        if len(self.indices) == 0 or np.any(state.x_index[self.indices] < 0):
            raise ParameterError(
                f"task '{name}': joint tasks act on wheel or arm joints, got velocity indices "
                f"{self.indices.tolist()}"
            )
        self.columns = state.columns_of(self.indices)
        """The task's entries of nu_dot (a slice when contiguous)."""
        n = len(self.indices)
        self._jacobian = np.zeros((n, state.nv))
        self._jacobian[np.arange(n), self.indices] = 1.0

    def compute_jacobian(self, state: WholeBodyState) -> np.ndarray:
        """Return the selection of the joints' accelerations (rows x nv)."""
        return self._jacobian
