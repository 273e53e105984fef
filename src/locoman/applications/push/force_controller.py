r"""The arm pushing on a surface: hybrid force/motion control at the tool tip.

Along the surface's normal :math:`\hat n` (pointing out, towards the robot) the arm
holds the contact force :math:`F^*`; across it the tip is free (zero stiffness), so
friction carries it along with the surface, and the platform, following the arm as in the
first application, carries the arm.  From the controller's own Pinocchio model at the
measured joints:

.. math::
    f = -\bigl(F^* + I\bigr)\hat n - D\,J\dot q_{arm}, \qquad
    \dot I = k_I\,(F^* - F_n), \qquad
    \tau_{arm} = J^T f + g(q_{arm}),

with :math:`J` the tip's linear Jacobian on the arm joints (world-aligned),
:math:`F_n = f_s\cdot\hat n` the normal part of the force :math:`f_s` the surface puts on
the tip, read by the wrist sensor (late, like the joints), and :math:`D` a damping of the
tip's motion relative to the platform.

The normal comes from the wrist sensor too.  The tip is a rigid sphere of radius
:math:`r` about the sensor's site, so the contact point is :math:`-r\hat n` from it and
the contact's torque about the site is :math:`\tau = -r\,\hat n\times f_s`: with the
force at angle :math:`\beta` in the plane, the normal is at
:math:`\gamma = \beta + \arcsin(\tau_z / (r\,|f_s|))`.  The force's direction alone
would not do: while the tip sticks, friction balances whatever tangential force the arm
applies, so the force points wherever the arm pushes, not along the normal.

Why this law and not an impedance around a reference: the surface's motion is unknown,
so there is no position reference to be stiff about; the feed-forward :math:`F^*` alone
holds the force on a still surface, whatever the delay (the loop through the stiff
contact is passive), and the slow integral removes the bias :math:`D v_n` the damping
leaves when the surface moves along its normal.  The measured normal is low-passed; out
of contact the last normal is kept and the integral frozen, so the tip moves on towards
where the surface was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from locoman.control.gravity_compensation import GravityCompensation
from locoman.control.measurement import Sensor
from locoman.control.signals import SensorReading
from locoman.errors import ParameterError
from locoman.model.robot import MobileManipulator


@dataclass(frozen=True)
class ForceSettings:
    """Gains of the hybrid force/motion law (SI units)."""

    contact_force: float = 10.0
    """F*: the normal force the tip holds on the surface [N]."""
    integral_gain: float = 2.0
    """k_I: rate of the force integral per newton of error [1/s]."""
    damping: float = 4.0
    """D: damping of the tip's velocity relative to the platform [N s/m]."""
    normal_time_constant: float = 0.1
    """Time constant of the normal's low-pass filter [s]."""
    contact_threshold: float = 0.2
    """The tip touches when the measured force exceeds this fraction of F*."""
    vertical_stiffness: float = 200.0
    """K_z: holds a spatial arm's tip at the height it touched the surface [N/m]."""
    vertical_damping: float = 20.0
    """D_z: damping of the tip's vertical motion [N s/m] (with K_z and the tip's ~1 kg
    effective mass: about 14 rad/s, critically damped)."""
    posture_frequency: float = 20.0
    """omega_p: how fast a redundant arm's joints return to the preferred configuration
    inside the tip's null space [rad/s], scaled by the arm's mass matrix so the light wrist
    links get gains they bear at the control period (2 omega_p T = 0.4, far from 2).  The
    friction on the spherical tip rolls it, winding the PUMA's last joint: at 3 rad/s it
    passed its limit by 0.034 rad on the curve, at 20 rad/s it stays 0.43 rad inside."""

    def __post_init__(self) -> None:
        if not (isinstance(self.contact_force, (int, float)) and self.contact_force > 0.0):
            raise ParameterError(
                f"the contact force F* must be a finite number > 0 N, got {self.contact_force!r}"
            )
        for name in (
            "contact_force", "integral_gain", "damping", "normal_time_constant",
            "vertical_stiffness", "vertical_damping", "posture_frequency",
        ):  # fmt: skip
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"force law {name} must be finite and >= 0, got {value!r}")
        if not 0.0 < self.contact_threshold < 1.0:
            raise ParameterError(
                f"contact threshold must lie in (0, 1) (a fraction of F*), got "
                f"{self.contact_threshold!r}"
            )


class ForceController:
    """The arm's torques that push the tip on the surface with F* (see the module docstring).

    :param robot: the controller's robot model (the tip is its end-effector frame).
    :param settings: F* and the gains.
    :param period: the control period [s].
    :param delay: delay of the wrist sensor's readings [samples] (the joints').
    :param tool_radius: the radius of the spherical tip about the wrist sensor's site [m].
    :param normal_platform: the surface's normal at the start, in the platform frame (x, y):
        which way the tool was set against it.
    :param posture: the arm's preferred joint positions, which a redundant arm's null space
        is pulled towards (default: the arm's neutral configuration).
    """

    def __init__(
        self,
        robot: MobileManipulator,
        settings: ForceSettings,
        period: float,
        delay: int,
        tool_radius: float,
        normal_platform: tuple[float, float] = (-1.0, 0.0),
        posture: np.ndarray | None = None,
    ) -> None:
        self.robot, self.settings, self.period = robot, settings, float(period)
        if not (math.isfinite(tool_radius) and tool_radius > 0.0):
            raise ParameterError(f"the tool radius must be > 0 m, got {tool_radius!r}")
        self.tool_radius = float(tool_radius)
        self.data = robot.model.createData()
        self.gravity = GravityCompensation(robot)
        self.link = Sensor(delay)
        n = np.array([*normal_platform, 0.0], dtype=float)
        if not (np.all(np.isfinite(n)) and np.linalg.norm(n) > 0.0):
            raise ParameterError(f"the initial normal must be a non-zero (x, y), got {n[:2]!r}")
        self._start_normal = n / np.linalg.norm(n)
        self.normal = self._start_normal.copy()
        self.integral = 0.0
        self._theta = robot.neutral_coordinates()
        self._frame = robot.ee_frame_id
        self.jacobian = np.zeros((3, robot.n_arm))
        self.touching = False
        self.posture = (
            robot.neutral_coordinates()[robot.arm_v] if posture is None else np.array(posture)
        )
        self.redundant = robot.n_arm > 3
        self.height: float | None = None
        self.tip_height = 0.0

    def reset(self, pose: np.ndarray) -> None:
        """Start at the platform ``pose``: the normal turned into the world, no integral."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        x, y, _ = self._start_normal
        self.normal = np.array([c * x - s * y, s * x + c * y, 0.0])
        self.integral = 0.0
        self.height = None

    def surface_contact(
        self, rotation: np.ndarray, wrench: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Return the force [N, world, horizontal] the surface puts on the tip and the unit
        normal the wrist torque places it at (None for a force too small to tell).

        MuJoCo's force and torque sensors give what the arm applies on the tip, in the
        sensor's frame; at rest that balances the contact (the tip's small weight is
        vertical, and only the horizontal part is used).
        """
        wrench = np.asarray(wrench, dtype=float)
        force = -rotation @ wrench[:3]
        torque = -rotation @ wrench[3:]
        force[2] = 0.0
        magnitude = float(np.linalg.norm(force))
        if magnitude <= self.settings.contact_threshold * self.settings.contact_force:
            return force, None
        tilt = math.asin(max(-1.0, min(1.0, torque[2] / (self.tool_radius * magnitude))))
        c, s = math.cos(tilt), math.sin(tilt)
        fx, fy = force[0] / magnitude, force[1] / magnitude
        return force, np.array([c * fx - s * fy, s * fx + c * fy, 0.0])

    @property
    def commanded_force(self) -> float:
        """Return F* + I, the normal force [N] the law asks of the contact now."""
        return self.settings.contact_force + self.integral

    def observe(self, t: float, reading: SensorReading, pose: np.ndarray) -> np.ndarray:
        """Return the force [N, world] the surface puts on the tip, from the late wrist
        reading at ``t`` [s]; update the normal and the integral while the tip touches.

        Also keeps :attr:`jacobian`, the tip's (3, n_arm) world-aligned Jacobian at the
        measured joints, and :attr:`touching`.

        :raises ParameterError: the reading has no wrench.
        """
        if reading.wrench is None:
            raise ParameterError(
                "the force controller needs a wrist force sensor, and the plant has none; "
                "give the plant a tool with a wrench sensor"
            )
        s, robot = self.settings, self.robot
        theta = self._theta
        theta[:3] = pose
        theta[robot.arm_v] = reading.arm_positions
        q = self._q = robot.coordinates.to_configuration(theta)
        jac = pin.computeFrameJacobian(
            robot.model, self.data, q, self._frame, pin.LOCAL_WORLD_ALIGNED
        )
        self.jacobian = jac[:3, robot.arm_v]
        self.tip_height = float(self.data.oMf[self._frame].translation[2])
        rotation = self.data.oMf[self._frame].rotation
        late = self.link.sample(t, np.concatenate([rotation.ravel(), reading.wrench]))
        force, measured = self.surface_contact(late[:9].reshape(3, 3), late[9:])
        self.touching = measured is not None
        if measured is not None:
            blend = (
                min(1.0, self.period / s.normal_time_constant) if s.normal_time_constant else 1.0
            )
            normal = self.normal + blend * (measured - self.normal)
            self.normal = normal / np.linalg.norm(normal)
            error = s.contact_force - float(force @ self.normal)
            limit = 0.5 * s.contact_force
            self.integral = min(
                limit, max(-limit, self.integral + s.integral_gain * error * self.period)
            )
        return force

    def step(self, t: float, reading: SensorReading, pose: np.ndarray) -> tuple[np.ndarray, dict]:
        """Return the arm torques [N m] and diagnostics for the readings at ``t`` [s]."""
        force = self.observe(t, reading, pose)
        s, jac = self.settings, self.jacobian
        if self.height is None:
            self.height = self.tip_height
        tip_rate = jac @ reading.arm_rates
        command = -self.commanded_force * self.normal - s.damping * tip_rate
        # a spatial arm's tip is free vertically: held at its height (a planar arm's
        # vertical row of J is zero, so this adds exactly nothing there)
        command[2] -= s.vertical_stiffness * (self.tip_height - self.height) + (
            s.vertical_damping * tip_rate[2]
        )
        gravity = self.gravity.torques(reading.arm_positions, reading.arm_rates)
        torques = jac.T @ command + gravity
        if self.redundant:
            torques += self._posture(reading.arm_positions, reading.arm_rates)
        return torques, self.diagnostics(force)

    def _posture(self, q: np.ndarray, rate: np.ndarray) -> np.ndarray:
        r"""Return the posture torques :math:`N^T \tau_0`,
        :math:`\tau_0 = M_{arm}(-\omega_p^2 (q - q^*) - 2\omega_p\dot q)`: a critically damped
        return to the preferred joints that accelerates the tip not at all.

        :math:`N^T = I - J^T \bar J^T`, :math:`\bar J = M^{-1} J^T (J M^{-1} J^T)^{-1}`
        (the dynamically consistent projector: :math:`J M^{-1} N^T = 0`).  The plain one,
        :math:`I - J^T J^{+T}`, leaves torques that accelerate the tip through
        :math:`M^{-1}`: on TIAGo, whose wrist roll weighs 1e-5 kg m^2 beside a torso of
        18 kg, they shook the wrist off the plate within 0.3 s.
        """
        robot, w = self.robot, self.settings.posture_frequency
        mass = pin.crba(robot.model, self.data, self._q)
        mass = (np.triu(mass) + np.triu(mass, 1).T)[np.ix_(robot.arm_v, robot.arm_v)]
        wanted = mass @ (-(w**2) * (q - self.posture) - 2.0 * w * rate)
        jac = self.jacobian
        inverse_jt = np.linalg.solve(mass, jac.T)  # M^-1 J^T
        consistent = inverse_jt @ np.linalg.pinv(jac @ inverse_jt)  # J-bar
        return wanted - jac.T @ (consistent.T @ wanted)

    def diagnostics(self, force: np.ndarray) -> dict:
        """Return the law's view of the contact for the record."""
        return {
            "surface_normal": self.normal[:2].copy(),
            "measured_force": force,
            "touching": float(self.touching),
        }
