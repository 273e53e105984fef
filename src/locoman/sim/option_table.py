"""The options of a run, declared once: name, type, default, help (no heavy imports).

``locoman simulate`` / ``reproduce`` declare their run options from :data:`OPTIONS` and a
sweep SPEC's keys are the same names, so both refuse the same bad values in the same words.
:func:`check_options` validates a mapping of option values (types, choices, lengths);
:func:`locoman.sim.scenario_options.scenario_from_options` turns one into a Scenario.

An option that names a kind (``plant``, ``controller``, ``operator``) takes its choices
from the kinds' registrations (:mod:`locoman.sim.kinds`); an option of a part (``friction``
is a plant's) is taken only by the kinds that list it among their options, and
:func:`check_accepted` refuses it elsewhere.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from locoman.errors import ParameterError, UnsupportedOptionError
from locoman.sim import kinds
from locoman.sim.kinds import CONTROLLER, OPERATOR, PLANT

SCENARIO, RUN, PHYSICS, FAULTS = "scenario", "run", "physics", "faults"
"""Option groups: what names the run (simulate only), how it runs, the operator and contact
physics, the faults it gets."""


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
    nargs: int | str | None = None
    """A fixed-length list of ``kind`` values, ``"*"`` a list of any length (``None``: a
    single value)."""
    metavar: tuple[str, ...] | str | None = None
    names_kind: str | None = None
    """The part whose kinds this option chooses among (its choices are their names)."""
    part: str | tuple[str, ...] | None = None
    """The part (or parts) whose kinds may accept this option (None: every run takes it);
    with several, the run takes it when the kind of any of them does."""
    field: str | None = None
    """Where the option lands in a :class:`~locoman.sim.scenario.Scenario`
    (``plant.contact.friction``): the library's check of a part's option reads it."""

    @property
    def flag(self) -> str:
        """Return the command-line spelling, ``--name-with-dashes``."""
        return "--" + self.name.replace("_", "-")

    def allowed(self) -> tuple[str, ...] | None:
        """Return the values the option takes (the registered kinds' names), or None."""
        return kinds.names(self.names_kind) if self.names_kind else self.choices

    def described(self) -> str:
        """Return the help text with what the registrations add: each kind's help, or the
        kinds that accept the option."""
        if self.names_kind:
            return f"{self.help}; {kinds.choices_help(self.names_kind)}"
        if self.part:
            takers = [f"{part}s: {', '.join(kinds.accepting(part, self.name)) or 'none'}"
                      for part in self.parts]  # fmt: skip
            return f"{self.help} ({'; '.join(takers)})"
        return self.help

    @property
    def parts(self) -> tuple[str, ...]:
        """Return the parts whose kinds may accept the option (none: every run takes it)."""
        if self.part is None:
            return ()
        return (self.part,) if isinstance(self.part, str) else tuple(self.part)

    def refused_by(self, chosen: Mapping[str, str]) -> str | None:
        """Return the part whose kind (``chosen``: part -> kind name) refuses the option,
        or None if the run takes it."""
        parts = self.parts
        if not parts or any(self.name in kinds.kind(p, chosen[p]).options for p in parts):
            return None
        return parts[0]


WEIGHTS = ("platform", "end_effector", "manipulability", "posture", "yaw_damping")
"""The QP's tasks with a cost weight (:class:`locoman.control.qp.TaskWeights`' fields)."""
WEIGHT_OPTIONS = tuple(f"weight_{w}" for w in WEIGHTS)

OPTIONS: tuple[Option, ...] = (
    Option("arm", str, "planar2", "arm name or URDF path", SCENARIO),
    Option("ee", str, None, "end-effector frame (required with a URDF path)", SCENARIO),
    Option("trajectory", str, "line",
           "line, slant, curve, PATH.csv or FILE.mcap:TOPIC (a bag's topic)", SCENARIO),
    Option("speed", float, 0.1, "speed of the built-in paths [m/s]", SCENARIO),
    Option("duration", float, None, "simulated time [s] (default 20)", SCENARIO),
    Option("controller", str, "paper", "the controller", SCENARIO, names_kind=CONTROLLER,
           field="controller.kind"),
    Option("solver", str, "daqp", "QP solver", SCENARIO, part=CONTROLLER,
           field="controller.qp.solver"),
    Option("no_manipulability", bool, False, "switch the QP's manipulability task off",
           SCENARIO, part=CONTROLLER, field="controller.qp.weights.manipulability"),
    *(Option(f"weight_{w}", float, None, f"QP cost weight of the {w.replace('_', '-')} task "
             "(default: the QP's)", SCENARIO, part=CONTROLLER,
             field=f"controller.qp.weights.{w}") for w in WEIGHTS),
    Option("scene", str, None,
           "the world's obstacles: a TOML file of [[obstacle]] tables, or a built-in world "
           "(pillar, doorway, table, crossing; docs/obstacles.md)",
           part=(CONTROLLER, PLANT), field="obstacles"),
    Option("delay", int, 5, "measurement delay [samples]"),
    Option("omega_n", float, 2.0, "natural frequency of the outer loop for P_r [rad/s]"),
    Option("zeta", float, 1.2, "damping ratio of the outer loop for P_r"),
    Option("odometry", str, "ideal",
           "the controller's pose: the ideal pose sensor, or dead reckoning from the wheels",
           choices=("ideal", "encoders")),
    Option("plant", str, None,
           "the plant (default: the first that fits the controller and the operator)",
           names_kind=PLANT, field="plant.kind"),
    Option("operator", str, "path", "what the operator's hand does", PHYSICS,
           names_kind=OPERATOR, field="plant.operator"),
    Option("operator_stiffness", float, 500.0, "the pull's stiffness [N/m]", PHYSICS,
           part=OPERATOR, field="plant.spring.stiffness"),
    Option("operator_damping", float, 20.0, "the pull's damping [N s/m]", PHYSICS,
           part=OPERATOR, field="plant.spring.damping"),
    Option("arm_damping", float, 0.0, "arm joint damping [N m s/rad]", PHYSICS, part=PLANT,
           field="plant.arm_damping"),
    Option("friction", float, 1.0, "wheel-floor friction mu", PHYSICS, part=PLANT,
           field="plant.contact.friction"),
    Option("physics_step", float, 0.001,
           "the physics engine's time step [s]; must divide the control period", PHYSICS,
           part=PLANT, field="plant.contact.timestep"),
    Option("platform_held", bool, False,
           "fix the platform where it starts: a fixed-base arm", PHYSICS, part=PLANT,
           field="plant.platform_held"),
    Option("mass_scale", float, 1.0,
           "scale the platform body's mass and inertia in the plant only (a model error)",
           part=PLANT, field="plant.mass_scale"),
    Option("window", int, 20, "smoothing window [samples]"),
    Option("degree", int, 2, "smoothing polynomial degree"),
    Option("noise", float, 0.0,
           "std of the measurement noise on the joints [rad] and odometry [m, rad]"),
    Option("drop", float, 0.0, "probability of losing a sample", FAULTS),
    Option("seed", int, 0, "seed of the noise and drops", FAULTS),
    Option("wheel_torque_limit", float, None,
           "the wheel motors' stall torque [N m] (full, mujoco; default: the robot's rating, "
           "docs/physics.md); the paper law's wheel torques are clipped to it", FAULTS),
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
    if kind is int and not -(2**63) <= value < 2**63:  # what a table's int64 column holds
        raise ParameterError(
            f"{where}{option.name} {value} is out of range: at most 2**63 - 1 in size",
            parameter=option.name,
        )
    allowed = option.allowed()
    if allowed is not None and value not in allowed:
        raise ParameterError(
            f"{where}{option.name} must be one of {', '.join(allowed)}, got {value!r}",
            parameter=option.name,
        )
    return float(value) if kind is float else value


def _kind_words(kind: type) -> str:
    return {bool: "true or false", int: "an integer", float: "a finite number"}.get(
        kind, "a string"
    )


def check_option(
    name: str, value: Any, where: str = "", options: Mapping[str, Option] | None = None
) -> Any:
    """Return ``value`` as option ``name`` takes it (ints as floats where a float is meant).

    ``where`` prefixes the message (e.g. the SPEC file and table); ``options`` are the
    options by name that are valid here (default: :data:`BY_NAME`, a run's).

    :raises ParameterError: ``name`` is not an option (the known ones are listed), or the
        value has the wrong type, is not one of the choices, or has the wrong length.
    """
    known = BY_NAME if options is None else options
    option = known.get(name)
    if option is None:
        raise ParameterError(
            f"{where}unknown option {name!r}; options are: {', '.join(known)}",
            parameter=name,
        )
    if value is None and option.default is None:
        return None
    if option.nargs is None:
        return _check_scalar(option, value, where)
    if option.nargs == "*" and not isinstance(value, (list, tuple)):
        raise ParameterError(
            f"{where}{name} must be a list of {_kind_words(option.kind)[2:]}s, got {value!r}",
            parameter=name,
        )
    fixed = option.nargs != "*"
    if fixed and not (isinstance(value, (list, tuple)) and len(value) == option.nargs):
        words = "numbers" if option.kind in (int, float) else f"{_kind_words(option.kind)[2:]}s"
        raise ParameterError(
            f"{where}{name} must be a list of {option.nargs} {words} "
            f"({', '.join(option.metavar or ())}), got {value!r}",
            parameter=name,
        )
    return [_check_scalar(option, v, where) for v in value]


def check_options(
    values: Mapping[str, Any], where: str = "", options: Mapping[str, Option] | None = None
) -> dict[str, Any]:
    """Return every option's value: the defaults updated with ``values``, each checked
    (``options`` as for :func:`check_option`)."""
    if options is None:
        checked = defaults()
    else:
        checked = {o.name: o.default for o in options.values()}
    for name, value in values.items():
        checked[name] = check_option(name, value, where, options)
    return checked


def _refuse(option: Option, part: str, name: str, where: str, what: str = "") -> None:
    takers = [f"the {p}s that take it: {', '.join(kinds.accepting(p, option.name))}"
              for p in option.parts if kinds.accepting(p, option.name)]  # fmt: skip
    instead = f"; {'; '.join(takers)}" if takers else ""
    raise UnsupportedOptionError(
        f"{where}{option.name}{what} is not supported by the {name} {part}{instead}",
        parameter=option.name, part=part, kind=name,
    )  # fmt: skip


def run_kinds(values: Mapping[str, Any]) -> dict[str, str]:
    """Return {part: kind name} of a run's option ``values`` (defaults where unset; the
    plant by :func:`locoman.sim.kinds.default_plant`)."""
    get = {**defaults(), **{k: v for k, v in values.items() if v is not None}}.get
    controller, operator = get("controller"), get("operator")
    plant = get("plant") or kinds.default_plant(controller, operator)
    return {PLANT: plant, CONTROLLER: controller, OPERATOR: operator}


def check_accepted(values: Mapping[str, Any], where: str = "", application=None) -> None:
    """Return None if every option given in ``values`` (those not None) is taken by the
    run's kinds: a part's option by the kind of that part, any option by ``application``
    (an :class:`~locoman.sim.kinds.ApplicationKind`, or None for a plain run).

    :raises UnsupportedOptionError: naming the option, the part and the kind.
    """
    given = [BY_NAME[k] for k, v in values.items() if v is not None and k in BY_NAME]
    if application is not None:
        for option in given:
            if option.name not in application.options:
                _refuse(option, kinds.APPLICATION, application.name, where)
    chosen = run_kinds(values)
    for option in given:
        part = option.refused_by(chosen)
        if part is not None:
            _refuse(option, part, chosen[part], where)


def _at(value: Any, field: str) -> Any:
    for attribute in field.split("."):
        value = getattr(value, attribute)
    return value


def check_scenario_accepted(scenario, default) -> None:
    """Return None if every part option that ``scenario`` sets away from ``default`` (the
    default Scenario) is taken by the scenario's kind of that part.

    :raises UnsupportedOptionError: naming the option, its value, the part and the kind.
    """
    chosen = {
        PLANT: scenario.plant.kind, CONTROLLER: scenario.controller.kind,
        OPERATOR: scenario.plant.operator,
    }  # fmt: skip
    for option in OPTIONS:
        part = option.refused_by(chosen)
        if part is None or option.field is None:
            continue
        value = _at(scenario, option.field)
        if value != _at(default, option.field):
            _refuse(option, part, chosen[part], "", f" ({option.field} = {value!r})")
