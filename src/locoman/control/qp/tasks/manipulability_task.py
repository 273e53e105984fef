r"""Climb the manipulability gradient with the arm's redundancy (the paper's future work).

.. math:: \ddot\theta^* = k_w\,\nabla_\theta\!\left(\frac{w}{w_{max}}\right) - k_d\,\dot\theta

on the joints that define :math:`w` (eq. (43)): a damped gradient flow, at the
acceleration level.  With :math:`G = JJ^T` and :math:`w = \sqrt{\det G}`,

.. math:: \frac{\partial w}{\partial\theta_k}
          = w\,\langle G^{-1}J,\; \partial_k J\rangle_F
          = \frac{w}{\det G}\,\langle \mathrm{adj}(G)\,J,\; \partial_k J\rangle_F ,

with :math:`\partial_k J` from Pinocchio's kinematic Hessian of the guided
frame.  Near a singular :math:`G` the SVD form of
:func:`locoman.model.manipulability.manipulability_gradient_of_jacobian` is used.
"""

from __future__ import annotations

import math

import numpy as np

from locoman.control.qp.state import WholeBodyState, as_index
from locoman.errors import ParameterError
from locoman.model.manipulability import Manipulability, manipulability_gradient_of_jacobian

from .joint_task import JointTask
from .task import check_gain

_SINGULAR = 1e-10  # det(J J^T) below this (relative to |J|^(2m)): use the SVD form


def _adjugate(gram: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Return (adj G, det G, (tr G / m)^m) for a small symmetric G: closed form up to 3 x 3.

    G^-1 = adj G / det G; the last value is the scale det G is compared with.
    """
    m = gram.shape[0]
    if m == 3:
        (a, b, c), (_, e, f), (_, _, i) = gram.tolist()
        c00, c01, c02 = e * i - f * f, c * f - b * i, b * f - c * e
        c12 = b * c - a * f
        adj = [c00, c01, c02, c01, a * i - c * c, c12, c02, c12, a * e - b * b]
        return np.array(adj).reshape(3, 3), a * c00 + b * c01 + c * c02, ((a + e + i) / 3.0) ** 3
    if m == 2:
        (a, b), (_, d) = gram.tolist()
        return np.array(((d, -b), (-b, a))), a * d - b * b, ((a + d) / 2.0) ** 2
    det = float(np.linalg.det(gram))
    adj = det * np.linalg.inv(gram) if det != 0.0 else np.zeros_like(gram)
    return adj, det, (float(np.trace(gram)) / m) ** m


class ManipulabilityTask(JointTask):
    """Accelerate the arm along the gradient of w / w_max, with joint damping.

    :param state: the whole-body state.
    :param manipulability: which frame, task rows and joints define w (the robot's
        ``reference_manipulability``).
    :param w_max: the manipulability at the preferred configuration (> 0).
    :param gain: k_w [rad/s^2 per unit gradient of w / w_max].
    :param damping: k_d [1/s].
    :param weight: cost weight.
    :param name: task name.
    """

    def __init__(
        self,
        state: WholeBodyState,
        manipulability: Manipulability,
        w_max: float,
        gain: float = 50.0,
        damping: float = 10.0,
        weight: float = 1.0,
        name: str = "manipulability",
    ) -> None:
        super().__init__(name, state, manipulability.columns, weight)
        if not (np.isfinite(w_max) and w_max > 0.0):
            raise ParameterError(f"task '{name}': w_max must be > 0, got {w_max!r}")
        self.gain = check_gain(name, "gain", gain)
        self.damping = check_gain(name, "damping", damping)
        self.w_max = float(w_max)
        self.frame_id = manipulability.frame_id
        self.rows = manipulability.rows
        rows, cols, nv = self.rows, self.indices, state.nv
        # flat index of dJ[row, column] / dq_k in Pinocchio's buffer, shape (rows * cols, cols)
        self._hessian_index = (
            rows[:, None, None] + 6 * cols[None, :, None] + 6 * nv * cols[None, None, :]
        ).reshape(len(rows) * len(cols), len(cols))
        self._jacobian_index = _block(rows, cols)
        self._rates = as_index(self.indices)

    def value_and_gradient(self, state: WholeBodyState) -> tuple[float, np.ndarray]:
        """Return (w, dw/dtheta) over the task's joints at the state's configuration."""
        w, factor, direction = self._gradient_parts(state)
        return w, factor * direction

    def _gradient_parts(self, state: WholeBodyState) -> tuple[float, float, np.ndarray]:
        """Return (w, s, g) with dw/dtheta = s g (s = w / det G on the closed-form path)."""
        jac = state.frame_jacobian(self.frame_id)[self._jacobian_index]
        derivatives = state.frame_hessian_buffer(self.frame_id)[self._hessian_index]
        adjugate, det, scale = _adjugate(jac.dot(jac.T))
        if not det > _SINGULAR * scale:
            tensor = derivatives.reshape(len(self.rows), len(self.indices), len(self.indices))
            w, gradient = manipulability_gradient_of_jacobian(jac, tensor)
            return w, 1.0, gradient
        w = math.sqrt(det)
        return w, w / det, adjugate.dot(jac).reshape(-1).dot(derivatives)

    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return :math:`k_d\dot\theta - k_w\nabla(w/w_{max})` [rad/s^2]."""
        _, factor, direction = self._gradient_parts(state)
        direction *= -self.gain * factor / self.w_max
        direction += self.damping * state.v[self._rates]
        return direction


def _block(rows: np.ndarray, cols: np.ndarray) -> tuple:
    """Return the index of the block (rows, cols): two slices if both are contiguous."""
    index = (as_index(rows), as_index(cols))
    return index if all(isinstance(i, slice) for i in index) else np.ix_(rows, cols)
