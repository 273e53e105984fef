r"""The arm in the paper's free mode, held in its null space at the preferred configuration.

The paper's free mode compensates gravity only, so the operator moves the end point
freely.  An arm with more joints than the end point has coordinates (TIAGo's torso and 7
joints, Vega's torso and arm, Fetch's) then has a null space that nothing holds: the
joints that do not move the end point drift under the platform's accelerations until
they hit their stops.  Hand-guided redundant arms hold it with a posture impedance
projected into the null space of the guided point (Khatib's dynamically consistent
projection):

.. math::
    \tau_{arm} = g(q) + N^T \tau_0, \qquad
    \tau_0 = -M\,\bigl(\omega^2 (q - q_r) + 2\zeta\omega\,\dot q\bigr), \qquad
    N^T = I - J^T \bar J^T, \quad \bar J = M^{-1} J^T (J M^{-1} J^T)^{-1}

with :math:`q_r` the preferred configuration (the one that defines :math:`P_r`),
:math:`M` the arm's joint-space inertia and :math:`J` the guided point's translational
Jacobian over the arm's joints, on the controller's own model at the measured joints.
:math:`J \bar J^T = I` gives :math:`\bar J^T N^T \tau_0 = 0`: the hold accelerates no
end-point coordinate, so the operator still feels only the arm's inertia and the end
point is as free as in the paper; an arm without redundancy (the paper's planar
2-link arm) has :math:`N = 0` and is gravity-compensated only.  Scaling by :math:`M`
gives every null-space direction the same natural frequency :math:`\omega`.

The end point's own motion is the operator's, and a pull can carry a joint onto its
stop (TIAGo dual's shoulder is preferred 0.01 rad from its limit).  As hand-guiding
modes do, the free mode keeps each joint off its limits with a soft wall over the
last :data:`~locoman.model.reference.LIMIT_MARGIN` of the range, not projected (the
operator feels it):

.. math::
    \tau_{wall,i} = -m_i\,\bigl(\omega_w^2\,\delta_i + 2\zeta\omega_w\,\dot q_i\bigr)
    \quad\text{where } \delta_i \ne 0

with :math:`m_i = 1/(M^{-1})_{ii}` the joint's inertia with the others free (the walls'
time scale is then the same on every joint) and :math:`\delta_i` the signed depth into
the band (negative in the lower limit's band, positive in the upper's).  In the same
way a joint that moves faster than half its rated speed :math:`\dot q_{max,i}` is
braked (speed monitoring, as hand guiding has it):
:math:`-2\zeta\omega_w m_i\,\mathrm{sign}(\dot q_i)\max(0, |\dot q_i| - \dot q_{max,i}/2)`,
so that a tug on a light wrist is taken up by the joints behind it before the wrist
reaches its rated speed (a redundant arm's only: without redundancy the end point's speed
alone sets the joints').  The torques are clipped to the motors' rated efforts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from locoman.errors import ParameterError
from locoman.model.reference import LIMIT_MARGIN
from locoman.model.robot import MobileManipulator

from .gravity_compensation import GravityCompensation


@dataclass(frozen=True)
class PostureHold:
    """Natural frequency and damping ratio of the free-mode arm's null-space hold."""

    frequency: float = 5.0
    """omega [rad/s]: 0.8 Hz, slower than the operator's hold, faster than the platform's
    outer loop (2 rad/s); omega x the 10 ms control period is 0.05."""
    damping_ratio: float = 1.0
    """zeta: critically damped (the hold's and the walls')."""
    wall_frequency: float = 30.0
    """omega_w [rad/s] of the joint-limit walls: omega_w x the 10 ms control period is 0.3,
    stable with the torques held over the period."""
    wall_band: float = LIMIT_MARGIN
    """Width of the walls [rad; m if prismatic]: the margin the preferred configuration
    keeps from every limit, so the walls leave it alone."""

    def __post_init__(self) -> None:
        for name in ("frequency", "damping_ratio", "wall_frequency", "wall_band"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"posture hold {name} must be finite and >= 0, got {value!r}")


class FreeModeArm:
    """Arm torques of the free mode: gravity, the null-space hold at ``preferred``, the walls.

    :param robot: the controller's robot model.
    :param preferred: the preferred arm configuration q_r [rad; m if prismatic].
    :param hold: the null-space hold's gains.
    """

    def __init__(
        self, robot: MobileManipulator, preferred: np.ndarray, hold: PostureHold = PostureHold()
    ) -> None:
        preferred = np.asarray(preferred, dtype=float)
        if preferred.shape != (robot.n_arm,):
            raise ParameterError(
                f"the preferred configuration has {preferred.size} values, the arm "
                f"{robot.n_arm} joints ({', '.join(robot.arm_joints)})"
            )
        self.robot, self.preferred, self.hold = robot, preferred, hold
        self.gravity = GravityCompensation(robot)
        self.data = robot.model.createData()
        self.rows = slice(0, 2) if robot.task == "planar" else slice(0, 3)
        effort = np.array(robot.model.effortLimit, dtype=float)[robot.arm_v]
        self.effort = np.where((effort > 0.0) & (effort < 1e300), effort, np.inf)
        lower, upper = robot.arm_limits()
        self.wall_lower, self.wall_upper = lower + hold.wall_band, upper - hold.wall_band
        self.redundant = robot.n_arm > self.rows.stop
        """Whether the arm has a null space (more joints than the end point coordinates)."""
        self._at: tuple | None = None
        self._theta = robot.neutral_coordinates()  # the platform level, as the controller has it
        speed = np.array(robot.model.velocityLimit, dtype=float)[robot.arm_v]
        rated = (speed > 0.0) & (speed < 1e300) & self.redundant
        # without redundancy the end point's speed alone sets the joints': a brake would
        # only resist the operator's hand
        self.monitored_speed = np.where(rated, 0.5 * speed, np.inf)

    def _arm_dynamics(self, arm_positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (M, M^-1, J) of the arm at ``arm_positions``, the platform level; the last
        joints' values are kept, so the hold and the walls of one step compute them once."""
        arm_positions = np.asarray(arm_positions, dtype=float)
        if self._at is not None and np.array_equal(self._at[0], arm_positions):
            return self._at[1]
        robot, arm = self.robot, self.robot.arm_v
        self._theta[arm] = arm_positions
        q = robot.coordinates.to_configuration(self._theta)
        mass = pin.crba(robot.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        jacobian = pin.computeFrameJacobian(
            robot.model, self.data, q, robot.guided_frame_id, pin.LOCAL_WORLD_ALIGNED
        )[self.rows][:, arm]
        mass = mass[np.ix_(arm, arm)]
        result = mass, np.linalg.inv(mass), jacobian
        self._at = arm_positions.copy(), result
        return result

    def null_space_torques(self, arm_positions: np.ndarray, arm_rates: np.ndarray) -> np.ndarray:
        """Return N^T tau_0, the hold's (n_arm,) joint torques at the measured joints."""
        hold = self.hold
        if not self.redundant:
            return np.zeros(self.robot.n_arm)
        mass, inverse, jacobian = self._arm_dynamics(arm_positions)
        error = np.asarray(arm_positions, dtype=float) - self.preferred
        w = hold.frequency
        accel = w * w * error + 2.0 * hold.damping_ratio * w * np.asarray(arm_rates, float)
        tau0 = -mass @ accel  # -M (omega^2 e + 2 zeta omega qdot)
        inverse_jt = inverse @ jacobian.T  # M^-1 J^T
        dyn_inverse = inverse_jt @ np.linalg.pinv(jacobian @ inverse_jt)  # J-bar
        return tau0 - jacobian.T @ (dyn_inverse.T @ tau0)

    def wall_torques(self, arm_positions: np.ndarray, arm_rates: np.ndarray) -> np.ndarray:
        """Return the joint-limit walls' and the speed brake's (n_arm,) torques."""
        q = np.asarray(arm_positions, dtype=float)
        rates = np.asarray(arm_rates, dtype=float)
        depth = np.minimum(q - self.wall_lower, 0.0) + np.maximum(q - self.wall_upper, 0.0)
        fast = np.sign(rates) * np.maximum(np.abs(rates) - self.monitored_speed, 0.0)
        if not (depth.any() or fast.any()):
            return np.zeros(self.robot.n_arm)
        w, zeta = self.hold.wall_frequency, self.hold.damping_ratio
        wall = np.where(depth != 0.0, -w * w * depth - 2.0 * zeta * w * rates, 0.0)
        joint_inertia = 1.0 / np.diag(self._arm_dynamics(q)[1])  # each joint's, others free
        return joint_inertia * (wall - 2.0 * zeta * w * fast)

    def torques(self, arm_positions: np.ndarray, arm_rates: np.ndarray) -> np.ndarray:
        """Return the (n_arm,) joint torques [N m]: gravity, the hold and the walls, within
        the motors' efforts."""
        tau = self.gravity.torques(arm_positions, arm_rates)
        tau = tau + self.null_space_torques(arm_positions, arm_rates)
        tau = tau + self.wall_torques(arm_positions, arm_rates)
        return np.clip(tau, -self.effort, self.effort)
