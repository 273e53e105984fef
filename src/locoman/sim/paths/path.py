"""What an operator's path is: the desired world position of the arm's end point over time.

Every path is a function of time ``t`` [s] on ``[0, duration]`` giving world
coordinates [m]; before 0 it holds its start, after ``duration`` its end.
"""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from locoman.errors import TrajectoryError

BUILT_IN_PATHS = ("line", "slant", "curve")
"""Names :func:`make_path` resolves without a file."""

_COLUMNS = ("t", "x", "y", "z")
_MIN_ROWS = 2  # a piecewise cubic Hermite interpolant needs two points
_PLANE = np.eye(2, 3)  # embeds planar (x, y) offsets in world (x, y, z)


class OperatorPath(ABC):
    """A path of the end point in the world frame, parameterised by time."""

    duration: float
    """Time at which the path ends and holds its last point [s]."""

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """Return the world position [m] at time ``t``: shape (3,), or ``t.shape + (3,)``."""
        times = np.asarray(t, dtype=float)
        clipped = np.minimum(np.maximum(times.reshape(-1), 0.0), self.duration)
        return self._positions(clipped).reshape(times.shape + (3,))

    def targets(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (position [m], velocity [m/s], acceleration [m/s^2]) at ``t`` [s]
        (:func:`path_targets`)."""
        return path_targets(self, t)

    @property
    def start(self) -> np.ndarray:
        """Return the position at t = 0 [m]."""
        return self.position(0.0)

    @abstractmethod
    def _positions(self, times: np.ndarray) -> np.ndarray:
        """Return the (k, 3) positions at the (k,) times, all within [0, duration]."""


def _as_point(p0: Sequence[float] | np.ndarray) -> np.ndarray:
    """Return p0 as a finite (3,) array; a planar (2,) point gets z = 0."""
    point = np.asarray(p0, dtype=float)
    if point.shape == (2,):
        point = np.append(point, 0.0)
    if point.shape != (3,):
        raise TrajectoryError(f"start point p0 must have shape (3,) or (2,), got {point.shape}")
    if not np.all(np.isfinite(point)):
        raise TrajectoryError(f"start point p0 must be finite, got {point.tolist()}")
    return point


def _require_positive(name: str, value: float, fix: str) -> float:
    if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0.0):
        raise TrajectoryError(f"path {name} must be a positive finite number, got {value!r}; {fix}")
    return float(value)


def _speed_and_duration(speed: float, duration: float) -> tuple[float, float]:
    return (
        _require_positive("speed", speed, "the default operator speed is 0.1 m/s"),
        _require_positive("duration", duration, "give the path's duration in s, e.g. 20"),
    )


def path_targets(
    path: OperatorPath, t: float, h: float = 1e-4
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the path's (position [m], velocity [m/s], acceleration [m/s^2]) at ``t``.

    Second-order finite differences, one-sided at the ends of ``[0, duration]``
    so that the path's start and stop are not smeared into a huge acceleration.
    """
    if t - h < 0.0:
        p0, p1, p2 = path.position(np.array([t, t + h, t + 2 * h]))
        return p0, (-3 * p0 + 4 * p1 - p2) / (2 * h), (p0 - 2 * p1 + p2) / h**2
    if t + h > path.duration:
        p0, p1, p2 = path.position(np.array([t, t - h, t - 2 * h]))
        return p0, (3 * p0 - 4 * p1 + p2) / (2 * h), (p0 - 2 * p1 + p2) / h**2
    pm, p0, pp = path.position(np.array([t - h, t, t + h]))
    return p0, (pp - pm) / (2 * h), (pp - 2 * p0 + pm) / h**2
