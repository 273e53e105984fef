"""The world's obstacles as MuJoCo geoms: MuJoCo's own contacts report any collision.

:class:`ObstacleScene` is a :class:`~locoman.sim.plants.mujoco_model.SceneAddition`.  A
static obstacle is a geom of the world body; a moving one a body on three slide joints
whose positions and velocities are set before every physics step (a mocap body has no
velocity, so contact damping against it would be wrong).  The robot's collision
geometry (the boxes, cylinders and spheres of its Pinocchio collision model, and its
meshes as mesh geoms) is added to its bodies as massless geoms that touch the obstacles
and nothing else (the floor keeps its wheel and caster contacts); MuJoCo's contacts are
counted independently of locoman's distances.  A geometry MuJoCo cannot take is left out
and named in :attr:`ObstacleScene.left_out`.
"""

from __future__ import annotations

from collections.abc import Sequence

import coal
import mujoco
import numpy as np
import pinocchio as pin

from locoman.model.obstacles import Obstacle

from .mujoco_robot import link_name, platform_supports

OBSTACLE_BIT = 2
"""The contact bit robot geoms (contype) and obstacles (conaffinity) share."""
_DENSITY = 500.0  # kg/m^3: a moving obstacle needs mass for its joints; its motion is imposed


class ObstacleScene:
    """The obstacles in the MuJoCo world, and the count of robot-obstacle contacts.

    :param obstacles: the world's obstacles.
    :param robot: the robot whose collision geometry goes onto its MuJoCo bodies.
    """

    def __init__(self, obstacles: Sequence[Obstacle], robot) -> None:
        self.obstacles = tuple(obstacles)
        self.robot = robot
        self.left_out: list[str] = []
        """Robot geometries MuJoCo does not get (neither a primitive nor a mesh)."""
        self.mass = 0.0
        self.contact_steps = 0
        """Physics steps with at least one robot-obstacle contact."""
        self.deepest = 0.0
        """The deepest robot-obstacle penetration MuJoCo reported [m] (>= 0)."""
        self._moving: list[tuple[Obstacle, np.ndarray, np.ndarray]] = []

    def add_to(self, spec: mujoco.MjSpec) -> None:
        """Add the robot's collision geometry and one geom per obstacle."""
        self.left_out = add_robot_geometry(spec, self.robot, OBSTACLE_BIT, 0)
        self.add_obstacles(spec)

    def add_obstacles(self, spec: mujoco.MjSpec) -> None:
        """Add one geom per obstacle (a moving one on a body with three slide joints)."""
        for k, obstacle in enumerate(self.obstacles):
            name = f"obstacle_{k}"
            if obstacle.moving:
                body = spec.worldbody.add_body(name=f"{name}_body")
                for axis, letter in zip(np.eye(3), "xyz", strict=True):
                    body.add_joint(name=f"{name}_{letter}", type=mujoco.mjtJoint.mjJNT_SLIDE,
                                   axis=axis)  # fmt: skip
                parent, position = body, np.zeros(3)
            else:
                parent, position = spec.worldbody, np.array(obstacle.center)
            geom = parent.add_geom(name=name, pos=position, contype=0, conaffinity=OBSTACLE_BIT,
                                   density=_DENSITY, **_shape(obstacle))  # fmt: skip
            geom.quat = [np.cos(obstacle.yaw / 2), 0.0, 0.0, np.sin(obstacle.yaw / 2)]
            if obstacle.moving:
                self.mass += _DENSITY * _volume(obstacle)

    def attach(self, model: mujoco.MjModel) -> None:
        """Find the obstacles' geoms and the moving ones' slide joints."""
        self._geoms = set()
        self._moving = []
        for k, obstacle in enumerate(self.obstacles):
            self._geoms.add(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"obstacle_{k}"))
            if obstacle.moving:
                joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"obstacle_{k}_{a}")
                          for a in "xyz"]  # fmt: skip
                self._moving.append(
                    (obstacle, model.jnt_qposadr[joints].copy(), model.jnt_dofadr[joints].copy())
                )
        self._floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._is_obstacle = np.zeros(model.ngeom, dtype=bool)
        self._is_obstacle[list(self._geoms)] = True

    def advance(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Count the last step's robot-obstacle contacts; put the moving obstacles in place."""
        self._count(data)
        for obstacle, qpos, dofs in self._moving:
            data.qpos[qpos] = obstacle.center_at(data.time)
            data.qvel[dofs] = obstacle.velocity

    def _count(self, data: mujoco.MjData) -> None:
        if not data.ncon:
            return
        # one vectorized pass: a Python loop over the contacts cost ~1 ms a physics step
        geoms, dist = data.contact.geom, data.contact.dist
        obstacle = self._is_obstacle[geoms]
        floor = (geoms == self._floor).any(axis=1)
        touching = obstacle.any(axis=1) & ~obstacle.all(axis=1) & ~floor
        if touching.any():
            self.contact_steps += 1
            self.deepest = max(self.deepest, float(-dist[touching].min()))

    def extras(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """Return nothing per sample: the counts are read after the run."""
        return {}


def add_robot_geometry(
    spec: mujoco.MjSpec, robot, contype: int, conaffinity: int, name: str = "robot_collision"
) -> list[str]:
    """Add ``robot``'s collision geometry to its bodies in ``spec`` as massless geoms of these
    contact bits (group 3, hidden by default); return the geometries left out.

    Primitives become MuJoCo's primitives; a mesh (STL, Collada: the vertices and triangles
    Coal loaded, already scaled) becomes a mesh geom, which MuJoCo collides as its convex
    hull; a shape of neither kind (an octree, a height field) is left out.
    """
    model = robot.model
    floor, _ = platform_supports(robot)
    left_out = []
    for k, obj in enumerate(robot.collision_model.geometryObjects):
        shape = _robot_shape(obj.geometry) or _mesh(spec, obj.geometry, f"{name}_{k}_mesh")
        if shape is None:
            left_out.append(obj.name)
            continue
        joint = obj.parentJoint
        position = np.asarray(obj.placement.translation, dtype=float)
        if joint == 1:  # the platform's body frame is moved down onto the floor
            position = position - [0.0, 0.0, floor]
        quat = pin.Quaternion(obj.placement.rotation)
        geom = spec.body(link_name(model, joint)).add_geom(
            name=f"{name}_{k}", pos=position, quat=[quat.w, quat.x, quat.y, quat.z],
            contype=contype, conaffinity=conaffinity, group=3, **shape,
        )  # fmt: skip
        geom.mass = 0.0
    return left_out


def _mesh(spec: mujoco.MjSpec, shape, name: str) -> dict | None:
    """Add the mesh of a Coal BVH model to ``spec``; return the geom's type and mesh name
    (None for another shape or a mesh of fewer than four vertices)."""
    if not isinstance(shape, coal.BVHModelBase) or shape.num_vertices < 4:
        return None
    vertices = np.asarray(shape.vertices(), dtype=float)
    faces = [shape.tri_indices(i) for i in range(shape.num_tris)]
    mesh = spec.add_mesh(name=name)
    mesh.uservert = vertices.ravel().tolist()
    mesh.userface = [int(t[i]) for t in faces for i in range(3)]
    # the geom is massless: its inertia must not depend on the mesh being closed
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    return {"type": mujoco.mjtGeom.mjGEOM_MESH, "meshname": name}


def _robot_shape(shape) -> dict | None:
    """Return MuJoCo's type and size of a Coal primitive, None for another shape."""
    if isinstance(shape, coal.Box):
        return {"type": mujoco.mjtGeom.mjGEOM_BOX, "size": list(shape.halfSide)}
    if isinstance(shape, coal.Cylinder):
        return {"type": mujoco.mjtGeom.mjGEOM_CYLINDER,
                "size": [shape.radius, shape.halfLength, 0.0]}  # fmt: skip
    if isinstance(shape, coal.Sphere):
        return {"type": mujoco.mjtGeom.mjGEOM_SPHERE, "size": [shape.radius, 0.0, 0.0]}
    return None


def _shape(obstacle: Obstacle) -> dict:
    half = [0.5 * s for s in obstacle.size]
    if obstacle.shape == "box":
        return {"type": mujoco.mjtGeom.mjGEOM_BOX, "size": half}
    if obstacle.shape == "cylinder":
        return {"type": mujoco.mjtGeom.mjGEOM_CYLINDER, "size": [obstacle.size[0], half[1], 0.0]}
    return {"type": mujoco.mjtGeom.mjGEOM_SPHERE, "size": [obstacle.size[0], 0.0, 0.0]}


def _volume(obstacle: Obstacle) -> float:
    size = obstacle.size
    if obstacle.shape == "box":
        return float(np.prod(size))
    if obstacle.shape == "cylinder":
        return float(np.pi * size[0] ** 2 * size[1])
    return float(4.0 / 3.0 * np.pi * size[0] ** 3)
