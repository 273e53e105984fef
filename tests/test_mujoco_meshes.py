"""The robot's collision meshes in MuJoCo: MuJoCo's contacts agree with Coal's distances."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from coal import BVHModelBase as BVH
from conftest import assert_close, cached_robot

from locoman.model.collision import CollisionModel
from locoman.model.obstacles import Obstacle
from locoman.model.reference import reference_point
from locoman.sim.plants.mujoco_obstacles import ObstacleScene
from locoman.sim.plants.mujoco_plant import MujocoPlant

RADIUS = 0.04
TOLERANCE = 0.002
"""MuJoCo's contact is asked to agree with Coal's sign this far either side of 0 [m]: the
mesh is the same (Coal's vertices), MuJoCo collides its convex hull."""


def _theta(robot):
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference_point(robot).arm_configuration
    return theta


def _sphere_near(robot, theta, link: str, gap: float) -> Obstacle:
    """Return a sphere ``gap`` from the mesh of ``link`` (along Coal's normal at its witness),
    in the horizontal direction away from the platform's centre."""
    index = [o.name for o in robot.collision_model.geometryObjects].index(link)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
    geometry_data = pin.GeometryData(robot.collision_model)
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, geometry_data)
    centre = geometry_data.oMg[index].translation
    away = np.array([centre[0], centre[1], 0.0]) + [0.0, 1e-3, 0.0]
    away /= np.linalg.norm(away)
    probe = Obstacle("sphere", tuple(centre + 0.5 * away), (RADIUS,))
    collisions = CollisionModel(robot, [probe], self_collision=False)
    pin.forwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
    collisions.place(data)
    position = next(p for p, pair in enumerate(collisions.pairs) if pair.first == index)
    result = collisions.distance(position)
    witness, normal = np.asarray(result.getNearestPoint1()), np.asarray(result.normal)
    return Obstacle("sphere", tuple(witness + (RADIUS + gap) * normal), (RADIUS,))


@pytest.mark.parametrize("gap", [TOLERANCE, -TOLERANCE])
@pytest.mark.parametrize("link", ["panda/panda_link4_0", "panda/panda_link6_0"])
def test_mujoco_touches_a_mesh_exactly_when_coal_does(link, gap):
    """A sphere ``gap`` from one of the Panda's mesh links: MuJoCo reports a contact between
    that link's mesh geom and the sphere exactly when Coal's distance of the pair is <= 0,
    as deep as Coal says."""
    robot = cached_robot("panda")
    theta = _theta(robot)
    sphere = _sphere_near(robot, theta, link, gap)
    index = [o.name for o in robot.collision_model.geometryObjects].index(link)
    collisions = CollisionModel(robot, [sphere], self_collision=False)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
    collisions.place(data)
    position = next(p for p, pair in enumerate(collisions.pairs) if pair.first == index)
    distance = collisions.distance(position).min_distance
    assert_close(distance, gap, 1e-6, "Coal's distance")
    scene = ObstacleScene([sphere], robot)
    plant = MujocoPlant(robot, period=0.01, scene=[scene])
    assert scene.left_out == [], "every Panda geometry reaches MuJoCo"
    plant.reset(theta)
    m, d = plant.model, plant.data
    pair = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
            for name in (f"robot_collision_{index}", "obstacle_0")}  # fmt: skip
    depths = [-c.dist for c in d.contact[: d.ncon] if {int(c.geom1), int(c.geom2)} == pair]
    assert bool(depths) == (distance <= 0.0), (distance, depths)
    if depths:
        assert_close(max(depths), -distance, 0.5 * TOLERANCE, "penetration depth")


def test_meshes_touch_neither_the_floor_nor_the_robot():
    robot = cached_robot("panda")
    plant = MujocoPlant(robot, period=0.01, scene=[ObstacleScene([], robot)])
    model = plant.model
    meshes = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
              and model.geom(g).name.startswith("robot_collision")]  # fmt: skip
    bvh = [o for o in robot.collision_model.geometryObjects if isinstance(o.geometry, BVH)]
    assert len(meshes) == len(bvh) == 9
    others = [g for g in range(model.ngeom) if not model.geom(g).name.startswith("robot_coll")]
    for g in meshes:
        for h in others:
            assert not model.geom_contype[g] & model.geom_conaffinity[h]
            assert not model.geom_contype[h] & model.geom_conaffinity[g]
        assert model.geom_conaffinity[g] == 0, "robot geoms never collide with each other"
