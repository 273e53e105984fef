r"""The paper's third application: two mobile manipulators carry one object, master and slave.

Section 1: "when two mobile manipulators transport a large object with one being the
master and the other being slave, this algorithm can be used to control the slave
mobile manipulator to support the object and follow the motion of the master."

- The **master** is the paper's setting: the operator pulls its hand along one of the
  paper's paths through the spring-damper of
  :class:`~locoman.sim.operator_spring.OperatorSpring`, and its platform runs the
  paper's law (:class:`~locoman.control.paper_controller.PaperController`) on its own
  late, smoothed joint readings.
- The **slave** never hears the path (its controller is handed an operator action
  with no position).  Its arm is compliant: gravity compensation plus half the
  object's weight, zero desired internal force
  (:class:`~locoman.applications.carry.load_share.LoadShareCompensation`); its platform is one of
  :data:`SLAVE_PLATFORMS`.  That the object drags its hand is the only coupling.
- Both hands are welded to the object's ends (:mod:`locoman.applications.carry.world`).  The
  robots start as mirror images about the path's mean direction, the object across
  it: for the line path (towards +Y) they face each other along X.

Each robot has its own :class:`~locoman.model.robot.MobileManipulator` (its own
Pinocchio model) and each controller its own Pinocchio data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from locoman.applications.carry.avoiding import platform_controller
from locoman.applications.carry.clearance import PairClearance, check_start_clearance
from locoman.applications.carry.load_share import LoadShareCompensation
from locoman.applications.carry.parking_brake import BRAKE_TORQUE, ParkingBrake
from locoman.applications.carry.world import (
    ROBOT_CHANNELS,
    ROLES,
    CarriedObject,
    CarryWorld,
    Grip,
)
from locoman.control.signals import OperatorAction
from locoman.errors import ParameterError
from locoman.model.reference import ReferencePoint, reference_point
from locoman.model.robot import MobileManipulator, load_robot
from locoman.model.workspace import platform_top_speed
from locoman.sim.diagnostics import Diagnostics
from locoman.sim.faults import Actuators, FaultLog, FaultySensors, HandJerk
from locoman.sim.loop import Loop, WorldLoop
from locoman.sim.operator import PathOperator
from locoman.sim.paths import OperatorPath, make_path
from locoman.sim.plants.motors import motor_ratings
from locoman.sim.run_length import check_run_length
from locoman.sim.scenario import PlantSettings, Scenario, start_of_path

CARRY_PATHS = ("line", "slant", "curve")
SLAVE_PLATFORMS = ("held", "fixed_velocity", "paper")
"""held: wheels braked where they start; fixed_velocity: the paper's law drives the slave's
reference point P_r at one fixed velocity, the path's mean velocity (start to end), told in
advance; paper: the paper's law on the slave's own late, smoothed arm readings."""
CONTROLLERS = ("paper", "qp")
"""paper: the paper's law on each platform; qp: the law through the whole-body QP's
collision limit (:mod:`locoman.applications.carry.avoiding`)."""
CLEARANCE = 0.10
"""Smallest distance between the two robots' collision geometries at the start [m]."""
MAX_LENGTH = 3.0
"""Longest object [m]: the range this application is set up and tested for."""


BARRIER_RATE = 1.0
"""The collision limit's rate a [1/s] for carrying robots: the partner moves on its own and
the platforms cannot step aside, so the barrier starts braking earlier than a single
robot's (3 1/s); measured on the curve with a 1.0 m bar at 0.2 m/s: 63 mm kept at 1 1/s,
38 mm at 3 1/s (margin 50 mm)."""


def with_carry_barrier(scenario: Scenario) -> Scenario:
    """Return ``scenario`` with the collision limit's rate of carrying robots."""
    qp = scenario.controller.qp
    qp = replace(qp, collision=replace(qp.collision, rate=BARRIER_RATE))
    return replace(scenario, controller=replace(scenario.controller, qp=qp))


def _carry_defaults() -> Scenario:
    return with_carry_barrier(Scenario(
        arm="puma", trajectory="line", duration=20.0,
        plant=PlantSettings(kind="mujoco", operator="pull", arm_damping=2.0),
    ))  # fmt: skip


@dataclass(frozen=True)
class CarryScenario:
    """One carrying run (SI units): the master's run as a :class:`Scenario` and the rest.

    ``scenario`` names the master's arm (``arm``, ``ee``), the path (``trajectory``: one of
    :data:`CARRY_PATHS`), its speed and duration, the period, both robots' estimator and
    controller settings (delay, smoothing, gains), the link and platform faults, and the
    world's physics (``plant.contact``, ``plant.arm_damping`` on every arm joint of both
    robots, ``plant.spring`` the operator's hold on the master).
    """

    scenario: Scenario = field(default_factory=_carry_defaults)
    slave_arm: str = "puma"
    """The slave's arm (an arm with a URDF file: puma, planar2, or a path)."""
    slave_ee: str | None = None
    """The slave's end-effector frame (default: its arm's)."""
    obj: CarriedObject = field(default_factory=CarriedObject)
    slave: str = "paper"
    """The slave's platform: one of :data:`SLAVE_PLATFORMS`."""
    grip: Grip = field(default_factory=Grip)

    def __post_init__(self) -> None:
        s = self.scenario
        if s.trajectory not in CARRY_PATHS:
            raise ParameterError(
                f"unknown path {s.trajectory!r}; choose one of {', '.join(CARRY_PATHS)}"
            )
        if self.slave not in SLAVE_PLATFORMS:
            raise ParameterError(
                f"unknown slave platform {self.slave!r}; choose one of {', '.join(SLAVE_PLATFORMS)}"
            )
        _refuse_unsupported(s)
        if not self.obj.length <= MAX_LENGTH:
            raise ParameterError(
                f"the object is {self.obj.length} m long; this application carries objects up "
                f"to {MAX_LENGTH} m: choose a shorter one"
            )

    def varied(self, **changes) -> CarryScenario:
        """Return this scenario with ``changes``: a field of :class:`CarryScenario` or of its
        :class:`Scenario` (``trajectory``, ``speed``, ``duration``, ``estimator``...)."""
        own = {k: v for k, v in changes.items() if k in _OWN_FIELDS}
        run = {k: v for k, v in changes.items() if k not in _OWN_FIELDS}
        return replace(self, scenario=replace(self.scenario, **run), **own)

    @property
    def arms(self) -> tuple[str, str]:
        """Return the master's and the slave's arm."""
        return (self.scenario.arm, self.slave_arm)

    @property
    def duration(self) -> float:
        """Return the simulated time [s] (the scenario's, 20 s by default)."""
        return 20.0 if self.scenario.duration is None else self.scenario.duration


_OWN_FIELDS = ("scenario", "slave_arm", "slave_ee", "obj", "slave", "grip")


def _refuse_unsupported(s: Scenario) -> None:
    """Refuse the settings a carrying run cannot honour, naming each and the fix."""
    refusals = {
        "plant kind": (
            s.plant.kind,
            "mujoco",
            "the two robots and the object share one MuJoCo world",
        ),
        "controller kind": (
            s.controller.kind,
            CONTROLLERS,
            "a platform runs the paper's law, alone or through the collision limit",
        ),
        "operator": (s.plant.operator, "pull", "the operator pulls the master's guided point"),
        "mass scale": (s.plant.mass_scale, 1.0, "the MuJoCo world has no mass-scale model error"),
        "platform held": (s.plant.platform_held, False, "both platforms must move"),
    }
    for name, (value, allowed, why) in refusals.items():
        if value not in (allowed if isinstance(allowed, tuple) else (allowed,)):
            raise ParameterError(
                f"a carrying run takes {name} {allowed!r} only ({why}), got {value!r}"
            )


@dataclass
class CarryParts:
    """A carrying scenario built: both robots, the world, the one loop wired, the path."""

    scenario: CarryScenario
    robots: tuple[MobileManipulator, MobileManipulator]
    references: tuple[ReferencePoint, ReferencePoint]
    world: CarryWorld
    loop: WorldLoop
    path: OperatorPath
    initial: tuple[np.ndarray, np.ndarray]

    @property
    def controllers(self) -> tuple:
        """Return the master's and the slave's controller."""
        return tuple(robot.controller for robot in self.loop.robots)


def _planar_rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def layout(
    robots: tuple[MobileManipulator, MobileManipulator],
    references: tuple[ReferencePoint, ReferencePoint],
    path: OperatorPath,
    length: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Return both robots' initial coordinates: the master at the origin heading +X, the
    slave its mirror image about the path's mean direction with its end effector ``length``
    from the master's across it, each arm at its preferred configuration.

    :raises ParameterError: the object is too short to keep the robots apart.
    """
    travel = path.position(path.duration)[:2] - path.position(0.0)[:2]
    mean = math.atan2(travel[1], travel[0])
    across = np.array([math.sin(mean), -math.cos(mean)])  # to the right of the travel
    heading = 2.0 * mean
    ends = [start_of_path(r, ref, "ee")[:2] for r, ref in zip(robots, references, strict=True)]
    base = ends[0] + length * across - _planar_rotation(heading) @ ends[1]
    thetas = []
    poses = ((0.0, 0.0, 0.0), (*base, heading))
    for robot, ref, pose in zip(robots, references, poses, strict=True):
        theta = np.zeros(robot.model.nv)
        theta[:3] = pose
        theta[robot.arm_v] = ref.arm_configuration
        thetas.append(theta)
    gap, _ = PairClearance(robots).distances(thetas)
    if gap < CLEARANCE:
        raise ParameterError(
            f"a {length} m object leaves the two robots {gap:.2f} m apart, less than the "
            f"{CLEARANCE} m clearance: choose an object longer than "
            f"{length - gap + CLEARANCE:.2f} m"
        )
    return thetas[0], thetas[1]


class SilentOperator:
    """What the slave's controller is told: an operator action with no position (it never
    hears the path)."""

    def act(self, t: float) -> OperatorAction:
        """Return an action with no hand at ``t`` [s]."""
        return OperatorAction(t, np.full(3, math.nan))


class FixedVelocityOperator:
    """A target moving from ``start`` at ``velocity`` [m, m/s], told in advance."""

    def __init__(self, start: np.ndarray, velocity: np.ndarray) -> None:
        self.start, self.velocity, self._zero = start, velocity, np.zeros(3)

    def act(self, t: float) -> OperatorAction:
        """Return the target at ``t`` [s] with its velocity and zero acceleration."""
        p = self.start + self.velocity * t
        return OperatorAction(t, p, lambda _: (p, self.velocity, self._zero))


def _slave(s: CarryScenario, robots, reference, arm, theta: np.ndarray, path: OperatorPath,
           master_state):  # fmt: skip
    """Return the slave's controller and its operator (what it is told each period)."""
    robot = robots[1]
    if s.slave == "held":
        return ParkingBrake(arm), SilentOperator()
    base = s.scenario
    estimator, told = base.estimator, SilentOperator()
    if s.slave == "fixed_velocity":
        estimator = replace(estimator, smoothing_enabled=False)
        start = np.zeros(3)
        start[:2] = theta[:2] + _planar_rotation(theta[2]) @ reference.position_platform
        velocity = np.zeros(3)
        velocity[:2] = (path.position(path.duration) - path.position(0.0))[:2] / path.duration
        told = FixedVelocityOperator(start, velocity)
    controller = platform_controller(
        base.controller.kind, robot, reference, base, estimator, arm, robots[0], master_state
    )
    return controller, told


def check_carry_request(s: CarryScenario, robots, references) -> None:
    """Refuse, before any work, a carry the robots cannot do at all.

    :raises ParameterError: the run is too long for memory or shorter than its delay; the
        path is faster than a platform drives; each hand's share of the weight, m g / 2, is
        more than the grip holds; or an arm's motors cannot hold that share at the start.
    """
    base = s.scenario
    check_run_length(s.duration, base.loop.period, delay=base.estimator.delay)
    top = min(platform_top_speed(r) for r in robots)
    if base.speed > top:
        raise ParameterError(
            f"a path at {base.speed:g} m/s is faster than the platforms drive ({top:g} m/s); "
            "choose a slower speed"
        )
    share = 0.5 * s.obj.weight
    if share > s.grip.limit:
        raise ParameterError(
            f"each hand must hold half the object's weight, {share:.4g} N, more than its grip "
            f"limit {s.grip.limit:g} N: a {s.obj.mass:g} kg object cannot be lifted; choose "
            f"a mass <= {2.0 * s.grip.limit / 9.81:.1f} kg"
        )
    for role, robot, ref in zip(ROLES, robots, references, strict=True):
        stall = motor_ratings(robot).stall_torque[2:]
        tau = LoadShareCompensation(robot, 0.5 * s.obj.mass).torques(
            ref.arm_configuration, np.zeros(robot.n_arm)
        )
        worst = int(np.argmax(np.abs(tau) / stall))
        if abs(tau[worst]) > stall[worst]:
            raise ParameterError(
                f"the {role}'s joint '{robot.arm_joints[worst]}' needs {abs(tau[worst]):.4g} N m "
                f"to hold its share of a {s.obj.mass:g} kg object, more than its motor's "
                f"{stall[worst]:g} N m: the arms cannot lift it; choose a lighter object"
            )
    check_above_floor(s.obj, robots, references)


def check_above_floor(obj: CarriedObject, robots, references) -> None:
    """Refuse an object whose grasps start under the floor (the end effectors at their
    preferred configurations), where MuJoCo would throw it out of the floor at once.

    :raises ParameterError: the object's underside at a grasp is below the floor (named).
    """
    from locoman.sim.plants.mujoco_robot import platform_floor

    depth = obj.half_sizes()[2]
    for role, robot, ref in zip(ROLES, robots, references, strict=True):
        above = start_of_path(robot, ref, "ee")[2] - depth - platform_floor(robot)
        if above < 0.0:
            raise ParameterError(
                f"the {role}'s end effector '{robot.ee_frame}' starts {-above:.3g} m too low: "
                f"at its preferred configuration it holds the object's underside below the "
                "floor, so the object cannot be grasped there; choose another end effector"
            )


def _robot_loop(robot, reference, view, controller, operator, s: Scenario, steps: int) -> Loop:
    log = FaultLog(s.loop.period)
    return Loop(
        plant=view, controller=controller, operator=operator,
        diagnostics=Diagnostics(
            robot, reference, robot.guided_frame_id, channels=ROBOT_CHANNELS
        ),
        sensors=FaultySensors(s.faults.platform, log), actuators=Actuators(s.faults.platform, log),
        log=log, period=s.loop.period, steps=steps,
    )  # fmt: skip


def build_carry(
    scenario: CarryScenario,
    robots: tuple[MobileManipulator, MobileManipulator] | None = None,
) -> CarryParts:
    """Return the scenario's parts, ready to run; every check happens here, before any work.

    ``robots`` replace the master's and the slave's arm the scenario names (robots already
    loaded, e.g. with their own base); they must be two models, never one shared.

    :raises ModelError: an arm is unknown or cannot enter MuJoCo.
    :raises ParameterError: the object does not fit between the robots, or one robot model
        is given for both, or the request is beyond what the robots can do
        (:func:`check_carry_request`).
    """
    s, base = scenario, scenario.scenario
    if robots is None:
        robots = (load_robot(base.arm, ee=base.ee), load_robot(s.slave_arm, ee=s.slave_ee))
    elif robots[0] is robots[1] or robots[0].model is robots[1].model:
        raise ParameterError("the master and the slave need a robot model each: load it twice")
    references = (reference_point(robots[0]), reference_point(robots[1]))
    check_carry_request(s, robots, references)
    start = start_of_path(robots[0], references[0], "guided")
    path = make_path(base.trajectory, start, base.speed, s.duration)
    if base.faults.hand_jump is not None:
        at, dx, dy = base.faults.hand_jump
        path = HandJerk(path, at, np.array([dx, dy, 0.0]))
    initial = layout(robots, references, path, s.obj.length)
    avoids = base.controller.kind == "qp"
    check_start_clearance(robots, initial, base.obstacles,
                          base.controller.qp.collision.margin if avoids else 0.0)  # fmt: skip
    period = base.loop.period
    holds = (None, BRAKE_TORQUE if s.slave == "held" else None)
    world = CarryWorld(robots, s.obj, s.grip, base.plant.contact, period, holds, base.obstacles)
    world.robots[0].set_spring(base.plant.spring)
    for view in world.robots:  # implicit in MuJoCo: stable on the light wrist links
        world.model.dof_damping[view.mj.joint_dofs[2:]] = base.plant.arm_damping
    arms = [LoadShareCompensation(r, 0.5 * s.obj.mass) for r in robots]
    master = platform_controller(
        base.controller.kind, robots[0], references[0], base, base.estimator, arms[0],
        robots[1], world.robots[1].true_state,
    )  # fmt: skip
    slave, told = _slave(s, robots, references[1], arms[1], initial[1], path,
                         world.robots[0].true_state)  # fmt: skip
    steps = int(round(s.duration / period)) + 1
    members = (
        _robot_loop(robots[0], references[0], world.robots[0], master,
                    PathOperator(path, period), base, steps),
        _robot_loop(robots[1], references[1], world.robots[1], slave, told, base, steps),
    )  # fmt: skip
    loop = WorldLoop(members, world, period, steps)
    return CarryParts(s, robots, references, world, loop, path, initial)
