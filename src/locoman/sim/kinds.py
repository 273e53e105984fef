"""The kinds a run can name, each declared once with what it accepts and what it provides.

A *kind* is a plant, a controller, an operator or an application.  Its registration
(:class:`PlantKind`, :class:`ControllerKind`, :class:`OperatorKind`,
:class:`ApplicationKind`) carries its name, a one-line help, the part of the
:class:`~locoman.sim.scenario.Scenario` that holds its own settings, the run options it
accepts (names of :data:`locoman.sim.option_table.OPTIONS`) and its capabilities.
Everything else is derived from these registrations: the command line's choices and help,
the option table's choices, the refusals of an option a kind does not take, which plant
and controller fit together, and the default plant of a run.

This module imports no numerical library: the command line's parser reads it.  The
built-in plants, controllers and operators are registered by :mod:`locoman.sim.registry`,
which the package :mod:`locoman.sim` imports; applications are found through the entry-point group
``locoman.applications`` (``name = "module:ATTRIBUTE"``, an :class:`ApplicationKind`),
loaded on the first look-up too, so that the library never imports an application.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any

from locoman.errors import ParameterError

PLANT, CONTROLLER, OPERATOR, APPLICATION = "plant", "controller", "operator", "application"
"""The parts a kind can be of (a run option of a part is taken only by the kinds that
accept it)."""

ENTRY_POINTS = "locoman.applications"
"""The entry-point group that lists the applications."""


@dataclass(frozen=True)
class PlantKind:
    """A plant: the physics of the robot.

    ``factory(scenario, robot, reference)`` returns the plant (a
    :class:`~locoman.sim.plants.plant.Plant`).
    """

    name: str
    factory: Callable[..., Any]
    help: str
    settings: str = "plant"
    """The part of the Scenario the plant reads (``plant``: :class:`PlantSettings`)."""
    options: frozenset[str] = frozenset()
    """The plant options it accepts (``mass_scale``, ``friction``, ...)."""
    arm_motors: bool = False
    """The arm moves under torques only (someone must hold it: the controller or the
    operator); False: the arm is kinematic, it follows the operator's hand exactly."""
    contact: bool = False
    """It simulates contact with the floor: wheels slip, forces are measured."""
    accelerations: bool = False
    """It has ``accelerations(theta, nu, torques)`` (rows = samples): the record's
    ``output_acceleration`` (NaN for a plant without)."""


@dataclass(frozen=True)
class ControllerKind:
    """A controller: measurements in, torques out.

    ``factory(scenario, robot, reference)`` returns the controller (a
    :class:`~locoman.control.command.Controller`).
    """

    name: str
    factory: Callable[..., Any]
    help: str
    settings: str = "controller"
    """The part of the Scenario that holds its own settings (e.g. ``controller.qp``)."""
    options: frozenset[str] = frozenset()
    """The controller options it accepts (``solver``, the QP's weights, ...)."""
    drives_arm: bool = False
    """It commands the arm's joints (the plant must have arm motors); False: the arm is
    the operator's (its torques are zero or compensate gravity)."""
    tracks_target: bool = False
    """It uses the operator's target (the hand): the path is for the end effector; False:
    the path is for the guided point, which the controller only measures."""
    avoids_obstacles: bool = False
    """It keeps the robot away from the scenario's obstacles (by the QP's collision margin);
    False: obstacles only score its run."""
    enforces_limits: bool = False
    """It keeps the wheels within the torque and speed limits of ``controller.qp`` itself
    (a wheel torque limit is its constraint, not a saturation of the actuators; the run
    checks the speed limit)."""
    describe: Callable[[Any, Any], dict] | None = None
    """``describe(scenario, controller)`` returns what the run's ``info`` tells of it."""


@dataclass(frozen=True)
class OperatorKind:
    """What the operator does with the hand."""

    name: str
    help: str
    settings: str | None = None
    """The part of the Scenario that holds its own settings (e.g. ``plant.spring``)."""
    options: frozenset[str] = frozenset()
    """The operator options it accepts (``operator_stiffness``, ...)."""
    pulls: bool = False
    """The hand drags the arm's end point (a force): the plant's arm must have motors,
    and the arm is held by the hand; False: the hand is a target only."""


@dataclass(frozen=True)
class ApplicationKind:
    """An application: a command of its own built on the library's loop.

    ``add_arguments(parser)`` declares its command line and ``command(args)`` runs it
    (returning the exit status); ``run_options(options)`` runs it from a mapping of
    option values (a sweep's row) and returns its metrics.
    """

    name: str
    help: str
    add_arguments: Callable[[Any], None]
    command: Callable[[Any], int]
    settings: str | None = None
    """The settings type of a run, ``module:Name`` (documentation and look-up)."""
    options: tuple[str, ...] = ()
    """The run options of :data:`locoman.sim.option_table.OPTIONS` it accepts."""
    run_options: Callable[[Mapping[str, Any]], Mapping[str, Any]] | None = None
    sweep: str | None = None
    """What a sweep needs of it, ``module:NAME`` of a
    :class:`~locoman.sweep.applications.SweepApplication` (its options and metrics as a
    SPEC's keys and a table's columns); None: it cannot be swept."""


@dataclass
class _Registry:
    plants: dict[str, PlantKind] = field(default_factory=dict)
    controllers: dict[str, ControllerKind] = field(default_factory=dict)
    operators: dict[str, OperatorKind] = field(default_factory=dict)
    applications: dict[str, ApplicationKind] = field(default_factory=dict)
    applications_loaded: bool = False


_REGISTRY = _Registry()


def register(kind: PlantKind | ControllerKind | OperatorKind | ApplicationKind) -> None:
    """Make ``kind`` available by its name (a second registration of a name replaces it).

    :raises ParameterError: the name is empty or not a lower-case identifier.
    """
    if not (kind.name and kind.name.replace("_", "a").isalnum() and kind.name.islower()):
        raise ParameterError(f"a kind's name must be a lower-case word, got {kind.name!r}")
    _table(_part_of(kind))[kind.name] = kind


def unregister(part: str, name: str) -> None:
    """Remove kind ``name`` of ``part`` (a test's or a notebook's temporary kind)."""
    _table(part).pop(name, None)


def _part_of(kind) -> str:
    return {
        PlantKind: PLANT, ControllerKind: CONTROLLER, OperatorKind: OPERATOR,
        ApplicationKind: APPLICATION,
    }[type(kind)]  # fmt: skip


def _table(part: str) -> dict:
    if part == APPLICATION:
        _load_applications()
        return _REGISTRY.applications
    tables = {
        PLANT: _REGISTRY.plants, CONTROLLER: _REGISTRY.controllers,
        OPERATOR: _REGISTRY.operators,
    }  # fmt: skip
    return tables[part]


def _load_applications() -> None:
    if _REGISTRY.applications_loaded:
        return
    _REGISTRY.applications_loaded = True
    for point in entry_points(group=ENTRY_POINTS):
        if point.name not in _REGISTRY.applications:
            kind = point.load()
            if not isinstance(kind, ApplicationKind) or kind.name != point.name:
                raise ParameterError(
                    f"entry point {point.name} = {point.value!r} of {ENTRY_POINTS} is not "
                    f"the ApplicationKind named {point.name!r}"
                )
            _REGISTRY.applications[kind.name] = kind


def names(part: str) -> tuple[str, ...]:
    """Return the names of every kind of ``part``, in registration order."""
    return tuple(_table(part))


def kinds(part: str) -> tuple:
    """Return every kind of ``part``, in registration order."""
    return tuple(_table(part).values())


def kind(part: str, name: str):
    """Return the kind ``name`` of ``part``.

    :raises ParameterError: no such kind (the known ones are listed).
    """
    table = _table(part)
    if name not in table:
        raise ParameterError(
            f"unknown {part} {name!r}; the {part}s are: {', '.join(table)}", parameter=part
        )
    return table[name]


def plant_kind(name: str) -> PlantKind:
    """Return the registration of plant ``name`` (see :func:`kind`)."""
    return kind(PLANT, name)


def controller_kind(name: str) -> ControllerKind:
    """Return the registration of controller ``name`` (see :func:`kind`)."""
    return kind(CONTROLLER, name)


def operator_kind(name: str) -> OperatorKind:
    """Return the registration of operator ``name`` (see :func:`kind`)."""
    return kind(OPERATOR, name)


def application(name: str) -> ApplicationKind:
    """Return the registration of application ``name`` (see :func:`kind`)."""
    return kind(APPLICATION, name)


def misfit(plant: PlantKind, controller: ControllerKind, operator: OperatorKind) -> str | None:
    """Return why the three kinds cannot run together, or None if they can."""
    if controller.drives_arm and not plant.arm_motors:
        return (
            f"the {controller.name} controller drives the arm's joints, but the {plant.name} "
            "plant's arm is kinematic (it follows the hand exactly)"
        )
    if operator.pulls and not plant.arm_motors:
        return (
            f"the {plant.name} plant's arm is kinematic (it follows the hand exactly), so "
            f"the {operator.name} operator cannot drag it"
        )
    if plant.arm_motors and not (controller.drives_arm or operator.pulls):
        return (
            f"the {controller.name} controller leaves the arm to the operator, and the "
            f"{plant.name} plant's arm is torque-driven: with the {operator.name} operator "
            "nothing would hold it"
        )
    return None


def fitting_plants(controller: str, operator: str) -> tuple[str, ...]:
    """Return the plants that can run ``controller`` with ``operator``, in registration order."""
    c, o = controller_kind(controller), operator_kind(operator)
    return tuple(p.name for p in kinds(PLANT) if misfit(p, c, o) is None)


def default_plant(controller: str, operator: str) -> str:
    """Return a run's plant when none is named: the first registered one that fits.

    :raises ParameterError: no registered plant fits the controller and the operator.
    """
    fits = fitting_plants(controller, operator)
    if not fits:
        raise ParameterError(
            f"no plant can run the {controller} controller with the {operator} operator"
        )
    return fits[0]


def accepting(part: str, option: str) -> tuple[str, ...]:
    """Return the kinds of ``part`` that accept run option ``option``."""
    return tuple(k.name for k in kinds(part) if option in k.options)


def choices_help(part: str) -> str:
    """Return ``name: help; ...`` of every kind of ``part`` (command-line help)."""
    return "; ".join(f"{k.name}: {k.help}" for k in kinds(part))
