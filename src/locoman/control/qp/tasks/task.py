r"""The base of every acceleration task: a named, weighted least-squares term.

A task with Jacobian :math:`J` (rows x nv) and error :math:`e` asks for

.. math:: J\dot v + e = 0,

and contributes :math:`\tfrac{w}{2}\,\|J\dot v + e\|^2` to the QP's cost, as in
Pink and mink, but at the acceleration level: for a task-space target
acceleration :math:`a^*`, :math:`e = \dot J v - a^*`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from locoman.control.qp.blocks import Objective
from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError


def check_weight(name: str, weight: float) -> float:
    """Return ``weight`` as a float; raise ParameterError unless it is finite and >= 0."""
    if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0.0):
        raise ParameterError(
            f"weight of task '{name}' must be a finite number >= 0 (0 switches the task off), "
            f"got {weight!r}"
        )
    return float(weight)


def check_gain(owner: str, name: str, value: float) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is finite and >= 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
        raise ParameterError(f"{owner}: gain {name} must be a finite number >= 0, got {value!r}")
    return float(value)


class Task(ABC):
    """A weighted acceleration task; ``name`` identifies it for :meth:`set_weight`.

    :param name: the task's name, unique within a controller.
    :param weight: the cost weight w >= 0; 0 switches the task off.
    """

    def __init__(self, name: str, weight: float) -> None:
        self.name = name
        self.weight = check_weight(name, weight)

    def set_weight(self, weight: float) -> None:
        """Set the cost weight (validated: finite, >= 0)."""
        self.weight = check_weight(self.name, weight)

    @abstractmethod
    def compute_jacobian(self, state: WholeBodyState) -> np.ndarray:
        r"""Return J (rows x nv), the task's Jacobian on :math:`\dot v`."""

    @abstractmethod
    def compute_error(self, state: WholeBodyState) -> np.ndarray:
        r"""Return e (rows,) with the task asking :math:`J\dot v + e = 0`."""

    def compute_qp_objective(self, state: WholeBodyState) -> Objective:
        r"""Return :math:`(w J^T J,\; w J^T e)`, the task's cost on :math:`\dot v`."""
        jac = self.compute_jacobian(state)
        err = self.compute_error(state)
        return Objective(self.weight * jac.T @ jac, self.weight * jac.T @ err)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, weight={self.weight:g})"
