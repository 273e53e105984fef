r"""A plant with contact physics: the robot in MuJoCo, wheels and casters on the floor.

Nothing here assumes rolling: the wheels push on the floor through friction, so they
can slip, and the platform's pose is whatever MuJoCo integrates.  The controller's
Pinocchio model and this plant come from the same URDF (see
:mod:`locoman.sim.plants.mujoco_model`); ``tests/test_mujoco_plant.py`` checks that the two
engines agree where they must.

The operator either pulls the guided point through an :class:`OperatorSpring` (an
operator whose registration says it pulls: a force at the point, computed by MuJoCo every
physics step from the hand, which moves on with its velocity within a control period) or
does not touch the robot (the path is the controller's business, as it is for the QP
controller that drives the arm itself).

Dof maps: MuJoCo's free joint has velocities (world linear velocity of the
``base_link`` origin, body-frame angular velocity); Pinocchio's planar joint has
(base-frame linear velocity, yaw rate).  Wheels and arm joints map by name.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from locoman.errors import ParameterError, UnstableSimulationError
from locoman.model.robot import MobileManipulator
from locoman.sim.kinds import operator_kind
from locoman.sim.operator_spring import OperatorSpring
from locoman.sim.plants.motors import MotorRatings, motor_ratings
from locoman.sim.plants.mujoco_model import (
    WRIST_FORCE,
    WRIST_TORQUE,
    ContactSettings,
    MujocoModel,
    SceneAddition,
    build_mujoco_model,
)
from locoman.sim.plants.mujoco_motors import MujocoMotors, wheel_inverse_inertia, wheels_grip
from locoman.sim.plants.mujoco_robot import platform_floor
from locoman.sim.plants.mujoco_settle import settle
from locoman.sim.plants.mujoco_warnings import MujocoWarnings
from locoman.sim.plants.plant import OperatorAction, PlantState, SensorReading


def unstable_error(start: float, period: float, why: str, setting: str):
    """Return the error of a run that went unstable in the period from ``start`` [s]."""
    return UnstableSimulationError(
        f"the simulation went unstable at t = {start:.3f}-{start + period:.3f} s, under "
        f"{setting} ({why}); this is a numerical failure, not an outcome of the run: take a "
        "smaller physics step, or lower torque limits or gains",
        time=start,
    )


def unwrapped_pose(data, base: int, previous_phi: float) -> np.ndarray:
    """Return the base body's planar pose (x [m], y [m], phi [rad]), phi unwrapped to lie within
    pi of ``previous_phi`` (the heading keeps counting turns, as the paper's phi does)."""
    yaw = yaw_of_quaternion(data.xquat[base])
    phi = previous_phi + math.remainder(yaw - previous_phi, 2.0 * math.pi)
    return np.array([data.xpos[base, 0], data.xpos[base, 1], phi])


def yaw_of_quaternion(quat: np.ndarray) -> float:
    """Return the heading [rad] of a (w, x, y, z) unit quaternion, in (-pi, pi]."""
    w, x, y, z = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class MujocoPlant:
    """The robot simulated by MuJoCo (implements :class:`locoman.sim.plants.plant.Plant`).

    :param robot: the controller's robot; the plant reads the same URDF.
    :param contact: physics step and contact parameters (friction mu, stiffness...).
    :param period: the control period [s] that :meth:`step` is called with.
    :param operator: the operator's registered name: one that pulls drags the guided point
        through a spring-damper to the hand; any other does not touch the robot.
    :param spring: the operator's hold, for an operator that pulls.
    :param arm_damping: viscous damping of every arm joint [N m s/rad], integrated
        implicitly by MuJoCo (a brake or a damped gearbox; 0: none).
    :param platform_held: fix the platform where :meth:`reset` puts it (a fixed-base arm).
    :param scene: additions to the world (:class:`SceneAddition`): a tool, a moving surface.
        Sensors named ``wrist_force`` and ``wrist_torque`` are read into the wrench.
    :param ratings: the wheel and arm motors (default: :func:`motor_ratings` of ``robot``).
    :param mass_scale: factor on the platform body's mass and inertia in this plant only
        (a model error, as on the other plants).
    :raises ParameterError: an unknown operator mode, a mass scale that is not > 0, or a
        physics step that does not divide the period.
    """

    def __init__(
        self,
        robot: MobileManipulator,
        contact: ContactSettings | None = None,
        period: float = 0.01,
        operator: str = "path",
        spring: OperatorSpring | None = None,
        arm_damping: float = 0.0,
        platform_held: bool = False,
        scene: Sequence[SceneAddition] = (),
        ratings: MotorRatings | None = None,
        mass_scale: float = 1.0,
    ) -> None:
        self.pulls = operator_kind(operator).pulls
        if not (math.isfinite(mass_scale) and mass_scale > 0.0):
            raise ParameterError(f"mass_scale must be a finite number > 0, got {mass_scale!r}")
        if not (math.isfinite(arm_damping) and arm_damping >= 0.0):
            raise ParameterError(
                f"arm damping must be finite and >= 0 [N m s/rad], got {arm_damping!r}"
            )
        self.contact = contact or ContactSettings()
        self.period = float(period)
        self.substeps = self.contact.substeps(self.period)
        self.robot, self.operator = robot, operator
        self.spring = spring or OperatorSpring()
        self.warnings = MujocoWarnings()
        self.scene = tuple(scene)
        self.mj: MujocoModel = build_mujoco_model(robot, self.contact, platform_held, self.scene)
        self.model = self.mj.model
        for addition in self.scene:
            addition.attach(self.model)
        self._wrench = self._wrench_addresses()
        self.model.dof_damping[self.mj.joint_dofs[2:]] = arm_damping
        self.ratings = ratings or motor_ratings(robot)
        dofs = self.mj.joint_dofs
        self.motors = MujocoMotors(
            self.model, self.mj.motors, dofs, self.ratings,
            wheel_inverse_inertia(self.model, dofs), self.period,
        )  # fmt: skip
        self.motors.enabled[:2] = not platform_held  # bolted down, its wheel motors off
        self.saturated = np.zeros(2 + robot.n_arm, dtype=bool)
        self.data = mujoco.MjData(self.model)
        if mass_scale != 1.0:
            self._scale_platform(mass_scale)
        self._twist = np.zeros(6)
        self._n = 2 + robot.n_arm
        self._set_spring(self.spring if self.pulls else OperatorSpring(1.0, 0.0))
        self._phi = 0.0
        self._wheel_v = robot.constraints.wheel_v
        self._wheel_bodies = self.model.geom_bodyid[self.mj.wheel_geoms]
        self._wheel_axes = self.model.jnt_axis[self.model.dof_jntid[self.mj.joint_dofs[:2]]]
        self._radius = self.model.geom_size[self.mj.wheel_geoms, 0]
        self._floor = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._floor_height = float(self.model.geom_pos[self._floor, 2])
        # the hand is in the controller's world, whose ground is the platform frame's plane;
        # MuJoCo's floor is at z = 0, below a platform frame that is not on the ground
        self._hand_lift = np.array([0.0, 0.0, -platform_floor(robot)])

    def _scale_platform(self, factor: float) -> None:
        """Scale the base body's mass and (principal) inertia, then MuJoCo's constants that
        derive from them (subtree masses, the constraint solver's inverse weights)."""
        base = self.mj.base_body
        self.model.body_mass[base] *= factor
        self.model.body_inertia[base] *= factor
        mujoco.mj_setConst(self.model, self.data)

    def setting(self) -> str:
        """Return the physical settings an instability is reported under."""
        c, wheel = self.contact, self.ratings.stall_torque[0]
        text = (
            f"friction mu = {c.friction:g}, physics step {c.timestep:g} s, wheel torque limit "
            f"{wheel:g} N m"
        )
        if self.pulls:
            text += (
                f", operator stiffness {self.spring.stiffness:g} N/m and damping "
                f"{self.spring.damping:g} N s/m"
            )
        return text

    def _wrench_addresses(self) -> np.ndarray | None:
        """Return the sensordata addresses of the wrist force then torque, or None."""
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, n)
               for n in (WRIST_FORCE, WRIST_TORQUE)]  # fmt: skip
        if min(ids) < 0:
            return None
        return np.concatenate([self.model.sensor_adr[i] + np.arange(3) for i in ids])

    def _set_spring(self, spring: OperatorSpring) -> None:
        """Give the operator actuators (after the motors) their stiffness and damping."""
        on = 1.0 if self.pulls else 0.0
        k, d = spring.stiffness * on, spring.damping * on
        hand = slice(self._n, self._n + 3)
        self.model.actuator_gainprm[hand, 0] = k
        self.model.actuator_biasprm[hand, :3] = (0.0, -k, -d)

    @property
    def time(self) -> float:
        """Return the simulated time [s]."""
        return float(self.data.time)

    def reset(self, theta: np.ndarray) -> None:
        """Put the robot at rest at ``theta`` (controller coordinates), wheels on the floor."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        theta = np.asarray(theta, dtype=float)
        x, y, phi = theta[:3]
        pose = (x, y, 0.0, math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2))
        if self.mj.held:
            m.body_pos[self.mj.base_body], m.body_quat[self.mj.base_body] = pose[:3], pose[3:]
        else:
            d.qpos[:7] = pose
        d.qpos[self.mj.wheel_qpos] = theta[self._wheel_v]
        d.qpos[self.mj.arm_qpos] = theta[self.robot.arm_v]
        self._phi = float(phi)
        for addition in self.scene:
            addition.advance(m, d)
        if not self.mj.held:
            settle(m, d, self._floor, self._floor_height)
        mujoco.mj_kinematics(m, d)
        d.act[:] = d.site_xpos[self.mj.grip_site]  # the hand holds the point: no force yet
        with self.warnings.collecting():
            mujoco.mj_forward(m, d)
        self._warnings = self._warning_count()
        self.saturated[:] = False
        self.motors.reset()
        self.warnings.clear()

    def apply_operator(self, action: OperatorAction) -> None:
        """Move the operator's hand to ``action`` and on at its mid-period velocity.

        The spring's rest point is ``hand + (D/K) hand_velocity``, so that the force is
        K (hand - p) + D (hand_velocity - dp/dt) with the damping on the relative velocity.
        """
        if not self.pulls:
            return
        hand, velocity = self.spring.hand(action.targets(), self.period)
        lead = self.spring.damping / self.spring.stiffness
        self.data.act[:] = hand + self._hand_lift + lead * velocity
        self.data.ctrl[self._n :] = velocity

    def step(self, torques: np.ndarray, dt: float) -> None:
        """Advance by ``dt`` [s] with the wheel and arm ``torques`` [N m] held.

        :raises ParameterError: ``dt`` is not the control period, or bad torques.
        :raises UnstableSimulationError: the state went non-finite or MuJoCo warned.
        """
        if abs(dt - self.period) > 1e-12 * self.period:
            raise ParameterError(f"the MuJoCo plant steps by its period {self.period} s, got {dt}")
        torques = np.asarray(torques, dtype=float)
        if torques.shape != (self._n,) or not np.all(np.isfinite(torques)):
            raise ParameterError(
                f"torques must be {self._n} finite values (wheels, then arm joints), got "
                f"{torques!r}"
            )
        m, d = self.model, self.data
        start = d.time
        grips = np.zeros(self._n, dtype=bool)
        grips[:2] = wheels_grip(m, d, self.mj.wheel_geoms, self._radius, self.wheel_slip(), torques)
        self.saturated = self.motors.apply(d, torques, grips)
        with self.warnings.collecting():
            if self.scene:  # kinematic bodies move every physics step, not once a period
                for _ in range(self.substeps):
                    for addition in self.scene:
                        addition.advance(m, d)
                    mujoco.mj_step(m, d)
            else:
                mujoco.mj_step(m, d, nstep=self.substeps)
            self._check(start)
            # mj_step leaves positions, sensors and accelerations one physics step behind
            # the state it integrated to: bring them up to date for the readings.
            mujoco.mj_forward(m, d)

    def _warning_count(self) -> int:
        return int(self.data.warning.number.sum())

    def _check(self, start: float) -> None:
        d = self.data
        warned = self._warning_count() > self._warnings
        if warned or not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            texts = "; ".join(self.warnings.texts) or "MuJoCo warned"
            why = texts if warned else "the state is not finite"
            self.warnings.clear()
            raise unstable_error(start, self.period, why, self.setting())

    def _pose(self) -> np.ndarray:
        pose = unwrapped_pose(self.data, self.mj.base_body, self._phi)
        self._phi = float(pose[2])
        return pose

    def read_sensors(self) -> SensorReading:
        """Return the encoders (wheels, arm joints), the ideal pose sensor and the wrist
        wrench (force [N], torque [N m] in the sensor's site frame) if there is one."""
        data = self.data.sensordata
        readings = data[: 2 * self._n].reshape(-1, 2)
        return SensorReading(
            time=self.time,
            wheel_angles=readings[:2, 0].copy(),
            wheel_rates=readings[:2, 1].copy(),
            arm_positions=readings[2:, 0].copy(),
            arm_rates=readings[2:, 1].copy(),
            pose=self._pose(),
            wrench=None if self._wrench is None else data[self._wrench].copy(),
        )

    def wheel_slip(self) -> np.ndarray:
        """Return the (2, 2) slip [m/s]: (longitudinal, lateral) speed of each wheel's
        material point at its floor contact, right wheel first."""
        m, d = self.model, self.data
        slip = np.zeros((2, 2))
        twist = self._twist
        for k in range(2):
            geom, body = self.mj.wheel_geoms[k], self._wheel_bodies[k]
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, body, twist, 0)
            wx, wy, wz, vx, vy, _ = twist.tolist()
            origin = d.xpos[body]
            cx, cy, cz = d.geom_xpos[geom].tolist()
            # the contact point, below the sphere's centre, relative to the body's origin
            px, py, pz = cx - origin[0], cy - origin[1], cz - self._radius[k] - origin[2]
            speed_x = vx + wy * pz - wz * py
            speed_y = vy + wz * px - wx * pz
            axle = d.xmat[body].reshape(3, 3) @ self._wheel_axes[k]
            norm = math.hypot(axle[0], axle[1])
            ax, ay = axle[0] / norm, axle[1] / norm  # lateral; forward is lateral x e_z
            slip[k] = (speed_x * ay - speed_y * ax, speed_x * ax + speed_y * ay)
        return slip

    def operator_force(self) -> np.ndarray:
        """Return the (3,) force [N] the operator's hand applies at the guided point now."""
        return self.data.actuator_force[self._n : self._n + 3].copy()

    def true_state(self) -> PlantState:
        """Return the true coordinates and rates; ``extras``: ``operator_force`` (3,) [N],
        ``wheel_slip`` (4,) [m/s] (longitudinal right, left, lateral right, left), the
        base's height [m] and tilt [rad]."""
        d, robot = self.data, self.robot
        theta = np.zeros(robot.model.nv)
        theta[:3] = self._pose()
        theta[self._wheel_v] = d.qpos[self.mj.wheel_qpos]
        theta[robot.arm_v] = d.qpos[self.mj.arm_qpos]
        dofs = self.mj.joint_dofs
        velocity = np.zeros(robot.model.nv)  # Pinocchio's: planar part in the base frame
        c, s = math.cos(theta[2]), math.sin(theta[2])
        if not self.mj.held:
            vx, vy = d.qvel[0], d.qvel[1]
            velocity[:3] = (c * vx + s * vy, -s * vx + c * vy, d.qvel[5])
        velocity[self._wheel_v] = d.qvel[dofs[:2]]
        velocity[robot.arm_v] = d.qvel[dofs[2:]]
        slip = self.wheel_slip()
        tilt = math.acos(max(-1.0, min(1.0, d.xmat[self.mj.base_body, 8])))
        extras = {
            "operator_force": self.operator_force(),
            "wheel_slip": slip.T.ravel(),
            "base_height_m": float(d.xpos[self.mj.base_body, 2]),
            "base_tilt_rad": tilt,
            "motor_saturation": np.array([self.saturated[:2].any(), self.saturated[2:].any()]),
        }
        for addition in self.scene:
            extras.update(addition.extras(self.model, d))
        return PlantState(theta=theta, nu=d.qvel[dofs].copy(), velocity=velocity, extras=extras)
