"""The whole-body QP as a controller: the estimator and outer loop of the paper, then the QP.

Each period the estimator turns the late, smoothed readings into ``y_d``; the paper's outer
loop gives P_r's ``v``, the ``platform`` task's target; the QP (:mod:`locoman.control.qp`)
returns the torques of both wheels and every arm joint, or the safe stop, counted, if it
fails.

What the QP is told of the operator depends on the operator mode:

* ``path``: the operator's input device (a teleoperation master) gives the
  ``end_effector`` task its target, exact and undelayed: the measurement link's delay,
  noise and drops act on the joint readings the platform's estimator sees, not on the
  device;
* ``pull``: the operator holds the robot's hand, and the controller has no device: the
  ``end_effector`` task is off and never sees the operator.  The arm is in the free mode
  of the paper's first application: the QP keeps its platform, posture, manipulability
  and limit tasks, so its arm torques compensate gravity and the platform's motion, and
  the operator's spring, which the QP does not know, moves the arm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from locoman.errors import ParameterError, SolverError
from locoman.model.joints import joint_value_text
from locoman.model.obstacles import Obstacle
from locoman.model.reference import ReferencePoint
from locoman.model.robot import MobileManipulator

from .command import Command
from .estimator import HandEstimator
from .measurement import MeasurementFaults
from .odometry import make_odometry
from .platform_law import OuterLoop, ReferenceOutput
from .qp.builder import build_controller
from .qp.settings import QpSettings
from .settings import ControllerSettings, EstimatorSettings
from .signals import OperatorAction, SensorReading


class QpController:
    """The paper's estimator and outer loop feeding the whole-body QP.

    :param robot: the controller's model of the robot.
    :param reference: P_r and the preferred configuration.
    :param settings: outer-loop gains and the QP's own settings.
    :param estimator: delay, smoothing and odometry.
    :param period: the control period [s].
    :param link_faults: faults of the measurement link (drops, noise).
    :param obstacles: the world's obstacles (known to the controller, moving ones with their
        velocity); with any, the QP gets the ``collision`` limit.
    :param told_target: the QP is told the hand's target (the operator's input device);
        False for an operator who holds the robot's hand, which has no device: the
        ``end_effector`` task is off (see the module docstring).
    :param turn_with_path: the ``yaw_damping`` task turns the platform with the direction
        of the hand's path (:func:`path_heading`) instead of only damping its turns: for a
        robot whose P_r task is off because P_r lies near the wheel axle.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        reference: ReferencePoint,
        settings: ControllerSettings,
        estimator: EstimatorSettings,
        period: float,
        link_faults: MeasurementFaults | None = None,
        obstacles: Sequence[Obstacle] = (),
        told_target: bool = True,
        turn_with_path: bool = False,
    ) -> None:
        qp = settings.qp
        self.told_target = told_target
        if not self.told_target:
            qp = replace(qp, weights=replace(qp.weights, end_effector=0.0))
        check_start(robot, reference, qp, period)
        self.robot = robot
        self.qp = build_controller(robot, reference, qp, period, obstacles)
        self._collision = self.qp.limits.get("collision")
        self.estimator = HandEstimator(robot, estimator, period, link_faults)
        self.odometry = make_odometry(estimator.odometry, robot.constraints)
        self.output = ReferenceOutput(
            robot.model,
            robot.constraints.null_space_basis(None)[:, :2],
            reference.position_platform,
        )
        self.outer_loop = OuterLoop(settings.gains)
        self._platform = self.qp.task("platform")
        self._end_effector = self.qp.task("end_effector")
        self._yaw = self.qp.task("yaw_damping") if turn_with_path and told_target else None
        self._S = self.qp.state.S
        self._theta = np.zeros(robot.model.nv)
        self._wheels = robot.constraints.wheel_v
        self._arm = robot.arm_v

    def reset(self, pose: np.ndarray, reading: SensorReading | None = None) -> None:
        """Start the odometry at ``pose`` (x_c, y_c, phi) [m, rad] (and the path's heading
        afresh)."""
        self.odometry.reset(pose, reading)
        if self._yaw is not None:
            self._yaw.set_heading(None)

    def step(
        self,
        t: float,
        reading: SensorReading,
        operator: OperatorAction,
        pose: np.ndarray | None = None,
    ) -> Command:
        """Return the QP's torques (or the safe stop's) for the readings at ``t`` [s].

        ``pose`` is the odometry's pose when the caller has already updated it.
        """
        pose = self.odometry.update(reading) if pose is None else pose
        theta = self._theta
        theta[:3] = pose
        theta[self._wheels] = reading.wheel_angles
        theta[self._arm] = reading.arm_positions
        q = self.robot.coordinates.to_configuration(theta)
        nu = np.concatenate([reading.wheel_rates, reading.arm_rates])
        y_d, yd_d, ydd_d = self.estimator.update(t, pose, reading.arm_positions, operator)
        output = self.output.state(q, nu)
        outer = np.array(self.outer_loop.acceleration(output, y_d, yd_d, ydd_d))
        self._platform.set_target(outer)
        if self.told_target:
            targets = operator.targets()
            self._end_effector.set_target(*targets)
            if self._yaw is not None:  # the branch, forwards or backwards, chosen once
                last = self._yaw.heading
                near = pose[2] if last is None else last[0]
                self._yaw.set_heading(*path_heading(targets[1], targets[2], near))
        if self._collision is not None:
            self._collision.time = t
        command = self.qp.step(q, self._S @ nu)
        state = self.qp.state
        residual = (
            state.constraint_residual(state.S @ command.acceleration) if command.found else 0.0
        )
        return Command(
            command.torques,
            {
                "reference_desired": y_d,
                "outer": outer,
                "pose_estimate": pose,
                "qp_failed": 0.0 if command.found else 1.0,
                "constraint_residual": residual,
            },
        )

    def fault_counts(self) -> dict[str, int]:
        """Return {"dropped_measurements": n} for the samples the link lost."""
        return {"dropped_measurements": self.estimator.link.dropped}


PATH_SPEED_FLOOR = 1e-3
"""[m/s] Below this hand speed the path has no direction: the platform's turns are only
damped."""


def path_heading(
    velocity: np.ndarray, acceleration: np.ndarray, phi: float
) -> tuple[float | None, float]:
    """Return (the heading [rad] along the hand's path nearest ``phi``, forwards or
    backwards, and its turning rate [rad/s]); (None, 0) when the hand is (almost) still.

    The controller passes its last heading as ``phi`` (the platform's own only at the
    start), so the heading follows the path without switching between forwards and
    backwards where the platform lags it by a right angle.

    The rate is the path's curvature times its speed, (v_x a_y - v_y a_x) / |v|^2.
    """
    vx, vy = float(velocity[0]), float(velocity[1])
    speed2 = vx * vx + vy * vy
    if speed2 < PATH_SPEED_FLOOR**2:
        return None, 0.0
    along = math.atan2(vy, vx)
    heading = phi + math.remainder(along - phi, math.pi)  # a differential drive backs up too
    return heading, (vx * float(acceleration[1]) - vy * float(acceleration[0])) / speed2


def check_start(
    robot: MobileManipulator, reference: ReferencePoint, settings: QpSettings, period: float
) -> None:
    """Raise before any work if the limits make the QP infeasible at the initial state.

    The arm starts at rest at its preferred configuration: each joint must lie inside its
    position limits by the QP's margin, and the first QP (at rest) must have a solution.
    """
    lower, upper = robot.arm_limits()
    margin = settings.position_margin
    for name, value, lo, hi, linear in zip(
        robot.arm_joints, reference.arm_configuration, lower, upper, robot.prismatic, strict=True
    ):
        if not (lo + margin <= value <= hi - margin):
            text = [joint_value_text(x, linear) for x in (value, lo, hi, margin)]
            raise ParameterError(
                f"joint '{name}' starts at {text[0]}, outside its limits [{text[1]}, {text[2]}] "
                f"less the QP's margin {text[3]}: the QP is infeasible at the start; widen the "
                "limits or start the arm inside them"
            )
    trial = build_controller(robot, reference, settings, period)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference.arm_configuration
    q = robot.coordinates.to_configuration(theta)
    at_rest = np.zeros(3)
    trial.task("platform").set_target(np.zeros(2))
    trial.task("end_effector").set_target(
        robot.frame_placement(q, robot.ee_frame_id).translation.copy(), at_rest, at_rest
    )
    command = trial.step(q, np.zeros(robot.model.nv))
    if not command.found:
        raise SolverError(
            f"the QP has no solution at the start (solver {settings.solver}): the limits "
            "cannot all hold with the robot at rest; check the torque and joint limits"
        )
