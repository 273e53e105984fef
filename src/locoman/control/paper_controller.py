"""The paper's platform controller: estimator, outer loop, linearizing law (section 4).

It drives the wheels only; the arm is the operator's: its torques are zero, or in the
paper's free mode they compensate gravity only (:class:`GravityCompensation`).
"""

from __future__ import annotations

import numpy as np

from locoman.model.platform_dynamics import PlatformDynamics, platform_dynamics_for
from locoman.model.reference import ReferencePoint
from locoman.model.robot import MobileManipulator

from .command import Command
from .estimator import HandEstimator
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

    name = "paper"

    def __init__(
        self,
        robot: MobileManipulator,
        reference: ReferencePoint,
        settings: ControllerSettings,
        estimator: EstimatorSettings,
        period: float,
        link_faults: MeasurementFaults | None = None,
        dynamics: PlatformDynamics | None = None,
        free_arm: GravityCompensation | None = None,
    ) -> None:
        self.robot = robot
        self.dynamics = dynamics or platform_dynamics_for(robot)
        self.law = LinearizingLaw(self.dynamics, reference.position_platform, settings.gains)
        self.estimator = HandEstimator(robot, estimator, period, link_faults)
        self.odometry = make_odometry(estimator.odometry, robot.constraints)
        self._theta = np.zeros(5)
        self._wheels = list(self.dynamics.constraints.wheel_v)
        self._zeros = np.zeros(2 + robot.n_arm)
        self.free_arm = free_arm

    def reset(self, pose: np.ndarray, reading: SensorReading | None = None) -> None:
        """Start the odometry at ``pose`` (x_c, y_c, phi) [m, rad]."""
        self.odometry.reset(pose, reading)

    def step(self, t: float, reading: SensorReading, operator: OperatorAction) -> Command:
        """Return the law's wheel torques for the readings at ``t`` [s]."""
        pose = self.odometry.update(reading)
        theta = self._theta
        theta[:3] = pose
        theta[self._wheels] = reading.wheel_angles
        y_d, yd_d, ydd_d = self.estimator.update(t, pose, reading.arm_positions, operator)
        out = self.law.evaluate(
            self.dynamics.configuration(theta), reading.wheel_rates, y_d, yd_d, ydd_d
        )
        torques = self._zeros.copy()
        torques[:2] = out.torques
        if self.free_arm is not None:
            torques[2:] = self.free_arm.torques(reading.arm_positions, reading.arm_rates)
        return Command(
            torques,
            {
                "reference_desired": y_d,
                "outer": out.outer,
                "reference_estimate": out.output,
                "pose_estimate": pose,
            },
        )

    def fault_counts(self) -> dict[str, int]:
        """Return {"dropped_measurements": n} for the samples the link lost."""
        return {"dropped_measurements": self.estimator.link.dropped}
