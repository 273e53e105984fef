"""What the loop records of each period, computed from the plant's true state (for scoring).

The controller never sees any of this: it is the truth the metrics compare against.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from locoman.control.command import Command
from locoman.control.platform_law import ReferenceOutput
from locoman.model.reference import ReferencePoint
from locoman.model.robot import MobileManipulator

from .plant import OperatorAction, Plant, PlantState

_NAN2 = np.full(2, np.nan)
_ZERO3, _ZERO4 = np.zeros(3), np.zeros(4)


class Diagnostics:
    """Turns one period's truth, command and operator action into a sample of the record.

    :param robot: the robot (the scoring model: kinematics and manipulability).
    :param reference: P_r in the platform frame.
    :param tip_frame_id: the frame the operator's hand guides (``arm_tip``).
    """

    def __init__(
        self, robot: MobileManipulator, reference: ReferencePoint, tip_frame_id: int
    ) -> None:
        self.robot = robot
        self.model, self.data = robot.model, robot.model.createData()
        self.tip = tip_frame_id
        cons = robot.constraints
        self.S = cons.null_space_basis(None)
        self.output = ReferenceOutput(robot.model, self.S[:, :2], reference.position_platform)
        self.c = cons.radius / (2.0 * cons.half_track)
        self.axle = [float(v) for v in cons.axle_midpoint[:2]]
        self.wheels = list(cons.wheel_v)
        self.platform_v = [0, 1, 2, *self.wheels]
        self.arm_v = robot.arm_v
        self.manipulability = robot.reference_manipulability

    def sample(
        self,
        plant: Plant,
        state: PlantState,
        command: Command,
        applied: np.ndarray,
        action: OperatorAction,
    ) -> dict:
        """Return the record's values for this period (see :data:`locoman.sim.record.SCHEMA`)."""
        theta, nu = state.theta, state.nu
        q = self.robot.coordinates.to_configuration(theta)
        v = self.S @ nu if state.velocity is None else state.velocity
        pin.framesForwardKinematics(self.model, self.data, q)
        out = self.output.state(q, nu)
        x, y, phi = theta[0], theta[1], theta[2]
        c, s = math.cos(phi), math.sin(phi)
        ax, ay = self.axle
        diag = command.diagnostics
        return {
            "platform": theta[self.platform_v],
            "wheel_rates": nu[:2],
            "arm": theta[self.arm_v],
            "arm_rates": nu[2:],
            "hand": action.hand,
            "arm_tip": self.data.oMf[self.tip].translation.copy(),
            "reference_desired": diag.get("reference_desired", _NAN2),
            "reference_actual": np.array(out[:2]),
            "axle_midpoint": np.array((x + c * ax - s * ay, y + s * ax + c * ay)),
            "pose_estimate": diag.get("pose_estimate", theta[:3]),
            "forward_velocity": float(v[0]),
            "manipulability": self.manipulability.value(q),
            "torques": applied[:2],
            "arm_torques": applied[2:],
            "outer": diag.get("outer", _NAN2),
            "output_acceleration": self._output_acceleration(plant, applied, out),
            "constraint_violation": self.robot.constraints.violation(q, v),
            "holonomic": phi - self.c * (theta[self.wheels[0]] - theta[self.wheels[1]]),
            "qp_failed": float(diag.get("qp_failed", 0.0)),
            "constraint_residual": float(diag.get("constraint_residual", 0.0)),
            "operator_force": state.extras.get("operator_force", _ZERO3),
            "wheel_slip": state.extras.get("wheel_slip", _ZERO4),
        }

    @staticmethod
    def _output_acceleration(plant: Plant, applied: np.ndarray, out: tuple) -> np.ndarray:
        r"""Return :math:`\ddot y = \Phi\dot\nu + \omega\,e_z \times \dot y` (from eq. (34))."""
        acceleration = getattr(plant, "acceleration", None)
        if acceleration is None:
            return _NAN2
        n0, n1 = acceleration(applied)[:2].tolist()
        ydx, ydy, omega, f00, f01, f10, f11 = out[2:]
        return np.array((f00 * n0 + f01 * n1 - omega * ydy, f10 * n0 + f11 * n1 + omega * ydx))


def limit_excess(
    robot: MobileManipulator,
    arm: np.ndarray,
    arm_rates: np.ndarray,
    wheel_rates: np.ndarray,
    torques: np.ndarray,
    effort: np.ndarray,
    wheel_speed_limit: float | None = None,
) -> float:
    """Return the largest excess over any limit of the model (positions, rates, torques), >= 0.

    Works on one sample or on whole series (rows = samples).  ``torques`` are every
    actuator's (wheels first), ``effort`` their limits (inf for none).
    """
    lower, upper = robot.arm_limits()
    excess = [np.max(arm - upper), np.max(lower - arm)]
    rate_limit = np.array(robot.model.velocityLimit, dtype=float)[robot.arm_v]
    excess.append(np.max(np.abs(arm_rates) - rate_limit))
    if wheel_speed_limit is not None:
        excess.append(np.max(np.abs(wheel_rates)) - wheel_speed_limit)
    excess.append(np.max(np.abs(torques) - effort))
    return float(max(0.0, *excess))
