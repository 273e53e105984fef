"""Faults a run can be put through, and the log of what happened (``metrics.json: faults``).

Measurement faults (dropped samples, noise) live in
:class:`~locoman.control.measurement.MeasurementFaults`; this module adds stale odometry
bursts, wheel-torque saturation and a jerk of the operator's hand, and counts
every fault as it acts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from locoman.errors import ParameterError

from .paths import OperatorPath


@dataclass(frozen=True)
class PlatformFaults:
    """Faults of the platform's actuation and odometry."""

    wheel_torque_limit: float | None = None
    """Saturate each wheel torque at +- this value [N m]; None: no saturation."""
    stale_odometry: tuple[float, float] | None = None
    """(start, duration) [s]: the odometry the controller receives stays frozen."""

    def __post_init__(self) -> None:
        limit = self.wheel_torque_limit
        if limit is not None and not (math.isfinite(limit) and limit > 0.0):
            raise ParameterError(f"wheel_torque_limit must be > 0 N m, got {limit!r}")
        if self.stale_odometry is not None:
            start, length = self.stale_odometry
            if not (math.isfinite(start) and start >= 0.0 and math.isfinite(length) and length > 0):
                raise ParameterError(
                    f"stale_odometry must be (start >= 0 s, duration > 0 s), got "
                    f"{self.stale_odometry!r}"
                )

    def odometry_is_stale(self, t: float) -> bool:
        """Return True while the odometry burst is under way at time ``t`` [s]."""
        if self.stale_odometry is None:
            return False
        start, length = self.stale_odometry
        return start <= t < start + length

    def saturate(self, tau: np.ndarray) -> tuple[np.ndarray, bool]:
        """Return (torques clipped to the limit, whether any was clipped)."""
        limit = self.wheel_torque_limit
        if limit is None or float(np.max(np.abs(tau))) <= limit:
            return tau, False
        return np.clip(tau, -limit, limit), True


class HandJerk(OperatorPath):
    """The operator's path with a sudden step of the hand at ``time`` (held afterwards)."""

    def __init__(self, path: OperatorPath, time: float, offset: np.ndarray) -> None:
        self.path = path
        self.time = float(time)
        self.offset = np.asarray(offset, dtype=float).reshape(3)
        if not (math.isfinite(self.time) and self.time >= 0.0):
            raise ParameterError(f"hand jump time must be a finite time >= 0 s, got {time!r}")
        if not np.all(np.isfinite(self.offset)):
            raise ParameterError(f"hand jump offset must be finite metres, got {offset!r}")
        self.duration = path.duration

    def position(self, t):
        """Return the path's position plus the offset once ``t >= time`` [m]."""
        base = self.path.position(t)
        return base + np.multiply.outer(np.asarray(t) >= self.time, self.offset)

    def _positions(self, times: np.ndarray) -> np.ndarray:
        return self.position(times)

    def targets(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the stepped position and the path's own velocity and acceleration at ``t``.

        A step has no finite derivative: differenced across ``time`` it reads as
        offset / h [m/s] and offset / h^2 [m/s^2] (2e4 m/s^2 for a 0.2 mm step at
        h = 1e-4 s), a feed-forward no robot can follow.  The device reports where the
        hand is; the step enters the tracking error, which the feedback absorbs.
        """
        position, velocity, acceleration = self.path.targets(t)
        if t >= self.time:
            position = position + self.offset
        return position, velocity, acceleration

    def event(self, t: float, period: float) -> str | None:
        """Return ``"hand_jump"`` for the control period in which the step happens."""
        return "hand_jump" if t <= self.time < t + period else None


@dataclass
class FaultLog:
    """Counts and durations of the faults that acted during a run."""

    period: float
    counts: dict[str, int] = field(default_factory=dict)

    def count(self, name: str, active: bool = True) -> None:
        """Count one sample of fault ``name`` if ``active``."""
        if active:
            self.counts[name] = self.counts.get(name, 0) + 1

    def as_dict(self) -> dict:
        """Return {name: {"samples": n, "duration_s": n T}} for every fault that acted."""
        return {
            name: {"samples": n, "duration_s": n * self.period}
            for name, n in sorted(self.counts.items())
        }


class FaultySensors:
    """The plant's sensors as the controller receives them, with the stale-odometry fault.

    While a stale-odometry burst is under way the pose sensor and the wheel encoders keep
    returning what they read when it began (a frozen odometry process).
    """

    def __init__(self, faults: PlatformFaults, log: FaultLog) -> None:
        self.faults, self.log = faults, log
        self._held: tuple[np.ndarray | None, np.ndarray] | None = None

    def apply(self, reading, t: float):
        """Return ``reading`` (taken at the loop's time ``t`` [s]) with the odometry frozen
        while the fault acts."""
        stale = self.faults.odometry_is_stale(t)
        self.log.count("stale_odometry", stale)
        if stale and self._held is not None:
            pose, wheels = self._held
            return reading._replace(pose=pose, wheel_angles=wheels)
        self._held = (reading.pose, reading.wheel_angles)
        return reading


class Actuators:
    """The torques the plant receives: the controller's, saturated by the torque-limit fault."""

    def __init__(self, faults: PlatformFaults, log: FaultLog) -> None:
        self.faults, self.log = faults, log

    def apply(self, torques: np.ndarray) -> np.ndarray:
        """Return ``torques`` with the wheel torques clipped to the fault's limit."""
        wheels, clipped = self.faults.saturate(torques[:2])
        self.log.count("wheel_torque_saturation", clipped)
        if not clipped:
            return torques
        out = torques.copy()
        out[:2] = wheels
        return out
