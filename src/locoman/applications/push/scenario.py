"""The paper's second application (section 1): a force-controlled arm pushes a moving surface.

"If the manipulator is force-controlled, the mobile manipulator will be able to push
against and follow an external moving surface."  :func:`build_push` puts the robot on
the MuJoCo plant with a tool tip and a wrist force sensor (:class:`ToolTip`) touching a
plate moved along a path the controller does not know (:class:`MovingPlate`,
:class:`SurfacePath`), and wires the controller: the paper's law for the platform on the
late, smoothed joints and the force law for the arm (``paper``,
:class:`~locoman.applications.push.push_controller.PushController`), or the whole-body QP with a
contact-force task (``qp``, :class:`~.qp_push_controller.QpPushController`).
With ``platform_held`` the platform is bolted down: the fixed-base comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from locoman.applications.push.channels import PUSH_CHANNELS, PushDiagnostics
from locoman.applications.push.force_controller import ForceController, ForceSettings
from locoman.applications.push.push_controller import PushController
from locoman.applications.push.qp_push_controller import QpPushController
from locoman.applications.push.surface import MovingPlate, ToolSettings, ToolTip
from locoman.applications.push.surface_path import SURFACES, SurfacePath
from locoman.control.paper_controller import PaperController
from locoman.errors import ParameterError
from locoman.model.reference import ReferencePoint, arm_configuration, reference_point
from locoman.model.robot import MobileManipulator, load_robot
from locoman.sim.faults import Actuators, FaultLog, FaultySensors
from locoman.sim.loop import Loop, run_loop
from locoman.sim.plants.motors import motor_ratings
from locoman.sim.plants.mujoco_model import ContactSettings
from locoman.sim.plants.mujoco_plant import MujocoPlant
from locoman.sim.plants.plant import OperatorAction
from locoman.sim.record import SCHEMA, ArrayRecorder, SimulationResult, prismatic_joints
from locoman.sim.run_length import check_run_length
from locoman.sim.scenario import PlantSettings, Scenario

PUSH_CONTROLLERS = ("paper", "qp")
SETTLE_TIME = 1.0
"""The force metrics skip the first second [s]: the plate's ramp, the force building up."""


def _push_defaults() -> Scenario:
    return Scenario(duration=10.0, plant=PlantSettings(kind="mujoco"))


@dataclass(frozen=True)
class PushSettings:
    """One push run (SI units): the robot's run as a :class:`Scenario` and the push's parts.

    ``scenario`` names the robot (``arm``, ``ee``), the plate's cruising speed (``speed``
    [m/s]) and the simulated time (``duration`` [s], 10 s by default), the controller
    (``controller.kind``: paper, the paper's platform law + the force law, or qp, the
    whole-body QP; gains, QP settings), the estimator (delay, smoothing, odometry), the
    period, the MuJoCo plant's contact, arm damping and ``platform_held`` (the platform
    bolted down: the fixed-base comparison), and the link and platform faults.
    """

    surface: str = "away"
    """The plate's path: one of :data:`~locoman.applications.push.surface_path.SURFACES`."""
    force: ForceSettings = field(default_factory=ForceSettings)
    tool: ToolSettings = field(default_factory=ToolSettings)
    plate: tuple[float, float, float] = (0.02, 1.2, 0.3)
    """The plate's thickness, width and height [m]."""
    max_speed: float = 0.5
    """The fastest surface the platform can follow [m/s] (``docs/applications.md``)."""
    scenario: Scenario = field(default_factory=_push_defaults)

    def __post_init__(self) -> None:
        if self.surface not in SURFACES:
            raise ParameterError(
                f"unknown surface path {self.surface!r}; the surface paths are: "
                f"{', '.join(SURFACES)}"
            )
        if self.controller not in PUSH_CONTROLLERS:
            raise ParameterError(
                f"unknown push controller {self.controller!r}; choose one of "
                f"{', '.join(PUSH_CONTROLLERS)}"
            )
        if not (math.isfinite(self.speed) and 0.0 < self.speed <= self.max_speed):
            raise ParameterError(
                f"surface speed {self.speed!r} m/s is outside (0, {self.max_speed}] m/s, what "
                "the platform can follow; choose a slower surface"
            )
        check_run_length(
            self.duration, self.scenario.loop.period, delay=self.scenario.estimator.delay,
            shortest=SETTLE_TIME,
        )  # fmt: skip
        _refuse_unsupported(self.scenario)

    @property
    def speed(self) -> float:
        """Return the plate's cruising speed [m/s]."""
        return self.scenario.speed

    @property
    def duration(self) -> float:
        """Return the simulated time [s]."""
        return 10.0 if self.scenario.duration is None else self.scenario.duration

    @property
    def controller(self) -> str:
        """Return the controller's kind: paper or qp."""
        return self.scenario.controller.kind

    @property
    def platform_held(self) -> bool:
        """Return whether the platform is bolted down."""
        return self.scenario.plant.platform_held

    def varied(self, **changes) -> PushSettings:
        """Return these settings with ``changes``: a field of :class:`PushSettings`, of its
        :class:`Scenario` (``speed``, ``duration``, ``arm``...), ``controller`` (the kind) or
        ``platform_held``."""
        s = self.scenario
        own = {k: changes.pop(k) for k in list(changes) if k in _OWN_FIELDS}
        if "controller" in changes:
            changes["controller"] = replace(s.controller, kind=changes["controller"])
        if "platform_held" in changes:
            changes["plant"] = replace(s.plant, platform_held=changes.pop("platform_held"))
        return replace(self, scenario=replace(s, **changes), **own)


_OWN_FIELDS = ("surface", "force", "tool", "plate", "max_speed", "scenario")


def _refuse_unsupported(s: Scenario) -> None:
    """Refuse the settings a push run cannot honour, naming each and the fix."""
    refusals = {
        "plant kind": (s.plant.kind, "mujoco", "the contact with the plate is MuJoCo's"),
        "operator": (s.plant.operator, "path", "nobody guides the hand: the plate moves it"),
        "mass scale": (s.plant.mass_scale, 1.0, "the MuJoCo plant has no mass-scale model error"),
        "hand jump": (s.faults.hand_jump, None, "there is no operator's hand to jump"),
    }
    for name, (value, allowed, why) in refusals.items():
        if value != allowed:
            raise ParameterError(f"a push run takes {name} {allowed!r} only ({why}), got {value!r}")


def check_contact_force(settings: PushSettings, robot, reference) -> None:
    """Refuse a contact force F* the arm's motors cannot produce at its start.

    :raises ParameterError: holding F* along the plate's normal with the arm at its
        preferred configuration needs more than a joint's stall torque.
    """
    q = arm_configuration(robot, reference.arm_configuration)
    data = robot.model.createData()
    jacobian = pin.computeFrameJacobian(
        robot.model, data, q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    )[:3, robot.arm_v]
    gravity = pin.computeGeneralizedGravity(robot.model, data, q)[robot.arm_v]
    push = np.array([settings.force.contact_force, 0.0, 0.0])  # the plate's normal is -X
    tau = gravity + jacobian.T @ push
    stall = motor_ratings(robot).stall_torque[2:]
    worst = int(np.argmax(np.abs(tau) / stall))
    if abs(tau[worst]) > stall[worst]:
        most = settings.force.contact_force * stall[worst] / abs(tau[worst])
        raise ParameterError(
            f"holding a contact force of {settings.force.contact_force:g} N needs "
            f"{abs(tau[worst]):.4g} N m at joint '{robot.arm_joints[worst]}', more than its "
            f"motor's {stall[worst]:g} N m: the arm cannot push that hard; choose about "
            f"{most:.3g} N or less"
        )


class SurfaceOperator:
    """No operator: the 'hand' recorded is the plate's point the tip first touched."""

    def __init__(self, path: SurfacePath) -> None:
        self.path = path

    def act(self, t: float) -> OperatorAction:
        """Return the plate's first contact point at ``t`` [s] as the hand."""
        return OperatorAction(t, self.path.pose(t)[0])


@dataclass
class PushParts:
    """A push run built: robot, reference, the plate's path, the loop and the start."""

    settings: PushSettings
    robot: MobileManipulator
    reference: ReferencePoint
    path: SurfacePath
    loop: Loop
    initial: np.ndarray


def _controller(settings: PushSettings, robot, reference, period: float):
    s = settings.scenario
    arm = ForceController(
        robot, settings.force, period, s.estimator.delay, settings.tool.radius,
        posture=reference.arm_configuration,
    )  # fmt: skip
    if settings.controller == "qp":
        return QpPushController(
            robot, reference, s.controller, s.estimator, period, arm, s.faults.link
        )
    platform = PaperController(robot, reference, s.controller, s.estimator, period, s.faults.link)
    return PushController(platform, arm)


def build_push(settings: PushSettings, robot: MobileManipulator | None = None) -> PushParts:
    """Return the push run's parts; every check happens here, before any work.

    The platform starts at rest at the origin heading +X, the arm at its preferred
    configuration, the tip's sphere just touching the plate, whose face is normal to X.
    """
    s = settings.scenario
    robot = robot or load_robot(s.arm, ee=s.ee)
    reference = reference_point(robot)
    check_contact_force(settings, robot, reference)
    period = s.loop.period
    tip = robot.frame_placement(
        arm_configuration(robot, reference.arm_configuration), robot.ee_frame_id
    ).translation
    origin = (float(tip[0]) + settings.tool.radius, float(tip[1]), float(tip[2]))
    path = SurfacePath(settings.surface, settings.speed, origin)
    tool = ToolTip(robot.ee_frame, settings.tool)
    contact: ContactSettings = s.plant.contact
    plant = MujocoPlant(
        robot, contact, period, "path", platform_held=settings.platform_held,
        scene=(tool, MovingPlate(path, tool, settings.plate)), arm_damping=s.plant.arm_damping,
    )  # fmt: skip
    log = FaultLog(period)
    loop = Loop(
        plant=plant,
        controller=_controller(settings, robot, reference, period),
        operator=SurfaceOperator(path),
        diagnostics=PushDiagnostics(
            robot, reference, robot.ee_frame_id, settings.force.contact_force
        ),
        sensors=FaultySensors(s.faults.platform, log),
        actuators=Actuators(s.faults.platform, log),
        log=log,
        period=period,
        steps=int(round(settings.duration / period)) + 1,
    )
    initial = np.zeros(robot.model.nv)
    initial[robot.arm_v] = reference.arm_configuration
    return PushParts(settings, robot, reference, path, loop, initial)


def run_push(settings: PushSettings | PushParts, progress=None) -> SimulationResult:
    """Return the record of one push run (the push channels included in ``series``)."""
    parts = settings if isinstance(settings, PushParts) else build_push(settings)
    loop, s = parts.loop, parts.settings
    recorder = ArrayRecorder(loop.steps, loop.diagnostics.derive)
    wall = run_loop(loop, parts.initial, recorder, progress)
    info = {
        "application": "push", "surface": s.surface, "speed_mps": s.speed,
        "contact_force_n": s.force.contact_force, "controller": s.controller,
        "platform_held": s.platform_held, "plant": "mujoco", "arm": parts.robot.arm_name,
        "delay": s.scenario.estimator.delay, "period": loop.period,
        "plate_size_m": list(s.plate),
        "arm_limits": [limit.tolist() for limit in parts.robot.arm_limits()],
        "arm_joints": list(parts.robot.arm_joints),
    }  # fmt: skip
    return SimulationResult(
        time=np.arange(loop.steps) * loop.period,
        series=recorder.series(),
        reference=parts.reference,
        w_max=parts.reference.manipulability,
        wall_time_s=wall,
        info=info,
        faults=loop.log.as_dict(),
        prismatic=prismatic_joints(parts.robot),
        channels=SCHEMA + PUSH_CHANNELS,
    )


def normal_force(result: SimulationResult) -> np.ndarray:
    """Return the true normal force [N] the plate puts on the tip at every sample (0 off
    contact): the contact force MuJoCo reports, along the plate's normal."""
    return result.normal_force
