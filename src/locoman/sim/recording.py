"""Recorders: what a simulation keeps of each control period.

:class:`ArrayRecorder` keeps every sample and returns a
:class:`~locoman.sim.simulation.SimulationResult` (figures, CSV, metrics).
:class:`SummaryRecorder` keeps running extremes only, so memory stays flat
however long the run: the hour-long soak tests use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np


class Sample(NamedTuple):
    """One control period's values (SI units, radians)."""

    platform: np.ndarray  # x_c, y_c, phi, theta_r, theta_l
    wheel_rates: np.ndarray
    arm: np.ndarray
    hand: np.ndarray
    arm_tip: np.ndarray
    reference_desired: np.ndarray
    reference_actual: np.ndarray
    axle_midpoint: np.ndarray
    forward_velocity: float
    manipulability: float
    torques: np.ndarray
    outer: np.ndarray
    output_acceleration: np.ndarray
    constraint_violation: float
    holonomic: float


class ArrayRecorder:
    """Keeps every sample in preallocated arrays."""

    def __init__(self, steps: int) -> None:
        self.steps = steps
        self.arrays: dict[str, np.ndarray] | None = None

    def record(self, k: int, sample: Sample) -> None:
        """Store sample ``k``."""
        if self.arrays is None:
            self.arrays = {
                name: np.zeros((self.steps,) + np.shape(value))
                for name, value in zip(Sample._fields, sample, strict=True)
            }
        for name, value in zip(Sample._fields, sample, strict=True):
            self.arrays[name][k] = value


@dataclass
class RunSummary:
    """Running extremes of a run, without its time series."""

    samples: int = 0
    max_constraint_violation: float = 0.0
    holonomic_drift_rad: float = 0.0
    max_tracking_error_m: float = 0.0
    """Largest |P_r - hand| in the plane [m] (the paper mode's tracking error)."""
    max_end_effector_error_m: float = 0.0
    """Largest |arm tip - hand| [m] (the QP mode's tracking error; IK residual in paper mode)."""
    min_manipulability: float = math.inf
    finite: bool = True
    first_nonfinite_sample: int | None = None
    last: Sample | None = field(default=None, repr=False)
    faults: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    info: dict = field(default_factory=dict)


class SummaryRecorder:
    """Keeps running extremes only: memory does not grow with the run's length."""

    def __init__(self, steps: int) -> None:
        self.summary = RunSummary()
        self._holonomic0: float | None = None

    def record(self, k: int, sample: Sample) -> None:
        """Fold sample ``k`` into the running extremes."""
        s = self.summary
        s.samples += 1
        s.last = sample
        finite = all(bool(np.all(np.isfinite(v))) for v in sample)
        if not finite and s.finite:
            s.finite, s.first_nonfinite_sample = False, k
        if self._holonomic0 is None:
            self._holonomic0 = sample.holonomic
        s.max_constraint_violation = max(s.max_constraint_violation, sample.constraint_violation)
        s.holonomic_drift_rad = max(s.holonomic_drift_rad, abs(sample.holonomic - self._holonomic0))
        error = float(np.hypot(*(sample.reference_actual - sample.hand[:2])))
        s.max_tracking_error_m = max(s.max_tracking_error_m, error)
        tip_error = float(np.linalg.norm(sample.arm_tip - sample.hand))
        s.max_end_effector_error_m = max(s.max_end_effector_error_m, tip_error)
        s.min_manipulability = min(s.min_manipulability, sample.manipulability)
