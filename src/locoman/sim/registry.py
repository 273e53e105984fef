"""The built-in plants, controllers and operators, each registered once, and the checks that
a scenario's kinds fit together.

A new plant or controller is one new module plus one :func:`register_plant` or
:func:`register_controller` call (see ``docs/architecture.md``).  The factories import
their module when called, so that reading the registrations (the command line's parser
does) imports no numerical library.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from locoman.errors import ParameterError

from . import kinds
from .kinds import ControllerKind, OperatorKind, PlantKind, register

Factory = Callable[[Any, Any, Any], Any]
"""factory(scenario, robot, reference) -> the plant or the controller."""


def register_plant(
    name: str,
    factory: Factory,
    *,
    help: str = "",
    options: Iterable[str] = (),
    arm_motors: bool = False,
    contact: bool = False,
    accelerations: bool = False,
) -> PlantKind:
    """Make plant ``name`` available to scenarios; return its registration
    (the capabilities are :class:`~locoman.sim.kinds.PlantKind`'s fields)."""
    kind = PlantKind(
        name, factory, help, options=frozenset(options), arm_motors=arm_motors,
        contact=contact, accelerations=accelerations,
    )  # fmt: skip
    register(kind)
    return kind


def register_controller(
    name: str,
    factory: Factory,
    *,
    help: str = "",
    settings: str = "controller",
    options: Iterable[str] = (),
    drives_arm: bool = False,
    tracks_target: bool = False,
    avoids_obstacles: bool = False,
    enforces_limits: bool = False,
    describe: Callable[[Any, Any], dict] | None = None,
) -> ControllerKind:
    """Make controller ``name`` available to scenarios; return its registration
    (the capabilities are :class:`~locoman.sim.kinds.ControllerKind`'s fields)."""
    kind = ControllerKind(
        name, factory, help, settings, frozenset(options), drives_arm, tracks_target,
        avoids_obstacles, enforces_limits, describe,
    )  # fmt: skip
    register(kind)
    return kind


def check_kinds(scenario) -> None:
    """Return None if the scenario's plant, controller and operator exist and fit together,
    and every option it sets is taken by the kind it belongs to.

    :raises ParameterError: an unknown kind (the known ones listed), kinds that do not
        fit (the plants that would), an option a kind does not take (named).
    """
    from locoman.sim.option_table import check_scenario_accepted

    plant = kinds.plant_kind(scenario.plant.kind)
    controller = kinds.controller_kind(scenario.controller.kind)
    operator = kinds.operator_kind(scenario.plant.operator)
    why = kinds.misfit(plant, controller, operator)
    if why is not None:
        fits = kinds.fitting_plants(controller.name, operator.name)
        instead = f"; use the {' or '.join(fits)} plant" if fits else ""
        raise ParameterError(
            f"{why}: the {controller.name} controller cannot run on the {plant.name} plant "
            f"with the {operator.name} operator{instead}"
        )
    check_scenario_accepted(scenario, type(scenario)())  # its defaults


def make_plant(scenario, robot, reference):
    """Return the plant the scenario names (see :func:`check_kinds`)."""
    check_kinds(scenario)
    return kinds.plant_kind(scenario.plant.kind).factory(scenario, robot, reference)


def make_controller(scenario, robot, reference):
    """Return the controller the scenario names (see :func:`check_kinds`)."""
    check_kinds(scenario)
    return kinds.controller_kind(scenario.controller.kind).factory(scenario, robot, reference)


def _pulls(scenario) -> bool:
    return kinds.operator_kind(scenario.plant.operator).pulls


def _reduced(scenario, robot, reference):
    from locoman.sim.plants.reduced_plant import ReducedPlant

    p = scenario.plant
    return ReducedPlant(robot, reference.arm_configuration, p.substeps, p.mass_scale)


def _full(scenario, robot, reference):
    from locoman.sim.plants.full_plant import FullPlant
    from locoman.sim.plants.motors import motor_ratings

    p = scenario.plant
    spring = p.spring if _pulls(scenario) else None
    ratings = motor_ratings(robot, p.wheel_torque_limit)
    return FullPlant(robot, p.substeps, p.mass_scale, spring, p.arm_damping, ratings)


def _mujoco(scenario, robot, reference):
    from locoman.sim.plants.motors import motor_ratings
    from locoman.sim.plants.mujoco_obstacles import ObstacleScene
    from locoman.sim.plants.mujoco_plant import MujocoPlant

    p = scenario.plant
    scene = (ObstacleScene(scenario.obstacles, robot),) if scenario.obstacles else ()
    return MujocoPlant(
        robot, p.contact, scenario.loop.period, p.operator, p.spring, p.arm_damping,
        p.platform_held, scene, ratings=motor_ratings(robot, p.wheel_torque_limit),
        mass_scale=p.mass_scale,
    )  # fmt: skip


def _paper(scenario, robot, reference):
    from locoman.control.free_mode import FreeModeArm
    from locoman.control.paper_controller import PaperController
    from locoman.model.reference import check_turn_rate

    check_turn_rate(robot, reference.position_platform, scenario.speed)
    free_arm = FreeModeArm(robot, reference.arm_configuration) if _pulls(scenario) else None
    return PaperController(
        robot, reference, scenario.controller, scenario.estimator, scenario.loop.period,
        scenario.faults.link, free_arm=free_arm,
    )  # fmt: skip


def _qp(scenario, robot, reference):
    from dataclasses import replace

    from locoman.control.qp_controller import QpController
    from locoman.model.reference import MAX_TURN_RATE, sideways_turn_rate

    settings = scenario.controller
    sideways = sideways_turn_rate(robot, reference.position_platform, scenario.speed)
    if sideways > MAX_TURN_RATE:
        # P_r's task would spin the platform (as the paper's law would): the end effector's
        # task alone drives the robot, and the yaw task turns the platform with the path
        weights = settings.qp.weights
        weights = replace(weights, platform=0.0, yaw_damping=max(weights.yaw_damping, 1.0))
        settings = replace(settings, qp=replace(settings.qp, weights=weights))
    settings = replace(settings, qp=rated_wheels(settings.qp, robot, scenario.plant))
    return QpController(
        robot, reference, settings, scenario.estimator, scenario.loop.period,
        scenario.faults.link, scenario.obstacles, told_target=not _pulls(scenario),
        turn_with_path=sideways > MAX_TURN_RATE,
    )  # fmt: skip


def rated_wheels(qp, robot, plant):
    """Return the QP settings ``qp`` with the wheel torque bound of the plant's wheel motors
    when none is set.

    Every plant the QP drives has motors (it needs arm motors); a QP that is not told their
    stall torque asks for what they cannot give (hundreds of N m for a step of the hand),
    and the motors deliver only their line: the wheels spin against the floor while the
    arm moves as if they had not.
    """
    from dataclasses import replace

    from locoman.sim.plants.motors import motor_ratings

    if qp.wheel_torque_limit is not None:
        return qp
    stall = motor_ratings(robot, plant.wheel_torque_limit).stall_torque[:2]
    return replace(qp, wheel_torque_limit=float(stall.min()))


def _describe_qp(scenario, controller) -> dict:
    qp = scenario.controller.qp
    return {"solver": qp.solver, "native": qp.native, "weights": controller.qp.weights()}


_QP_OPTIONS = (
    "scene", "solver", "no_manipulability", "weight_platform", "weight_end_effector",
    "weight_manipulability", "weight_posture", "weight_yaw_damping",
)  # fmt: skip

register_plant(
    "reduced", _reduced, options=("mass_scale",), accelerations=True,
    help="the paper's platform dynamics with the passive arm (it follows the hand exactly)",
)  # fmt: skip
register_plant(
    "full", _full, options=("mass_scale", "arm_damping"), arm_motors=True, accelerations=True,
    help="platform + arm under their full constrained dynamics",
)  # fmt: skip
register_plant(
    "mujoco", _mujoco, arm_motors=True, contact=True,
    options=("mass_scale", "arm_damping", "friction", "physics_step", "platform_held", "scene"),
    help="platform + arm in MuJoCo, wheels and casters on a floor (contact, slip)",
)  # fmt: skip
register_controller(
    "paper", _paper, options=("scene",),  # it does not avoid obstacles: its run is scored
    help="the decoupled law of the paper, the arm passive (wheels only)",
)  # fmt: skip
register_controller(
    "qp", _qp, settings="controller.qp", options=_QP_OPTIONS, drives_arm=True,
    tracks_target=True, avoids_obstacles=True, enforces_limits=True, describe=_describe_qp,
    help="the whole-body QP (wheels and arm; the end effector follows the hand)",
)  # fmt: skip
register(OperatorKind("path", "the hand is a target the arm's tip is guided along"))
register(
    OperatorKind(
        "pull", "the hand drags the arm's end point through a spring-damper, the arm "
        "compensating gravity only", settings="plant.spring", pulls=True,
        options=frozenset({"operator_stiffness", "operator_damping"}),
    )
)  # fmt: skip
