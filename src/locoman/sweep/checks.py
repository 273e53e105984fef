"""Every run of a sweep checked as ``locoman simulate`` checks its run, before the first
run starts, and the sweep's computing time estimated from a short trial.

:func:`check_run` is the one place that calls the library's checks of a run:
:func:`~locoman.sim.scenario.build` and the option values
(:func:`~locoman.sim.run_checks.check_run_values`).
An impossible combination is refused naming the SPEC and the run's axis values.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from locoman.errors import LocomanError
from locoman.outputs.report import metrics
from locoman.sim.run_checks import check_run_values
from locoman.sim.scenario import Parts, build, run
from locoman.sim.scenario_options import scenario_from_options

from .robot_options import ROBOT_KEYS, run_robot, with_robot_limits
from .spec import Run, SweepSpec, describe

TRIALS_S = (0.2, 0.2, 0.6)
"""Simulated times of the trial runs of each kind of run the estimate is made from [s]: a
warm-up (compiled kernels, caches), then two timed ones, which give a run's fixed cost and
its cost per control step."""


@dataclass(frozen=True)
class Estimate:
    """A sweep's computing time [s] for its runs, from trials of each kind of run."""

    runs: int
    seconds: float

    def of(self, pending: int) -> float:
        """Return the computing time of ``pending`` of the runs [s] (at the mean run time)."""
        return self.seconds * pending / self.runs if self.runs else 0.0


def check_run(options: dict) -> Parts:
    """Return the built parts of the run of ``options`` once every check of ``simulate``
    passed: :func:`~locoman.sim.scenario.build` (every check of a scenario) and the options
    that would do nothing (:func:`~locoman.sim.run_checks.check_run_values`).

    :raises LocomanError: the run would be refused by ``locoman simulate``.
    """
    robot, reference = run_robot(options)  # a robot's refusals before the scenario's
    options = with_robot_limits(options, robot)
    scenario = scenario_from_options(options)  # its QpSettings checked the solver
    parts = build(scenario, robot=robot, reference=reference)
    period = scenario.loop.period
    duration = (parts.loop.steps - 1) * period
    check_run_values(options, scenario.plant.kind, duration, period)
    return parts


def _kind(options: dict) -> tuple:
    # a robot's wheel radius and track change what a run measures, not what it costs
    robot = [k for k in ROBOT_KEYS if k not in ("wheel_radius", "track")]
    names = ("arm", "ee", "controller", "plant", "operator", "solver", *robot)
    return tuple(str(options.get(k)) for k in names)


def _costs(parts: Parts) -> tuple[float, float]:
    """Return (fixed [s], per control step [s]) of a run like ``parts``, from short trials."""
    timed = []
    for duration in TRIALS_S:
        scenario = replace(parts.scenario, duration=duration)
        trial = build(scenario, robot=parts.robot, reference=parts.reference)
        t0 = time.perf_counter()
        try:
            metrics(run(trial))
        except Exception:  # noqa: BLE001 - a failing trial still took its time; the run will tell
            pass
        timed.append((trial.loop.steps, time.perf_counter() - t0))
    (n1, t1), (n2, t2) = timed[1:]
    per_step = max((t2 - t1) / (n2 - n1), 0.0)
    return max(t1 - per_step * n1, 0.0), per_step


def check_runs(
    runs: list[Run], spec: SweepSpec, progress: Callable[[int], None] | None = None
) -> Estimate:
    """Return the estimate of the sweep's computing time once every run of ``runs`` passed
    :func:`check_run` (``progress`` is called with the number of runs checked).

    :raises LocomanError: the first run refused, its SPEC and axis values named.
    """
    costs: dict[tuple, tuple[float, float]] = {}
    seconds = 0.0
    for i, r in enumerate(runs):
        t0 = time.perf_counter()
        try:
            parts = check_run(r.options)
        except LocomanError as error:
            where = f"sweep spec '{spec.source}', {describe(spec, r.options)}: "
            raise type(error)(f"{where}{error}", parameter=error.parameter) from error
        built = time.perf_counter() - t0
        kind = _kind(r.options)
        if kind not in costs:
            costs[kind] = _costs(parts)
        fixed, per_step = costs[kind]
        seconds += built + fixed + per_step * parts.loop.steps
        if progress:
            progress(i + 1)
    return Estimate(len(runs), seconds)
