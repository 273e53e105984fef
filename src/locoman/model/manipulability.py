r"""Yoshikawa's manipulability of the arm on a mobile base, and its gradient.

.. math:: w(\theta) = \sqrt{\det(J J^T)} \quad \text{(eq. (43))}

with ``J`` the arm's columns of the guided frame's Jacobian (the platform's
columns excluded, as the paper measures the manipulator alone).  The task rows
are chosen by ``task``: ``"planar"`` (x, y: the paper's 2-link arm, eq. (45)),
``"translational"`` (x, y, z) or ``"full"`` (6 rows).  When the task has more
rows than the arm has joints, ``w`` is the product of the singular values,
i.e. :math:`\sqrt{\det(J^T J)}`; both agree with eq. (44) for a square ``J``.

The gradient uses Pinocchio's kinematic Hessian,
:math:`\partial w / \partial \theta_k = w\, \mathrm{tr}(J^+ \partial_k J)`, written
through the SVD of ``J`` so that it stays finite at singular configurations.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from locoman.errors import ParameterError

Task = Literal["planar", "translational", "full"]
TASK_ROWS: dict[str, tuple[int, ...]] = {
    "planar": (0, 1),
    "translational": (0, 1, 2),
    "full": (0, 1, 2, 3, 4, 5),
}


def task_rows(task: str) -> np.ndarray:
    """Return the Jacobian rows (of a 6-row LOCAL_WORLD_ALIGNED Jacobian) used by ``task``."""
    if task not in TASK_ROWS:
        raise ParameterError(
            f"unknown manipulability task '{task}'; choose one of {sorted(TASK_ROWS)}"
        )
    return np.array(TASK_ROWS[task])


def manipulability_of_jacobian(jacobian: np.ndarray) -> float:
    """Return w = product of the singular values of ``jacobian`` (eqs. (43)-(44))."""
    rows, cols = jacobian.shape
    if rows == cols:
        return abs(float(np.linalg.det(jacobian)))  # eq. (44)
    return float(np.prod(np.linalg.svd(jacobian, compute_uv=False)))


def manipulability_gradient_of_jacobian(
    jacobian: np.ndarray, jacobian_derivatives: np.ndarray
) -> tuple[float, np.ndarray]:
    r"""Return (w, dw/dtheta) from J (m x n) and dJ/dtheta_k stacked as (m, n, n_theta).

    Uses :math:`\partial_k w = \sum_i (\prod_{j \ne i} \sigma_j)\, u_i^T (\partial_k J) v_i`
    over the min(m, n) singular triplets, which equals :math:`w\,\mathrm{tr}(J^+\partial_k J)`
    where ``J`` has full rank and stays finite where it does not.
    """
    u, sigma, vt = np.linalg.svd(jacobian, full_matrices=False)
    w = float(np.prod(sigma))
    k = len(sigma)
    others = np.array([np.prod(np.delete(sigma, i)) for i in range(k)])
    # u_i^T dJ_k v_i for all i, k
    projected = np.einsum("mi,mnk,in->ik", u, jacobian_derivatives, vt)
    return w, others @ projected


class Manipulability:
    """Manipulability of a frame with respect to a subset of joints of a Pinocchio model.

    :param model: the model (platform + arm, or the arm alone).
    :param frame: name or id of the frame whose velocity defines the task.
    :param joint_velocity_indices: velocity indices of the joints that count (the arm's).
    :param task: ``"planar"``, ``"translational"`` or ``"full"``.
    """

    def __init__(
        self,
        model: pin.Model,
        frame: str | int,
        joint_velocity_indices: np.ndarray,
        task: Task = "translational",
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.frame_id = frame if isinstance(frame, int) else model.getFrameId(frame)
        self.columns = np.asarray(joint_velocity_indices, dtype=int)
        self.rows = task_rows(task)
        self.task = task
        if len(self.columns) == 0:
            raise ParameterError("manipulability needs at least one joint")
        self._block = np.ix_(self.rows, self.columns)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Return the task Jacobian J (rows x arm joints) at ``q``, LOCAL_WORLD_ALIGNED."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        full = pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        return full[self._block]

    def value(self, q: np.ndarray) -> float:
        """Return w(q) = sqrt(det(J J^T)) (eq. (43))."""
        return manipulability_of_jacobian(self.jacobian(q))

    def jacobian_derivatives(self, q: np.ndarray) -> np.ndarray:
        """Return dJ/dtheta_k for the arm joints k as an array (rows, arm, arm)."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.computeJointKinematicHessians(model, data, q)
        raw = np.asarray(
            pin.getFrameKinematicHessian(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        )
        # The binding hands the (6, nv, nv) Eigen tensor over in column-major order;
        # hessian[:, i, k] = d(J[:, i]) / d(q_k) after this reshape (tests check it against
        # finite differences).
        hessian = raw.reshape(-1, order="C").reshape((6, model.nv, model.nv), order="F")
        return hessian[np.ix_(self.rows, self.columns, self.columns)]

    def value_and_gradient(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """Return (w, dw/dtheta) at ``q``, the gradient over the arm joints."""
        jac = self.jacobian(q)
        return manipulability_gradient_of_jacobian(jac, self.jacobian_derivatives(q))
