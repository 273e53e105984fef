"""The base of every limit: a named block of bounds recomputed at each control instant."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from locoman.control.qp.blocks import Bounds
from locoman.control.qp.state import WholeBodyState
from locoman.errors import ParameterError


def check_positive(owner: str, name: str, value: float) -> float:
    """Return ``value`` as a float; raise ParameterError unless it is finite and > 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ParameterError(f"limit '{owner}': {name} must be a finite number > 0, got {value!r}")
    return float(value)


def check_actuated(state: WholeBodyState, owner: str, indices: np.ndarray) -> np.ndarray:
    """Return ``indices`` (velocity indices) as an int array; raise ParameterError unless each
    is a wheel or arm joint."""
    indices = np.asarray(indices, dtype=int)
    bad = [int(i) for i in indices if int(i) not in state.x_of_v]
    if bad:
        raise ParameterError(
            f"limit '{owner}': velocity indices {bad} are not wheel or arm joints; valid "
            f"indices are {sorted(state.x_of_v)}"
        )
    return indices


class Limit(ABC):
    """A limit returns :class:`~locoman.control.qp.blocks.Bounds` on accelerations or torques.

    :param name: the limit's name, unique within a controller.
    """

    def __init__(self, name: str) -> None:
        self.name = name

    @abstractmethod
    def compute_bounds(self, state: WholeBodyState) -> Bounds:
        """Return this instant's bounds."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"
