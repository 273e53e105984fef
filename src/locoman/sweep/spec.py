"""A sweep SPEC (TOML): a base scenario, grid axes, seeded random axes, repeats over seeds.

Keys are the run options of :mod:`locoman.sim.scenario_options` (``locoman simulate``'s long option
names with underscores) and those of a robot with its own base
(:mod:`locoman.sweep.robot_options`).  :func:`load_spec` refuses unknown tables and keys and
bad values;
:func:`expand` returns every run with a stable id, each one's Scenario already validated,
so a sweep fails before any work or not at all for input reasons.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from locoman.errors import LocomanError, ParameterError
from locoman.model.arms import ARMS
from locoman.model.robots import ROBOTS
from locoman.sim.option_table import Option, check_option, check_options
from locoman.sim.scenario_options import scenario_from_options

from .applications import SweepApplication, find_application
from .robot_options import SIMULATE_BY_NAME, check_robot_keys

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

TABLES = ("base", "grid", "random", "repeats")
BUILT_IN_PATHS = ("line", "slant", "curve")


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its id and every option's value."""

    run_id: str
    options: dict[str, Any]
    application: SweepApplication | None = None
    """The application the run is of (None: a run of ``simulate``)."""


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: base options, grid axes (cartesian product), random axes, repeats."""

    base: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list] = field(default_factory=dict)
    random: dict[str, list] = field(default_factory=dict)
    """Option name -> [low, high]: uniform draws (integers inclusive for integer options)."""
    random_count: int = 0
    random_seed: int = 0
    repeats: int = 1
    """Runs of each point with ``seed`` = 0 .. repeats-1 (the noise and drops' seed)."""
    source: str = "spec"
    """Where the SPEC came from (named in messages)."""
    application: SweepApplication | None = None
    """The application the SPEC's runs are of (``application = "push"``; None: simulate's)."""

    @property
    def options(self) -> dict[str, Option]:
        """Return the options the SPEC's keys name, by name."""
        return SIMULATE_BY_NAME if self.application is None else self.application.by_name

    @property
    def axes(self) -> list[str]:
        """Return the names of the options that vary."""
        return [*self.grid, *self.random, *(["seed"] if self.repeats > 1 else [])]


def run_id(options: dict[str, Any]) -> str:
    """Return the run's stable id: 16 hex digits of the SHA-256 of its canonical options."""
    canonical = json.dumps(options, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def load_spec(path: str | Path) -> SweepSpec:
    """Return the :class:`SweepSpec` in TOML file ``path``, checked.

    :raises LocomanError: the file is missing or not TOML, or a table, key or value is
        unknown or bad (the message names the file, table and key).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except OSError as error:
        raise LocomanError(f"cannot read sweep spec '{path}': {error.strerror}") from error
    except UnicodeDecodeError as error:
        raise LocomanError(
            f"sweep spec '{path}' is not UTF-8 text (byte {error.start}); save it as UTF-8"
        ) from error
    except tomllib.TOMLDecodeError as error:
        raise LocomanError(f"sweep spec '{path}' is not valid TOML: {error}") from error
    return spec_from_dict(data, str(path))


def spec_from_dict(data: dict, source: str = "spec") -> SweepSpec:
    """Return the :class:`SweepSpec` of a parsed SPEC ``data``, checked (see :func:`load_spec`).

    A top-level ``application = "NAME"`` makes its runs those of a registered application
    (:mod:`locoman.sweep.applications`), its keys that application's options.
    """
    data = dict(data)
    application = None
    if "application" in data:
        application = find_application(data.pop("application"), source)
    options = SIMULATE_BY_NAME if application is None else application.by_name
    unknown = [k for k in data if k not in TABLES]
    if unknown:
        raise ParameterError(
            f"sweep spec '{source}': unknown table {unknown[0]!r}; tables are {', '.join(TABLES)}"
        )
    if not any(data.values()):
        raise ParameterError(
            f"sweep spec '{source}' is empty: give the runs' options in [base] and the axes in "
            "[grid] or [random]"
        )
    for table in TABLES:
        if not isinstance(data.get(table, {}), dict):
            raise ParameterError(f"sweep spec '{source}': {table} must be a table [{table}]")
    base = dict(data.get("base", {}))
    grid = dict(data.get("grid", {}))
    random = dict(data.get("random", {}))
    count, seed = random.pop("count", 0), random.pop("seed", 0)
    repeats = dict(data.get("repeats", {}))
    n_repeats = repeats.pop("count", 1)
    for name, value in (("random.count", count), ("random.seed", seed)):
        _check_count(source, name, value, 0)
    _check_count(source, "repeats.count", n_repeats, 1)
    if repeats:
        raise ParameterError(f"sweep spec '{source}': [repeats] takes only count")
    for key, value in base.items():
        base[key] = check_option(key, value, f"sweep spec '{source}' [base] ", options)
    for key, values in grid.items():
        grid[key] = _check_axis(source, key, values, options)
    for key, bounds in random.items():
        random[key] = _check_range(source, key, bounds, options)
    _check_overlaps(source, base, grid, random, n_repeats)
    if bool(random) != (count > 0):
        raise ParameterError(
            f"sweep spec '{source}': [random] has "
            + (f"the axes {', '.join(random)} but count = 0 draws none; set count >= 1"
               if random else f"count = {count} but no axis to draw; add one, e.g. "
               "zeta = [0.7, 2.0]")
            + " or remove the table"
        )  # fmt: skip
    return SweepSpec(base, grid, random, count, seed, n_repeats, source, application)


def _check_count(source: str, name: str, value: Any, low: int) -> None:
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
        raise ParameterError(
            f"sweep spec '{source}': {name} must be an integer >= {low}, got {value!r}"
        )


def _check_axis(source: str, key: str, values: Any, options: dict[str, Option]) -> list:
    where = f"sweep spec '{source}' [grid] "
    if key not in options:
        check_option(key, None, where, options)
    if not (isinstance(values, list) and values):
        raise ParameterError(f"{where}{key} must be a non-empty list of values, got {values!r}")
    return [check_option(key, v, where, options) for v in values]


def _check_range(source: str, key: str, bounds: Any, options: dict[str, Option]) -> list:
    where = f"sweep spec '{source}' [random] "
    if key not in options:
        check_option(key, None, where, options)
    option = options[key]
    if option.kind not in (int, float) or option.nargs is not None:
        raise ParameterError(f"{where}{key} is not a number and cannot be drawn from a range")
    if not (isinstance(bounds, list) and len(bounds) == 2):
        raise ParameterError(f"{where}{key} must be a range [low, high], got {bounds!r}")
    low, high = (check_option(key, b, where, options) for b in bounds)
    if not low <= high:
        raise ParameterError(f"{where}{key} range must have low <= high, got {bounds!r}")
    return [low, high]


def _check_overlaps(source, base, grid, random, repeats) -> None:
    tables = {"base": base, "grid": grid, "random": random}
    if repeats > 1:
        tables["repeats"] = {"seed": None}
    for (a, ta), (b, tb) in itertools.combinations(tables.items(), 2):
        both = sorted(set(ta) & set(tb))
        if both:
            raise ParameterError(
                f"sweep spec '{source}': {both[0]!r} is set in both [{a}] and [{b}]; keep one"
            )


def count_runs(spec: SweepSpec) -> int:
    """Return how many runs ``spec`` describes (before identical ones are merged), without
    making them."""
    return math.prod(len(v) for v in spec.grid.values()) * max(spec.random_count, 1) * spec.repeats


def describe(spec: SweepSpec, options: dict[str, Any]) -> str:
    """Return the run's values of the SPEC's axes, ``delay = 5, omega_n = 2.0`` (or ``the
    run`` when nothing varies)."""
    axes = spec.axes
    return ", ".join(f"{k} = {options[k]!r}" for k in axes) if axes else "the run"


def _draws(spec: SweepSpec) -> list[dict[str, Any]]:
    if not spec.random or spec.random_count == 0:
        return [{}]
    rng = np.random.default_rng(spec.random_seed)
    draws = []
    for _ in range(spec.random_count):
        draw = {}
        for key, (low, high) in spec.random.items():
            if spec.options[key].kind is int:
                draw[key] = int(rng.integers(low, high, endpoint=True))
            else:
                draw[key] = float(rng.uniform(low, high))
        draws.append(draw)
    return draws


def expand(spec: SweepSpec) -> list[Run]:
    """Return every run of ``spec`` (grid x random draws x repeats), each Scenario validated.

    :raises LocomanError: a combination of values is invalid (the first is named).
    """
    names = list(spec.grid)
    runs, seen = [], set()
    for point in itertools.product(*(spec.grid[n] for n in names)):
        for draw in _draws(spec):
            for repeat in range(spec.repeats):
                values = {**spec.base, **dict(zip(names, point, strict=True)), **draw}
                if spec.repeats > 1:
                    values["seed"] = repeat
                app = spec.application
                if app is None:
                    options = check_options(values, options=SIMULATE_BY_NAME)
                    _check_run(spec, options)
                else:
                    options = check_options(values, options=app.by_name)
                    _check_application_run(spec, options)
                rid = run_id({"application": app.name, **options} if app else options)
                if rid not in seen:
                    seen.add(rid)
                    runs.append(Run(rid, options, app))
    return runs


def _check_run(spec: SweepSpec, options: dict[str, Any]) -> None:
    where = f"sweep spec '{spec.source}', {describe(spec, options)}: "
    if spec.repeats > 1 and not (options["noise"] or options["drop"]):
        raise ParameterError(
            f"{where}[repeats] count = {spec.repeats} would repeat one deterministic run: the "
            "seed acts on noise and drop only, both 0; set noise or drop, or remove [repeats]"
        )
    arm, path, robot = options["arm"], options["trajectory"], options["robot"]
    if arm not in ARMS and not Path(arm).is_file():
        raise ParameterError(
            f"{where}arm {arm!r} is neither a named arm ({', '.join(ARMS)}) nor a URDF file"
        )
    if robot is not None and robot not in ROBOTS and not Path(robot).is_file():
        raise ParameterError(
            f"{where}robot {robot!r} is neither a named robot ({', '.join(ROBOTS)}) nor a "
            "URDF or xacro file"
        )
    if path not in BUILT_IN_PATHS and not Path(path).is_file():
        raise ParameterError(
            f"{where}trajectory {path!r} is neither {', '.join(BUILT_IN_PATHS)} nor a CSV file"
        )
    try:
        check_robot_keys(options)
        scenario_from_options(options)
    except LocomanError as error:
        raise type(error)(f"{where}{error}", parameter=error.parameter) from error


def _check_application_run(spec: SweepSpec, options: dict[str, Any]) -> None:
    try:
        spec.application.check(options)
    except LocomanError as error:
        where = f"sweep spec '{spec.source}', {describe(spec, options)}: "
        raise type(error)(f"{where}{error}", parameter=error.parameter) from error
