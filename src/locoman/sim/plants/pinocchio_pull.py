r"""The pulling operator, the arm's joint damping and its stops on a Pinocchio plant, as
generalized forces.

.. math::
    \tau_{ext} = S^T J^T F - D\,(0, 0, \dot q_{arm}), \qquad
    F = K\,(p_h - p) + D_h\,(\dot p_h - \dot p)

(plus the joint stops of :mod:`locoman.sim.plants.joint_stops`)
with :math:`J` the guided frame's translational Jacobian (world-aligned) and the hand
of :meth:`~locoman.sim.operator_spring.OperatorSpring.hand` moving within the period.
The MuJoCo plant applies the same force at the same point, so the two plants differ
only by their contact.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.model.robot import MobileManipulator
from locoman.sim.operator_spring import OperatorSpring
from locoman.sim.plants.joint_stops import JointStops


class PinocchioPull:
    """Generalized forces of the operator's spring, the arm's damping and stops at any state.

    :param robot: the robot (its guided frame, coordinates, constraint basis).
    :param model: the plant's Pinocchio model (may differ from the robot's in its masses).
    :param spring: the operator's hold, or None for no operator force.
    :param arm_damping: viscous damping of each arm joint [N m s/rad].
    """

    def __init__(
        self,
        robot: MobileManipulator,
        model: pin.Model,
        spring: OperatorSpring | None,
        arm_damping: float = 0.0,
    ) -> None:
        self.robot, self.model, self.spring = robot, model, spring
        self.data = model.createData()
        self.arm_damping = float(arm_damping)
        self.S = robot.constraints.null_space_basis(None)
        self.stops = JointStops(robot, model)
        self.frame = robot.guided_frame_id
        self._hand: tuple[np.ndarray, np.ndarray] | None = None
        self.force = np.zeros(3)
        """The last force the operator applied [N]."""

    def start(self, targets: tuple[np.ndarray, np.ndarray, np.ndarray], period: float) -> None:
        """Take the operator's (position, velocity, acceleration) for this period."""
        if self.spring is not None:
            self._hand = OperatorSpring.hand(targets, period)

    def __call__(self, s: float, theta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """Return the generalized force [N m] at ``s`` [s] into the period, state (theta, nu)."""
        out = np.zeros_like(nu)
        out[2:] = -self.arm_damping * nu[2:]
        stops = self.stops(theta, nu)
        if stops is not None:
            out += stops
        if self._hand is None:
            return out
        q = self.robot.coordinates.to_configuration(theta)
        v = self.S @ nu
        jacobian = pin.computeFrameJacobian(
            self.model, self.data, q, self.frame, pin.LOCAL_WORLD_ALIGNED
        )[:3]
        point = self.data.oMf[self.frame].translation
        start, velocity = self._hand
        self.force = self.spring.force(start + s * velocity, velocity, point, jacobian @ v)
        return out + self.S.T @ (jacobian.T @ self.force)
