"""The paper's platform controller: estimator, outer loop, linearizing law (section 4).

It drives the wheels only; the arm is the operator's: its torques are zero, or in the
paper's free mode they compensate gravity (:class:`GravityCompensation`), and a redundant
arm's null space is held at the preferred configuration (:class:`FreeModeArm`).
"""

from __future__ import annotations

import numpy as np

from locoman.model.platform_dynamics import PlatformDynamics, platform_dynamics_for
from locoman.model.reference import ReferencePoint
from locoman.model.robot import MobileManipulator

from .command import Command
from .estimator import HandEstimator
from .free_mode import FreeModeArm
from .gravity_compensation import GravityCompensation
from .measurement import MeasurementFaults
from .odometry import make_odometry
from .platform_law import LinearizingLaw
from .settings import ControllerSettings, EstimatorSettings
from .signals import OperatorAction, SensorReading


class PaperController:
    """Late, smoothed measurements -> y_d; the outer loop -> v; the law -> wheel torques.

    :param robot: the controller's model of the robot.
    :param reference: the reference point P_r and the preferred configuration.
    :param settings: the controller's gains.
    :param estimator: delay, smoothing and odometry.
    :param period: the control period [s].
    :param link_faults: faults of the measurement link (drops, noise).
    :param dynamics: the platform model of the law (default: :func:`platform_dynamics_for`).
    :param free_arm: the arm's torques in the free mode (None: zero torques).
    """

    def __init__(
        self,
        robot: MobileManipulator,
        reference: ReferencePoint,
        settings: ControllerSettings,
        estimator: EstimatorSettings,
        period: float,
        link_faults: MeasurementFaults | None = None,
        dynamics: PlatformDynamics | None = None,
        free_arm: GravityCompensation | FreeModeArm | None = None,
    ) -> None:
        self.robot = robot
        self.dynamics = dynamics or platform_dynamics_for(robot)
        self.law = LinearizingLaw(self.dynamics, reference.position_platform, settings.gains)
        self.estimator = HandEstimator(robot, estimator, period, link_faults)
        self.odometry = make_odometry(estimator.odometry, robot.constraints)
        self._theta = [0.0] * 5
        self._right, self._left = (int(i) for i in self.dynamics.constraints.wheel_v)
        self._arm_zeros = [0.0] * robot.n_arm
        self.free_arm = free_arm
        self._to_q = self.dynamics.coordinates.to_configuration
        self._law_parts = (self.law.reference.state, self.law.outer_loop.acceleration)

    def reset(self, pose: np.ndarray, reading: SensorReading | None = None) -> None:
        """Start the odometry at ``pose`` (x_c, y_c, phi) [m, rad]."""
        self.odometry.reset(pose, reading)

    def step(self, t: float, reading: SensorReading, operator: OperatorAction) -> Command:
        """Return the law's wheel torques for the readings at ``t`` [s]."""
        # Python floats and lists: numpy's per-call overhead would dominate this small step.
        pose = self.odometry.update(reading)
        theta = self._theta
        theta[0], theta[1], theta[2] = pose.tolist()
        theta[self._right], theta[self._left] = reading.wheel_angles.tolist()
        y_d, yd_d, ydd_d = self.estimator.update(t, pose, reading.arm_positions, operator)
        q, nu = self._to_q(theta), reading.wheel_rates
        output_state, outer_loop = self._law_parts
        output = output_state(q, nu)
        outer = outer_loop(output, y_d, yd_d, ydd_d)
        tau_r, tau_l = self.law.torques(q, nu, output, outer)
        arm = self._arm_zeros
        if self.free_arm is not None:
            arm = self.free_arm.torques(reading.arm_positions, reading.arm_rates).tolist()
        return Command(
            np.array([tau_r, tau_l, *arm]),
            {"reference_desired": y_d, "outer": outer, "pose_estimate": pose},
        )

    def fault_counts(self) -> dict[str, int]:
        """Return {"dropped_measurements": n} for the samples the link lost."""
        return {"dropped_measurements": self.estimator.link.dropped}
