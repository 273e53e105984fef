r"""The arm in the paper's free mode: torques that compensate gravity only.

.. math::
    \tau_{arm} = g(q_{arm}) - D\,\dot q_{arm}

with :math:`g` from the controller's own Pinocchio model at the measured joints (the
platform taken as level, which is what the controller knows) and an optional joint
damping :math:`D` that keeps a floating wrist from drifting.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from locoman.errors import ParameterError
from locoman.model.robot import MobileManipulator


class GravityCompensation:
    """Arm torques of the free mode for the measured joints.

    :param robot: the controller's robot model.
    :param damping: joint damping D [N m s/rad] (0: gravity only).
    """

    def __init__(self, robot: MobileManipulator, damping: float = 0.0) -> None:
        if not (math.isfinite(damping) and damping >= 0.0):
            raise ParameterError(
                f"arm joint damping must be finite and >= 0 [N m s/rad], got {damping!r}"
            )
        self.robot, self.damping = robot, float(damping)
        self.data = robot.model.createData()
        self._theta = robot.neutral_coordinates()

    def torques(self, arm_positions: np.ndarray, arm_rates: np.ndarray) -> np.ndarray:
        """Return the (n_arm,) joint torques [N m]: gravity at ``arm_positions``, minus damping.

        Keeps the configuration it used as :attr:`q`.
        """
        robot = self.robot
        self._theta[robot.arm_v] = arm_positions
        self.q = q = robot.coordinates.to_configuration(self._theta)
        gravity = pin.computeGeneralizedGravity(robot.model, self.data, q)[robot.arm_v]
        return gravity - self.damping * np.asarray(arm_rates, dtype=float)
