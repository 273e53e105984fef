"""The options of a run, declared once: name, type, default, help; and the Scenario they make.

``locoman simulate`` / ``reproduce`` build their parsers from :data:`OPTIONS` and a sweep
SPEC's keys are the same names, so both refuse the same bad values in the same words.
:func:`check_options` validates a mapping of option values (types, choices, lengths);
:func:`scenario_from_options` turns a complete mapping into a validated
:class:`~locoman.sim.scenario.Scenario`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from locoman.control.measurement import MeasurementFaults
from locoman.control.platform_law import Gains
from locoman.control.qp import QpSettings, TaskWeights
from locoman.control.settings import ControllerSettings, EstimatorSettings
from locoman.control.smoothing import SmoothingSettings
from locoman.errors import ParameterError

from .faults import PlatformFaults
from .scenario import FaultSettings, PlantSettings, Scenario

SCENARIO, RUN, FAULTS = "scenario", "run", "faults"
"""Option groups: what names the run (simulate only), how it runs, the faults it gets."""


@dataclass(frozen=True)
class Option:
    """One option of a run: ``name`` with underscores (``--name-with-dashes`` on the CLI)."""

    name: str
    kind: type
    """int, float, str or bool (a flag)."""
    default: Any
    help: str
    group: str = RUN
    choices: tuple[str, ...] | None = None
    nargs: int | None = None
    """A fixed-length list of ``kind`` values (``None``: a single value)."""
    metavar: tuple[str, ...] | str | None = None

    @property
    def flag(self) -> str:
        """Return the command-line spelling, ``--name-with-dashes``."""
        return "--" + self.name.replace("_", "-")


_WEIGHTS = tuple(TaskWeights().as_dict())

OPTIONS: tuple[Option, ...] = (
    Option("arm", str, "planar2", "arm name or URDF path", SCENARIO),
    Option("ee", str, None, "end-effector frame (required with a URDF path)", SCENARIO),
    Option("trajectory", str, "line", "line, slant, curve or PATH.csv", SCENARIO),
    Option("speed", float, 0.1, "speed of the built-in paths [m/s]", SCENARIO),
    Option("duration", float, None, "simulated time [s] (default 20)", SCENARIO),
    Option("controller", str, "paper",
           "paper: the decoupled law with the passive arm; qp: the whole-body QP", SCENARIO,
           choices=("paper", "qp")),
    Option("solver", str, "daqp", "QP solver (qp controller)", SCENARIO),
    Option("no_manipulability", bool, False, "switch the QP's manipulability task off", SCENARIO),
    *(Option(f"weight_{w}", float, None, f"QP cost weight of the {w.replace('_', '-')} task "
             f"(default {getattr(TaskWeights(), w):g})", SCENARIO) for w in _WEIGHTS),
    Option("delay", int, 5, "measurement delay [samples]"),
    Option("omega_n", float, 2.0, "natural frequency of the outer loop for P_r [rad/s]"),
    Option("zeta", float, 1.2, "damping ratio of the outer loop for P_r"),
    Option("odometry", str, "ideal",
           "the controller's pose: the ideal pose sensor, or dead reckoning from the wheels",
           choices=("ideal", "encoders")),
    Option("plant", str, None,
           "reduced: platform dynamics + passive arm (paper); full: platform + arm "
           "(default: reduced for the paper controller, full for the QP)",
           choices=("reduced", "full")),
    Option("mass_scale", float, 1.0,
           "scale the platform body's mass and inertia in the plant only (a model error)"),
    Option("window", int, 20, "smoothing window [samples]"),
    Option("degree", int, 2, "smoothing polynomial degree"),
    Option("noise", float, 0.0,
           "std of the measurement noise on the joints [rad] and odometry [m, rad]"),
    Option("drop", float, 0.0, "probability of losing a sample", FAULTS),
    Option("seed", int, 0, "seed of the noise and drops", FAULTS),
    Option("wheel_torque_limit", float, None, "saturate wheel torques [N m]", FAULTS),
    Option("stale_odometry", float, None, "freeze the odometry the controller receives [s]",
           FAULTS, nargs=2, metavar=("START", "DURATION")),
    Option("hand_jump", float, None, "the operator's hand jumps by (DX, DY) [m] at TIME [s]",
           FAULTS, nargs=3, metavar=("TIME", "DX", "DY")),
)  # fmt: skip
"""Every option of a run, in the order ``locoman simulate -h`` lists them."""

BY_NAME = {o.name: o for o in OPTIONS}


def defaults() -> dict[str, Any]:
    """Return {option name: default value} for every option."""
    return {o.name: o.default for o in OPTIONS}


def _check_scalar(option: Option, value: Any, where: str) -> Any:
    kind = option.kind
    if kind is bool:
        ok = isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and math.isfinite(value)
    else:
        ok = isinstance(value, str)
    if not ok:
        raise ParameterError(
            f"{where}{option.name} must be {_kind_words(kind)}, got {value!r}",
            parameter=option.name,
        )
    if option.choices is not None and value not in option.choices:
        raise ParameterError(
            f"{where}{option.name} must be one of {', '.join(option.choices)}, got {value!r}",
            parameter=option.name,
        )
    return float(value) if kind is float else value


def _kind_words(kind: type) -> str:
    return {bool: "true or false", int: "an integer", float: "a finite number"}.get(
        kind, "a string"
    )


def check_option(name: str, value: Any, where: str = "") -> Any:
    """Return ``value`` as option ``name`` takes it (ints as floats where a float is meant).

    ``where`` prefixes the message (e.g. the SPEC file and table).

    :raises ParameterError: ``name`` is not an option (the known ones are listed), or the
        value has the wrong type, is not one of the choices, or has the wrong length.
    """
    option = BY_NAME.get(name)
    if option is None:
        raise ParameterError(
            f"{where}unknown option {name!r}; options are: {', '.join(BY_NAME)}",
            parameter=name,
        )
    if value is None and option.default is None:
        return None
    if option.nargs is None:
        return _check_scalar(option, value, where)
    if not (isinstance(value, (list, tuple)) and len(value) == option.nargs):
        raise ParameterError(
            f"{where}{name} must be a list of {option.nargs} numbers "
            f"({', '.join(option.metavar or ())}), got {value!r}",
            parameter=name,
        )
    return [_check_scalar(option, v, where) for v in value]


def check_options(values: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """Return every option's value: the defaults updated with ``values``, each checked."""
    checked = defaults()
    for name, value in values.items():
        checked[name] = check_option(name, value, where)
    return checked


def scenario_from_options(values: Mapping[str, Any]) -> Scenario:
    """Return the validated :class:`~locoman.sim.scenario.Scenario` of option ``values``
    (missing options take their defaults; nothing is type-checked here: see
    :func:`check_options`).

    :raises LocomanError: a value is outside its valid range (named).
    """
    o = {**defaults(), **values}
    kind = o["controller"]
    weights = {w: o[f"weight_{w}"] for w in _WEIGHTS if o[f"weight_{w}"] is not None}
    if o["no_manipulability"]:
        weights["manipulability"] = 0.0
    qp = QpSettings(
        solver=o["solver"],
        weights=TaskWeights(**weights),
        wheel_torque_limit=o["wheel_torque_limit"] if kind == "qp" else None,
    )
    return Scenario(
        arm=o["arm"],
        ee=o["ee"],
        trajectory=o["trajectory"],
        speed=o["speed"],
        duration=o["duration"],
        estimator=EstimatorSettings(
            delay=o["delay"],
            smoothing=SmoothingSettings(window=o["window"], degree=o["degree"]),
            odometry=o["odometry"],
        ),
        controller=ControllerSettings(kind=kind, gains=Gains(o["omega_n"], o["zeta"]), qp=qp),
        plant=PlantSettings(
            kind=o["plant"] or ("full" if kind == "qp" else "reduced"), mass_scale=o["mass_scale"]
        ),
        faults=FaultSettings(
            link=MeasurementFaults(
                noise_std=o["noise"], drop_probability=o["drop"], seed=o["seed"]
            ),
            platform=PlatformFaults(
                wheel_torque_limit=o["wheel_torque_limit"] if kind == "paper" else None,
                stale_odometry=tuple(o["stale_odometry"]) if o["stale_odometry"] else None,
            ),
            hand_jump=tuple(o["hand_jump"]) if o["hand_jump"] else None,
        ),
    )
