"""Delayed, optionally faulty measurement of the arm's end point.

Section 4 of the paper: "to count for measurement and communication delay, the
current position of the end effector is made available to the mobile platform
a fixed number of sampling periods later (five periods in the simulation)".
:class:`DelayLine` is that fixed delay; :class:`Sensor` adds it to optional
faults (:class:`MeasurementFaults`: dropped samples, Gaussian noise) for
robustness studies.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from locoman.errors import ParameterError

T = TypeVar("T")


def _is_count(value: object) -> bool:
    """True for an integer >= 0 (not a bool)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 0


def _require_delay(delay: object) -> int:
    if not _is_count(delay):
        raise ParameterError(
            f"delay must be an integer number of samples >= 0, got {delay!r}; the paper uses 5"
        )
    return int(delay)


class DelayLine(Generic[T]):
    """A FIFO whose :meth:`push` returns what was pushed ``delay`` pushes ago.

    ``delay = 0`` returns the sample just pushed.  Until ``delay`` samples have
    been pushed there is nothing that old: the line returns the oldest sample
    it holds, i.e. the initial one, as a sensor that has reported only its
    first reading.  Samples are stored as given, not copied.
    """

    def __init__(self, delay: int) -> None:
        self._delay = _require_delay(delay)
        self._queue: deque[T] = deque(maxlen=self._delay + 1)

    @property
    def delay(self) -> int:
        """Delay [samples]."""
        return self._delay

    def push(self, sample: T) -> T:
        """Return the sample pushed ``delay`` pushes before this one (or the oldest held)."""
        self._queue.append(sample)
        return self._queue[0]


@dataclass(frozen=True)
class MeasurementFaults:
    """Faults a :class:`Sensor` injects; the defaults inject none."""

    drop_probability: float = 0.0
    """Probability that a sample is lost on its way to the controller, in [0, 1)."""
    noise_std: float = 0.0
    """Standard deviation of the Gaussian noise added to each coordinate [m]."""
    seed: int = 0
    """Seed of the random generator, so a faulty run is reproducible."""

    def __post_init__(self) -> None:
        p = self.drop_probability
        if not (isinstance(p, (int, float)) and 0.0 <= p < 1.0):
            raise ParameterError(
                f"drop_probability must be in [0, 1), got {p!r}; "
                "1 would drop every sample and leave the controller blind"
            )
        s = self.noise_std
        if not (isinstance(s, (int, float)) and math.isfinite(s) and s >= 0.0):
            raise ParameterError(f"noise_std must be a finite number >= 0 m, got {s!r}")
        if not _is_count(self.seed):
            raise ParameterError(f"seed must be an integer >= 0, got {self.seed!r}")

    @property
    def inactive(self) -> bool:
        """True when no fault is injected."""
        return self.drop_probability == 0.0 and self.noise_std == 0.0


class Sensor:
    """The end point measurement as the platform controller receives it.

    Each call of :meth:`sample` measures ``value`` at time ``t`` (adding the
    noise), sends it down a :class:`DelayLine` of ``delay`` samples and
    delivers what comes out, unless that sample is dropped.  The first call
    always delivers, so the consumer always has a value to hold.
    """

    def __init__(self, delay: int = 5, faults: MeasurementFaults | None = None) -> None:
        self.faults = faults if faults is not None else MeasurementFaults()
        self._line: DelayLine[tuple[float, np.ndarray]] = DelayLine(delay)
        self._rng = np.random.default_rng(self.faults.seed)
        self.dropped = 0
        """Number of samples lost."""
        self.delivered = 0
        """Number of samples delivered."""
        self.measured_at: float | None = None
        """Measurement time of the last delivered sample [s]; None before the first."""

    @property
    def delay(self) -> int:
        """Delay [samples]."""
        return self._line.delay

    def sample(self, t: float, value: np.ndarray) -> np.ndarray | None:
        """Return the delayed (noisy) measurement, or None if dropped: the consumer holds its last.

        The result is a new array, the caller may keep or modify it.
        """
        measured = np.array(value, dtype=float)
        if self.faults.noise_std > 0.0:
            measured += self._rng.normal(0.0, self.faults.noise_std, measured.shape)
        stamp, delayed = self._line.push((t, measured))
        first = self.delivered + self.dropped == 0
        if not first and self.faults.drop_probability > 0.0:
            if self._rng.random() < self.faults.drop_probability:
                self.dropped += 1
                return None
        self.delivered += 1
        self.measured_at = stamp
        return delayed.copy()
