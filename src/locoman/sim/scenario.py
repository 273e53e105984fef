"""A run as a value: :class:`Scenario` (frozen, validated), built into parts and run.

The CLI, the notebooks, the controller comparison and the sweeps all build a
:class:`Scenario`; variants are ``dataclasses.replace``.  :func:`run` loads the robot,
finds the reference point, makes the path, the plant, the controller and the operator
(each from its registration, :mod:`locoman.sim.kinds`), wires them into the one loop and
returns the record.  Every check happens in :func:`build`, before any work: the kinds and
the options they take, the faults and the estimator against the run's length, the memory,
and whether the arm can follow the path at all (reach and speed).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from locoman.control.measurement import MeasurementFaults
from locoman.control.settings import ControllerSettings, EstimatorSettings
from locoman.errors import ParameterError
from locoman.model.obstacles import Obstacle
from locoman.model.reference import ReferencePoint, reference_point
from locoman.model.robot import MobileManipulator, load_robot
from locoman.sim.plants.mujoco_model import ContactSettings

from . import kinds
from .clearance import check_start_clearance
from .diagnostics import Diagnostics
from .faults import Actuators, FaultLog, FaultySensors, HandJerk, PlatformFaults
from .feasibility import check_feasible, start_of_path
from .loop import Loop
from .operator import PathOperator
from .operator_spring import OperatorSpring
from .paths import OperatorPath, make_path
from .registry import check_kinds
from .results import finish
from .run_checks import check_scenario_run


@dataclass(frozen=True)
class LoopSettings:
    """The loop's clock."""

    period: float = 0.01
    """Control period T [s] (section 5)."""

    def __post_init__(self) -> None:
        if not (isinstance(self.period, (int, float)) and math.isfinite(self.period)):
            raise ParameterError(f"control period must be > 0 s, got {self.period!r}")
        if self.period <= 0.0:
            raise ParameterError(f"control period must be > 0 s, got {self.period!r}")


@dataclass(frozen=True)
class PlantSettings:
    """Which plant runs, with its parameters."""

    kind: str = "reduced"
    """The plant's registered name (:func:`locoman.sim.kinds.names`)."""
    substeps: int = 2
    """Integrator steps per control period (RK4, 5 ms each by default)."""
    mass_scale: float = 1.0
    """Factor on the platform body's mass and inertia in the plant only: a model error."""
    operator: str = "path"
    """What the operator's hand does: a registered operator's name (the hand a target, or
    dragging the guided point through ``spring``)."""
    spring: OperatorSpring = field(default_factory=OperatorSpring)
    """The pulling operator's stiffness and damping."""
    arm_damping: float = 0.0
    """Viscous damping of each arm joint [N m s/rad] (full and mujoco plants)."""
    contact: ContactSettings = field(default_factory=ContactSettings)
    """The mujoco plant's friction mu, physics step and contact parameters."""
    platform_held: bool = False
    """The mujoco plant's platform fixed where it starts (a fixed-base arm)."""
    wheel_torque_limit: float | None = None
    """Stall torque of the wheel motors [N m] (full and mujoco plants); None: the robot's
    rating (:func:`~locoman.sim.plants.motors.motor_ratings`)."""

    def __post_init__(self) -> None:
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ParameterError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if not (math.isfinite(self.mass_scale) and self.mass_scale > 0.0):
            raise ParameterError(f"mass_scale must be a finite number > 0, got {self.mass_scale!r}")
        if not (math.isfinite(self.arm_damping) and self.arm_damping >= 0.0):
            raise ParameterError(
                f"arm damping must be finite and >= 0 N m s/rad, got {self.arm_damping!r}"
            )
        limit = self.wheel_torque_limit
        if limit is not None and not (math.isfinite(limit) and limit > 0.0):
            raise ParameterError(f"wheel_torque_limit must be > 0 N m, got {limit!r}")


@dataclass(frozen=True)
class FaultSettings:
    """Faults a run is put through (the defaults inject none); logged in ``metrics.json``."""

    link: MeasurementFaults = field(default_factory=MeasurementFaults)
    """The measurement link to the platform's controller: dropped samples, noise."""
    platform: PlatformFaults = field(default_factory=PlatformFaults)
    """Wheel-torque saturation and stale odometry."""
    hand_jump: tuple[float, float, float] | None = None
    """(time [s], dx [m], dy [m]): the operator's hand jumps at ``time``."""


@dataclass(frozen=True)
class Scenario:
    """One run: robot, path, controller, plant, estimator, faults (SI units)."""

    arm: str = "planar2"
    """An arm name (``locoman info``) or an arm URDF path, mounted on the LABMATE."""
    ee: str | None = None
    """End-effector frame (default: the arm's)."""
    trajectory: str = "line"
    """line, slant, curve, or the path of a CSV file (t, x, y[, z])."""
    speed: float = 0.1
    """Speed of the built-in paths [m/s]."""
    duration: float | None = None
    """Simulated time [s]; None: the path's (20 s for the built-in paths)."""
    loop: LoopSettings = field(default_factory=LoopSettings)
    estimator: EstimatorSettings = field(default_factory=EstimatorSettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    plant: PlantSettings = field(default_factory=PlantSettings)
    faults: FaultSettings = field(default_factory=FaultSettings)
    obstacles: tuple[Obstacle, ...] = ()
    """The world's obstacles (:mod:`locoman.model.obstacles`); the QP keeps away from them."""

    def __post_init__(self) -> None:
        if not all(isinstance(o, Obstacle) for o in self.obstacles):
            raise ParameterError(f"obstacles must be Obstacle values, got {self.obstacles!r}")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        if not (math.isfinite(self.speed) and self.speed > 0.0):
            raise ParameterError(f"speed must be a finite number > 0 m/s, got {self.speed!r}")
        if self.duration is not None and not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ParameterError(f"duration must be > 0 s, got {self.duration!r}")

    @property
    def tip_frame(self) -> str:
        """The frame the operator's path is for: ``ee``, the end effector, for a controller
        that tracks the operator's target, else ``guided``, the guided point."""
        tracks = kinds.controller_kind(self.controller.kind).tracks_target
        return "ee" if tracks else "guided"

    def tip_frame_id(self, robot: MobileManipulator) -> int:
        """Return the id of :attr:`tip_frame` in ``robot``'s model."""
        return robot.ee_frame_id if self.tip_frame == "ee" else robot.guided_frame_id


@dataclass
class Parts:
    """A scenario built: the robot, its reference point, the path and the wired loop."""

    scenario: Scenario
    robot: MobileManipulator
    reference: ReferencePoint
    path: OperatorPath
    loop: Loop
    initial: np.ndarray


def build(
    scenario: Scenario,
    *,
    robot: MobileManipulator | None = None,
    reference: ReferencePoint | None = None,
    path: OperatorPath | None = None,
    record: bool = True,
) -> Parts:
    """Return the scenario's parts, ready to run; every check happens here, before any work.

    ``robot``, ``reference`` and ``path`` replace what the scenario names (a robot already
    loaded, a custom path object); ``record`` False: the run keeps a summary only, so
    its length is not bounded by the memory a full record would take.

    :raises LocomanError: a kind, an option, a fault, the path or the memory (named).
    """
    check_kinds(scenario)
    robot = robot or load_robot(scenario.arm, ee=scenario.ee)
    reference = reference or reference_point(robot)
    check_start_clearance(scenario, robot, reference)
    period = scenario.loop.period
    if path is None:
        start = start_of_path(robot, reference, scenario.tip_frame)
        path = make_path(scenario.trajectory, start, scenario.speed, scenario.duration or 20.0)
    duration = path.duration if scenario.duration is None else scenario.duration
    check_scenario_run(scenario, duration, record)
    check_feasible(scenario, robot, reference, path, duration)
    if scenario.faults.hand_jump is not None:
        at, dx, dy = scenario.faults.hand_jump
        path = HandJerk(path, at, np.array([dx, dy, 0.0]))
    steps = int(round(duration / period)) + 1
    plant_kind = kinds.plant_kind(scenario.plant.kind)
    plant = plant_kind.factory(scenario, robot, reference)
    controller = kinds.controller_kind(scenario.controller.kind).factory(scenario, robot, reference)
    log = FaultLog(period)
    loop = Loop(
        plant=plant,
        controller=controller,
        operator=PathOperator(path, period),
        diagnostics=Diagnostics(
            robot,
            reference,
            scenario.tip_frame_id(robot),
            plant.accelerations if plant_kind.accelerations else None,
        ),  # fmt: skip
        sensors=FaultySensors(scenario.faults.platform, log),
        actuators=Actuators(scenario.faults.platform, log),
        log=log,
        period=period,
        steps=steps,
    )
    initial = np.zeros(robot.model.nv)
    initial[robot.arm_v] = reference.arm_configuration
    return Parts(scenario, robot, reference, path, loop, initial)


def run(
    scenario: Scenario | Parts,
    *,
    robot: MobileManipulator | None = None,
    reference: ReferencePoint | None = None,
    path: OperatorPath | None = None,
    summary_only: bool = False,
    progress: Callable[[float], None] | None = None,
):
    """Return the record of one run: a :class:`~locoman.sim.record.SimulationResult`, or with
    ``summary_only`` a :class:`~locoman.sim.record.RunSummary` (flat memory, for soak runs).

    The platform starts at rest at the origin heading +X with the arm at its preferred
    configuration.
    """
    parts = scenario if isinstance(scenario, Parts) else build(
        scenario, robot=robot, reference=reference, path=path, record=not summary_only
    )  # fmt: skip
    return finish(parts, summary_only, progress)
