"""Closed-loop simulation of section 5: operator, passive arm, late measurements, platform law.

Every control period ``T`` (0.01 s):

1. the operator's hand is at ``path(t)``; the passive arm's joints follow by IK;
2. the sensor reads the arm's joints and the odometry; the controller receives
   them ``delay`` samples late, computes the end point's world position by
   forward kinematics and pushes it into the sliding polynomial fit, which
   gives ``y_d``, ``dy_d/dt``, ``d2y_d/dt2`` (section 4);
3. the linearizing law computes the wheel torques from the current state;
4. the platform's reduced dynamics are integrated over ``T`` by fixed-step RK4
   with ``substeps`` steps, the torques held (zero-order hold).

The plant integrates ``theta_dot = G(theta) S nu`` so the nonholonomic
constraints hold by construction and ``phi - c (theta_r - theta_l)`` is a
linear invariant that RK4 preserves to rounding.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from locoman.control.measurement import MeasurementFaults, Sensor
from locoman.control.platform_law import Gains, LinearizingLaw
from locoman.control.smoothing import SlidingPolynomialFit, SmoothingSettings
from locoman.errors import ParameterError
from locoman.model.platform_dynamics import PlatformDynamics
from locoman.model.reference import ReferencePoint, reference_point
from locoman.model.robot import MobileManipulator, platform_models

from .faults import FaultLog, PlatformFaults
from .passive_arm import PassiveArm
from .paths import OperatorPath, path_targets
from .recording import ArrayRecorder, RunSummary, Sample, SummaryRecorder


@dataclass(frozen=True)
class SimulationSettings:
    """Parameters of a paper-law run; defaults follow section 5."""

    period: float = 0.01
    """Controller sampling period T [s]."""
    substeps: int = 2
    """RK4 steps per control period (5 ms each by default: a run with 16 steps per period
    differs by < 1e-12 m, see docs/reproduction.md)."""
    delay: int = 5
    """Measurement delay [samples]."""
    smoothing: SmoothingSettings = field(default_factory=SmoothingSettings)
    """Sliding polynomial fit (window, degree); its period is forced to ``period``."""
    gains: Gains = field(default_factory=Gains)
    faults: MeasurementFaults = field(default_factory=MeasurementFaults)
    """Measurement faults (drops, noise on the measured joints and odometry)."""
    platform_faults: PlatformFaults = field(default_factory=PlatformFaults)
    """Wheel-torque saturation and stale-odometry bursts."""
    smoothing_enabled: bool = True
    """False: the controller gets the hand's true position and derivatives (tests)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ParameterError(f"control period must be > 0 s, got {self.period!r}")
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ParameterError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if not (isinstance(self.delay, int) and self.delay >= 0):
            raise ParameterError(f"delay must be an integer >= 0 samples, got {self.delay!r}")


@dataclass
class SimulationResult:
    """Time series of one run, one row per control period (SI units, radians)."""

    time: np.ndarray
    platform: np.ndarray
    """(k, 5) x_c, y_c, phi, theta_r, theta_l."""
    wheel_rates: np.ndarray
    """(k, 2) nu = (theta_r_dot, theta_l_dot) [rad/s]."""
    arm: np.ndarray
    """(k, n_arm) arm joints [rad]."""
    hand: np.ndarray
    """(k, 3) the operator's hand [m]."""
    arm_tip: np.ndarray
    """(k, 3) the guided point of the arm after IK; differs from ``hand`` only out of reach [m]."""
    reference_desired: np.ndarray
    """(k, 2) y_d from the smoothed, late measurements [m]."""
    reference_actual: np.ndarray
    """(k, 2) y = P_r [m]."""
    axle_midpoint: np.ndarray
    """(k, 2) P_o in the world [m]."""
    forward_velocity: np.ndarray
    """(k,) velocity of P_o along the heading [m/s]."""
    manipulability: np.ndarray
    """(k,) w of the guided point."""
    torques: np.ndarray
    """(k, 2) wheel torques [N m]."""
    outer: np.ndarray
    """(k, 2) commanded output acceleration v [m/s^2]."""
    output_acceleration: np.ndarray
    """(k, 2) the plant's d2y/dt2 at the sample instant [m/s^2]."""
    constraint_violation: np.ndarray
    """(k,) max |A v| over the contact rows [m/s]."""
    holonomic: np.ndarray
    """(k,) phi - c (theta_r - theta_l) [rad]."""
    reference: ReferencePoint
    w_max: float
    wall_time_s: float = 0.0
    info: dict = field(default_factory=dict)
    faults: dict = field(default_factory=dict)
    """Faults that acted: {name: {"samples": n, "duration_s": t}}."""

    def coordinates(self, robot: MobileManipulator) -> np.ndarray:
        """Return the robot's generalized coordinates at every sample, shape (k, nv)."""
        theta = np.zeros((len(self.time), robot.model.nv))
        theta[:, :3] = self.platform[:, :3]
        theta[:, robot.constraints.wheel_v] = self.platform[:, 3:]
        theta[:, robot.arm_v] = self.arm
        return theta

    def configurations(self, robot: MobileManipulator) -> np.ndarray:
        """Return the robot's Pinocchio configurations at every sample, shape (k, nq)."""
        return np.array([robot.coordinates.to_configuration(t) for t in self.coordinates(robot)])


def platform_dynamics_for(
    robot: MobileManipulator, locked_arm: np.ndarray | None = None
) -> PlatformDynamics:
    """Return the platform's reduced dynamics.

    By default the arm's dynamics are neglected, as in section 4: the platform alone
    when it was built from PlatformParameters, otherwise the robot with every joint but
    the wheels locked at neutral.  With ``locked_arm`` [rad], the arm rides as a rigid
    payload at that configuration.
    """
    from locoman.model.constraints import WheelConstraints

    if robot.platform is not None and locked_arm is None:
        model = platform_models(robot.platform).model
    else:
        wheels = (robot.right_wheel, robot.left_wheel)
        locked = [j for j in range(2, robot.model.njoints) if robot.model.names[j] not in wheels]
        theta = np.zeros(robot.model.nv)
        if locked_arm is not None:
            theta[robot.arm_v] = locked_arm
        model = pin.buildReducedModel(
            robot.model, locked, robot.coordinates.to_configuration(theta)
        )
    constraints = WheelConstraints(
        model, robot.right_wheel, robot.left_wheel, robot.wheel_radius,
        tuple(robot.constraints.centres),
    )  # fmt: skip
    return PlatformDynamics(model, constraints)


class PaperController:
    """The platform's controller of section 4: late measurements, smoothing, the law.

    :meth:`step` takes what the sensors read now (odometry pose and arm joints),
    and returns the law's torques for the current platform state.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        dynamics: PlatformDynamics,
        reference: ReferencePoint,
        settings: SimulationSettings,
        path: OperatorPath | None = None,
    ) -> None:
        self.robot, self.dynamics, self.settings, self.path = robot, dynamics, settings, path
        self.law = LinearizingLaw(dynamics, reference.position_platform, settings.gains)
        smooth = SmoothingSettings(
            settings.smoothing.window, settings.smoothing.degree, settings.period
        )
        self.fit = SlidingPolynomialFit(smooth, dim=2)
        self.sensor = Sensor(settings.delay, settings.faults)
        self.measured = np.zeros(robot.model.nv)
        self._pose_and_arm = np.concatenate([[0, 1, 2], robot.arm_v]).astype(int)
        self.hand_estimate = np.zeros(2)
        self.log = FaultLog(settings.period)
        self._odometry: np.ndarray | None = None

    def step(self, t: float, q: np.ndarray, nu: np.ndarray, reading: np.ndarray):
        """Return the law's output for platform state (q, nu) and the sensors' ``reading``.

        ``reading`` = (x_c, y_c, phi, arm joints...) measured at time ``t``.
        """
        stale = self.settings.platform_faults.odometry_is_stale(t)
        if stale and self._odometry is not None:
            reading = np.concatenate([self._odometry, reading[3:]])
        else:
            self._odometry = reading[:3].copy()
        self.log.count("stale_odometry", stale)
        dropped_before = self.sensor.dropped
        delivered = self.sensor.sample(t, reading)
        self.log.count("dropped_measurements", self.sensor.dropped > dropped_before)
        if delivered is not None:
            self.measured[self._pose_and_arm] = delivered
            q_meas = self.robot.coordinates.to_configuration(self.measured)
            placement = self.robot.frame_placement(q_meas, self.robot.guided_frame_id)
            self.hand_estimate = placement.translation[:2].copy()
        if self.settings.smoothing_enabled:
            self.fit.push(self.hand_estimate)
            y_d, yd_d, ydd_d = self.fit.estimate()
        else:
            y_d, yd_d, ydd_d = _exact_derivatives(self.path, t)
        out = self.law.evaluate(q, nu, y_d, yd_d, ydd_d)
        torques, clipped = self.settings.platform_faults.saturate(out.torques)
        self.log.count("wheel_torque_saturation", clipped)
        if clipped:
            out = dataclasses.replace(out, torques=torques)
        return out, y_d


def sample_count(path: OperatorPath, duration: float | None, period: float) -> int:
    """Return the number of control samples of a run of ``duration`` (default: the path's)."""
    duration = path.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0.0):
        raise ParameterError(f"duration must be > 0 s, got {duration!r}")
    return int(round(duration / period)) + 1


def simulate(
    robot: MobileManipulator,
    path: OperatorPath,
    duration: float | None = None,
    settings: SimulationSettings | None = None,
    reference: ReferencePoint | None = None,
    progress: Callable[[float], None] | None = None,
    summary_only: bool = False,
    dynamics: PlatformDynamics | None = None,
) -> SimulationResult | RunSummary:
    """Return the time series of the paper's closed loop for ``robot`` following ``path``.

    The platform starts at rest at the origin heading +X with the arm at its
    preferred configuration; ``path`` should start at the guided point's initial
    position (see :func:`initial_hand_position`).  With ``summary_only`` only running
    extremes are kept (a :class:`~locoman.sim.recording.RunSummary`): memory stays flat.
    ``dynamics`` replaces the platform model of :func:`platform_dynamics_for`.
    """
    settings = settings or SimulationSettings()
    reference = reference or reference_point(robot)
    T = settings.period
    steps = sample_count(path, duration, T)
    dyn = dynamics or platform_dynamics_for(robot)
    controller = PaperController(robot, dyn, reference, settings, path)
    law = controller.law
    arm_ik = PassiveArm(robot, reference.arm_configuration)
    manip = robot.reference_manipulability
    c = dyn.constraints.radius / (2.0 * dyn.constraints.half_track)
    axle_x = dyn.constraints.axle_midpoint[0]
    recorder = SummaryRecorder(steps) if summary_only else ArrayRecorder(steps)
    events = getattr(path, "event", None)  # operator-side faults, e.g. faults.HandJerk

    theta_p = np.zeros(5)
    nu = np.zeros(2)
    right, left = dyn.constraints.wheel_v  # wheel coordinates in the platform model
    arm = reference.arm_configuration.copy()
    full = np.zeros(robot.model.nv)
    wheel_v = robot.constraints.wheel_v
    h = T / settings.substeps
    start = time.perf_counter()
    for k in range(steps):
        t = k * T
        hand = path.position(t)
        event = events(t, T) if events is not None else None
        if event is not None:
            controller.log.count(event)
        full[:3] = theta_p[:3]
        full[wheel_v] = theta_p[[right, left]]
        arm = arm_ik.solve(full, hand, arm)
        full[robot.arm_v] = arm
        q = dyn.configuration(theta_p)
        out, y_d = controller.step(t, q, nu, np.concatenate([theta_p[:3], arm]))
        v = dyn.S @ nu
        nu_dot = dyn.reduced_acceleration(q, nu, out.torques)
        phi = theta_p[2]
        q_full = robot.coordinates.to_configuration(full)
        recorder.record(k, Sample(
            platform=theta_p[[0, 1, 2, right, left]],
            wheel_rates=nu,
            arm=arm,
            hand=hand,
            arm_tip=robot.frame_placement(q_full, robot.guided_frame_id).translation.copy(),
            reference_desired=y_d,
            reference_actual=out.output,
            axle_midpoint=theta_p[:2] + axle_x * np.array([math.cos(phi), math.sin(phi)]),
            forward_velocity=float(v[0]),
            manipulability=manip.value(q_full),
            torques=out.torques,
            outer=out.outer,
            output_acceleration=out.decoupling @ nu_dot + _output_drift(law, q, nu),
            constraint_violation=dyn.constraints.violation(q, v),
            holonomic=phi - c * (theta_p[right] - theta_p[left]),
        ))  # fmt: skip
        if k == steps - 1:
            break
        theta_p, nu = dyn.integrate(theta_p, nu, out.torques, h, settings.substeps)
        if progress is not None:
            progress((k + 1) / (steps - 1))
    wall = time.perf_counter() - start
    info = {"delay": settings.delay, "period": T, "substeps": settings.substeps,
            "dropped": controller.sensor.dropped, "arm": robot.arm_name, "controller": "paper",
            "qp_failures": 0, "max_limit_violation": arm_ik.max_limit_violation}  # fmt: skip
    if summary_only:
        summary = recorder.summary
        summary.wall_time_s, summary.info = wall, info
        summary.faults = controller.log.as_dict()
        return summary
    a = recorder.arrays
    return SimulationResult(
        time=np.arange(steps) * T, **{name: a[name] for name in Sample._fields},
        reference=reference, w_max=reference.manipulability, wall_time_s=wall, info=info,
        faults=controller.log.as_dict(),
    )  # fmt: skip


def _exact_derivatives(path: OperatorPath, t: float):
    p, v, a = path_targets(path, t)
    return p[:2], v[:2], a[:2]


def _output_drift(law: LinearizingLaw, q: np.ndarray, nu: np.ndarray) -> np.ndarray:
    model, data = law.model, law.data
    pin.forwardKinematics(model, data, q, law.dynamics.S @ nu, np.zeros(model.nv))
    return pin.getFrameClassicalAcceleration(
        model, data, law.frame_id, pin.LOCAL_WORLD_ALIGNED
    ).linear[:2]


def initial_hand_position(robot: MobileManipulator, reference: ReferencePoint) -> np.ndarray:
    """Return the guided point's world position with the platform at the origin heading +X."""
    from locoman.model.reference import arm_configuration

    q = arm_configuration(robot, reference.arm_configuration)
    return robot.frame_placement(q, robot.guided_frame_id).translation.copy()
