r"""Two mobile manipulators and one rigid object in one MuJoCo world, the object welded to both.

Each robot is the spec of :func:`~locoman.sim.plants.mujoco_model.robot_spec` (its floor
removed), attached under a name prefix (``master/``, ``slave/``); the world has one
floor and the object, a free box.  Each hand (the robot's end-effector body) holds the
object through a MuJoCo weld equality anchored at the grasp point, the object's end.
The grasp is the end effector (the arm's last link), so that the whole wrist lies
between the object and the platform: a grasp on the guided point of an arm whose guided
point is its wrist centre (the PUMA) would leave the wrist out and lock the arm.
MuJoCo's equalities are soft: the weld's ``solref`` time constant
(:class:`Grip`) sets how stiff the grasp is, a wrist and fingers that give a few
millimetres under load, not a perfectly rigid joint.

The grasp force is the weld's constraint force, checked after every physics step: a
grasp that has to transmit more than :attr:`Grip.limit` lets go (its weld is
deactivated through ``data.eq_active``), so a drop is a physical event: the object
hangs from the other hand or falls to the floor, which it collides with.  Each release
is kept as a :class:`Release` (who, when, the force that broke the grip).

The world is the :class:`~locoman.sim.loop.World` of the one loop: each robot's plant is
its :class:`RobotInWorld` view, and the world's own record (:data:`WORLD_CHANNELS`: the
grasp wrenches, the object's pose, the motors at their limit) is :meth:`CarryWorld.sample`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from locoman.applications.carry.contacts import CarryContacts
from locoman.applications.carry.robot_in_world import RobotInWorld
from locoman.errors import ParameterError
from locoman.model.obstacles import Obstacle
from locoman.model.robot import MobileManipulator
from locoman.sim.plants.motors import motor_ratings
from locoman.sim.plants.mujoco_model import (
    ContactSettings,
    configure_world,
    locate,
    robot_spec,
)
from locoman.sim.plants.mujoco_motors import MujocoMotors, wheel_inverse_inertia
from locoman.sim.plants.mujoco_plant import unstable_error
from locoman.sim.plants.mujoco_robot import FLOOR_BIT
from locoman.sim.plants.mujoco_warnings import MujocoWarnings
from locoman.sim.record import Channel

OBJECTS = {"bar": (0.04, 0.04), "box": (0.40, 0.30)}
"""Cross-section (width, height) [m] of each object shape; its length is the third size."""

ROLES = ("master", "slave")

WORLD_CHANNELS: tuple[Channel, ...] = (
    Channel("grasp_force", ("master_f_x", "master_f_y", "master_f_z",
                            "slave_f_x", "slave_f_y", "slave_f_z"), "N",
            "the force each hand applies on the object (world frame): its weld's force"),
    Channel("grasp_torque", ("master_m_x", "master_m_y", "master_m_z",
                             "slave_m_x", "slave_m_y", "slave_m_z"), "N m",
            "the torque each hand applies on the object about its grasp (world frame)"),
    Channel("object_centre", ("object_x", "object_y", "object_z"), "m", "the object's centre"),
    Channel("object_axis", ("object_axis_x", "object_axis_y", "object_axis_z"), "-",
            "unit vector along the object, from the master's grasp to the slave's"),
    Channel("object_grasp", ("object_grasp_x", "object_grasp_y", "object_grasp_z"), "m",
            "the object's master-end grasp point: where the path should carry it"),
    Channel("internal_force", ("internal_force",), "N",
            "f_int = (f_m - f_s) . e / 2 along the object (> 0: squeezed)"),
    Channel("motor_saturation", ("master_saturated", "slave_saturated"), "-",
            "1 where a motor of the master (the slave) was at its limit in the period"),
)  # fmt: skip
"""What the carrying world records of itself every period, beside each robot's channels."""

ROBOT_CHANNELS: tuple[Channel, ...] = (
    Channel("guided_point", ("guided_x", "guided_y", "guided_z"), "m",
            "where MuJoCo has the robot's guided point", source="state"),
    Channel("grasp_point", ("grasp_x", "grasp_y", "grasp_z"), "m",
            "where MuJoCo has the robot's grasping hand (its end effector)", source="state"),
)  # fmt: skip
"""What each carrying robot records beyond the record schema."""


@dataclass(frozen=True)
class CarriedObject:
    """The object the two robots carry: a uniform box grasped at the centres of its ends."""

    shape: str = "bar"
    """bar (1.5 m x 4 cm x 4 cm) or box (a 40 cm x 30 cm cross-section)."""
    mass: float = 10.0
    """[kg]."""
    length: float = 1.5
    """Distance between the two grasps, the object's ends [m]."""

    def __post_init__(self) -> None:
        if self.shape not in OBJECTS:
            raise ParameterError(
                f"unknown object {self.shape!r}; choose one of {', '.join(OBJECTS)}"
            )
        if not (isinstance(self.mass, (int, float)) and math.isfinite(self.mass)):
            raise ParameterError(f"the object's mass must be a number > 0 kg, got {self.mass!r}")
        if self.mass <= 0.0:
            raise ParameterError(f"the object's mass must be > 0 kg, got {self.mass!r}")
        if not (math.isfinite(self.length) and self.length > 0.0):
            raise ParameterError(f"the object's length must be > 0 m, got {self.length!r}")

    @property
    def weight(self) -> float:
        """Return the object's weight m g [N]."""
        return self.mass * 9.81

    def half_sizes(self) -> np.ndarray:
        """Return the box's half sizes [m] along its axis (grasp to grasp), across, up."""
        width, height = OBJECTS[self.shape]
        return 0.5 * np.array([self.length, width, height])


@dataclass(frozen=True)
class Grip:
    """The welds that hold the object: their softness and the force a grasp can transmit."""

    time_constant: float = 0.01
    """The weld's ``solref`` time constant [s]: a soft grasp (>= 2 physics steps)."""
    limit: float = 200.0
    """Grip force limit [N]: a grasp asked for more lets go (the order of an electric
    parallel gripper's rated grip times friction with the load)."""

    def __post_init__(self) -> None:
        for name in ("time_constant", "limit"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f"grip {name} must be a positive number, got {value!r}")


@dataclass(frozen=True)
class Release:
    """A grasp letting go of the object: which hand, when, under what force."""

    hand: int
    """0: the master's, 1: the slave's."""
    time: float
    """[s]."""
    force: float
    """The force the grasp was asked to transmit when it let go [N]."""


def _add_object(world: mujoco.MjSpec, obj: CarriedObject) -> None:
    body = world.worldbody.add_body(name="object")
    body.add_freejoint(name="object_free")
    body.add_geom(
        name="object_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=obj.half_sizes(),
        mass=obj.mass, contype=FLOOR_BIT, conaffinity=0, rgba=[0.8, 0.5, 0.2, 1.0],
    )  # fmt: skip  # a dropped object lands on the floor


class CarryWorld:
    """Both robots, the object and the welds, compiled; readings and truths per robot.

    :param robots: master's and slave's robots (each its own Pinocchio model).
    :param obj: the carried object.
    :param grip: the welds.
    :param contact: physics step and contact parameters of the floor.
    :param period: the control period [s] (the motors are set once a period).
    :param wheel_holds: each robot's wheel torque limit [N m] where it is not the motors'
        rating (None: the rating), e.g. a parked platform's brakes.
    :param obstacles: the world's obstacles; they and both robots' collision geometries are
        geoms whose contacts MuJoCo reports (:attr:`contacts`).
    """

    def __init__(
        self,
        robots: tuple[MobileManipulator, MobileManipulator],
        obj: CarriedObject,
        grip: Grip,
        contact: ContactSettings,
        period: float,
        wheel_holds: tuple[float | None, float | None] = (None, None),
        obstacles: Sequence[Obstacle] = (),
    ) -> None:
        if grip.time_constant < 2.0 * contact.timestep:
            raise ParameterError(
                f"the grip's time constant {grip.time_constant} s is shorter than two physics "
                f"steps ({2.0 * contact.timestep} s): raise it"
            )
        self.warnings = MujocoWarnings()
        world = mujoco.MjSpec()
        configure_world(world, contact, held=False)
        self.contacts = CarryContacts(obstacles, ROLES)
        for k, (role, robot) in enumerate(zip(ROLES, robots, strict=True)):
            child = robot_spec(robot, contact)
            child.delete(child.geom("floor"))
            self.contacts.add_robot(child, k, robot)
            world.attach(child, prefix=f"{role}/", frame=world.worldbody.add_frame())
        _add_object(world, obj)
        self.contacts.add_obstacles(world)
        for role, robot in zip(ROLES, robots, strict=True):
            world.add_equality(
                name=f"{role}_grasp", type=mujoco.mjtEq.mjEQ_WELD,
                objtype=mujoco.mjtObj.mjOBJ_BODY, name1=f"{role}/{robot.ee_frame}",
                name2="object", solref=[grip.time_constant, 1.0],
            )  # fmt: skip
        self.model = world.compile()
        self.data = mujoco.MjData(self.model)
        self.contacts.attach(self.model)
        self.obj, self.grip, self.contact = obj, grip, contact
        self.substeps = contact.substeps(period)
        self.hand_bodies = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"{role}/{robot.ee_frame}")
            for role, robot in zip(ROLES, robots, strict=True)
        ]
        self.robots = tuple(
            RobotInWorld(
                robot,
                locate(self.model, robot, prefix=f"{role}/"),
                self.model,
                self.data,
                period,
                hand,
            )  # fmt: skip
            for role, robot, hand in zip(ROLES, robots, self.hand_bodies, strict=True)
        )
        self.motors = [
            MujocoMotors(
                self.model, view.mj.motors, view.mj.joint_dofs, motor_ratings(robot, hold),
                wheel_inverse_inertia(self.model, view.mj.joint_dofs), period,
            )
            for view, robot, hold in zip(self.robots, robots, wheel_holds, strict=True)
        ]  # fmt: skip
        self.releases: list[Release] = []
        self._saturated = np.zeros(2)  # master's, slave's: a motor at its limit last period
        self.object_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "object")
        self._object_qpos = self.model.jnt_qposadr[self.model.body_jntadr[self.object_body]]

    def reset(self, initials) -> None:
        """Put both robots at rest at ``initials`` and the object in both hands, welds
        unstrained.

        The object's axis runs from the master's grasp to the slave's, level across.
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.eq_active[:] = 1
        self.releases = []
        for motors in self.motors:
            motors.reset()
        self._saturated = np.zeros(2)
        for view, theta in zip(self.robots, initials, strict=True):
            view.reset(theta)
        mujoco.mj_kinematics(m, d)
        grasps = [d.xpos[h].copy() for h in self.hand_bodies]
        axis = grasps[1] - grasps[0]
        if np.linalg.norm(axis) < 1e-9:
            raise ParameterError("the two grasps coincide: place the robots apart")
        yaw = math.atan2(axis[1], axis[0])
        pitch = -math.atan2(axis[2], math.hypot(axis[0], axis[1]))
        quat = np.zeros(4)
        mujoco.mju_euler2Quat(quat, np.array([yaw, pitch, 0.0]), "zyx")
        a = self._object_qpos
        d.qpos[a : a + 3] = 0.5 * (grasps[0] + grasps[1])
        d.qpos[a + 3 : a + 7] = quat
        mujoco.mj_kinematics(m, d)
        self._set_welds(grasps)
        for view in self.robots:
            view.hold_operator()
        self.contacts.reset()
        self.contacts.advance(m, d)
        mujoco.mj_forward(m, d)

    def _set_welds(self, grasps: list[np.ndarray]) -> None:
        """Weld each hand to the object where they are now, anchored at the grasp point."""
        m, d, o = self.model, self.data, self.object_body
        for k, h in enumerate(self.hand_bodies):
            rotation = d.xmat[o].reshape(3, 3)
            anchor = rotation.T @ (grasps[k] - d.xpos[o])
            relpos = d.xmat[h].reshape(3, 3).T @ (grasps[k] - d.xpos[h])  # the anchor, hand frame
            relquat, inverse = np.zeros(4), np.zeros(4)
            mujoco.mju_negQuat(inverse, d.xquat[h])
            mujoco.mju_mulQuat(relquat, inverse, d.xquat[o])
            m.eq_data[k, :10] = np.concatenate([anchor, relpos, relquat])

    def grasp_wrenches(self) -> np.ndarray:
        """Return the (2, 6) wrench [N, N m] each hand (master, slave) applies on the object,
        world frame, force first: the welds' constraint forces.

        MuJoCo puts the equality rows first (``ne`` of them), six per active weld; a weld's
        force acts on its first body (the hand), so the hand's on the object is minus it.
        """
        d = self.data
        ids, forces = d.efc_id[: d.ne], d.efc_force[: d.ne]
        wrenches = np.zeros((2, 6))
        for k in range(2):
            rows = forces[ids == k]
            if rows.size == 6:
                wrenches[k] = -rows
        return wrenches

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the object's centre [m] and rotation matrix (world frame)."""
        d, o = self.data, self.object_body
        return d.xpos[o].copy(), d.xmat[o].reshape(3, 3).copy()

    def unstable(self) -> bool:
        """Return whether MuJoCo warned of an unstable or non-finite state since the reset."""
        d = self.data
        return bool(d.warning.number.sum()) or not (
            np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
        )

    def grasp_forces(self) -> np.ndarray:
        """Return the (2,) force [N] each grasp (master, slave) transmits now (0: let go)."""
        return np.linalg.norm(self.grasp_wrenches()[:, :3], axis=1)

    def step(self, torques, dt: float) -> None:
        """Advance by one control period ``dt`` [s] (the one the world was built for) with
        both robots' ``torques`` [N m] held through their motors.

        After each physics step a grasp asked for more than the grip limit lets go.

        :raises UnstableSimulationError: MuJoCo found the state unstable (a numerical
            failure, never an outcome of the run: the time and the settings are named).
        """
        m, d = self.model, self.data
        t = float(d.time)
        saturated = [motors.apply(d, tau) for motors, tau in zip(self.motors, torques, strict=True)]
        with self.warnings.collecting():
            for _ in range(self.substeps):
                mujoco.mj_step(m, d)
                self._release_overloaded()
                self.contacts.advance(m, d)
            mujoco.mj_forward(m, d)
        self._saturated = np.array([float(np.any(flags)) for flags in saturated])
        if self.unstable():
            c = self.contact
            raise unstable_error(
                t, dt, "MuJoCo found the state unstable",
                f"friction mu = {c.friction:g}, physics step {c.timestep:g} s, object mass "
                f"{self.obj.mass:g} kg",
            )  # fmt: skip

    def sample(self) -> dict:
        """Return the world's own truth now: grasp wrenches, the object's pose, and whether
        a motor of each robot was at its limit in the last period."""
        wrenches = self.grasp_wrenches()
        centre, rotation = self.object_pose()
        return {
            "grasp_force": wrenches[:, :3].ravel(),
            "grasp_torque": wrenches[:, 3:].ravel(),
            "object_centre": centre,
            "object_axis": rotation[:, 0],
            "object_grasp": centre - self.obj.half_sizes()[0] * rotation[:, 0],
            "motor_saturation": self._saturated.copy(),
        }

    def _release_overloaded(self) -> None:
        forces = self.grasp_forces()
        for k in np.flatnonzero(forces > self.grip.limit):
            if self.data.eq_active[k]:
                self.data.eq_active[k] = 0
                self.releases.append(Release(int(k), float(self.data.time), float(forces[k])))
