"""The collision limit on the compiled path: its QP equals the Python limit's (the oracle)
to 1e-10, and its broad phase never drops a pair Coal finds within the influence distance."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close
from test_qp_in_place import assert_same_qp
from test_qp_problem import controller_at

from locoman.control.qp import collision_kernels as ck
from locoman.control.qp import solve_qp
from locoman.control.qp.solvers import DaqpBackend
from locoman.model.obstacles import Obstacle


def _world(robot, q) -> list[Obstacle]:
    """Return obstacles about the robot at q: a pillar, a yawed box, a sphere by the tip and
    a sliding box, within (or near) the influence distance of some geometry."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    base = data.oMi[1]
    tip = data.oMf[robot.ee_frame_id].translation

    def beside(x, y, z):
        return tuple(base.act(np.array([x, y, z])))

    return [
        Obstacle("cylinder", beside(0.0, 0.72, 0.6), (0.1, 1.2)),
        Obstacle("box", beside(0.85, -0.2, 0.3), (0.3, 0.4, 0.6), yaw=0.7),
        Obstacle("sphere", tuple(tip + np.array([0.0, 0.0, 0.25])), (0.05,)),
        Obstacle("box", beside(-0.9, 0.0, 0.2), (0.2, 0.2, 0.4), velocity=(0.3, 0.1, 0.0)),
    ]


def _controller_near_obstacles(arm: str, seed: int):
    controller, q, v = controller_at(arm, seed, world=_world)
    controller.limits["collision"].time = 0.4  # the sliding box has moved
    return controller, q, v


@pytest.mark.parametrize("arm", ["puma", "planar2", "panda", "kinova"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_compiled_collision_rows_equal_the_python_limit(arm, seed):
    controller, q, v = _controller_near_obstacles(arm, seed)
    compiled, limit = controller.compiled, controller.limits["collision"]
    assert compiled is not None and compiled.collision is not None
    assert compiled.update(q, v)
    rows = list(limit.last_pairs)
    reference = controller.build(q, v)  # the Python limit, build_qp
    assert rows, "some pair is within the influence distance"
    assert [p for p, _ in rows] == [p for p, _ in limit.last_pairs]
    assert_same_qp(compiled.to_problem(), reference, 1e-10)
    expected = solve_qp(reference, "daqp")
    solution = DaqpBackend().solve_in_place(compiled)
    assert expected.found and solution.found
    # several near-parallel rows can make nu_dot sensitive: 1e-10 relative to its size
    scale = max(1.0, float(np.max(np.abs(expected.x))))
    assert_close(solution.x, expected.x, 1e-10 * scale, "nu_dot")


def test_a_step_with_obstacles_stays_on_the_compiled_path():
    controller, q, v = _controller_near_obstacles("puma", 4)
    step = controller.step(q, v)
    assert step.found and step.problem is controller.compiled


@pytest.mark.parametrize(("arm", "states"), [("puma", 40), ("panda", 40), ("kinova", 6)])
def test_the_broad_phase_keeps_every_pair_coal_finds_close(arm, states):
    """Against Coal over every pair at random states (and times): no pair closer than its
    influence distance is ruled out, and far pairs are ruled out."""
    controller, q, _ = _controller_near_obstacles(arm, 7)
    collision = controller.compiled.collision
    collisions, influence = collision.limit.collisions, collision.limit._influence
    robot = controller.state.robot
    rng = np.random.default_rng(11)
    data = robot.model.createData()
    close_seen, ruled_out = 0, 0
    for _ in range(states):  # the Kinova's meshes make Coal slow: fewer states
        theta = np.zeros(robot.model.nv)
        theta[:3] = rng.normal(0.0, 0.25, 3)
        theta[robot.arm_v] = rng.uniform(-2.0, 2.0, robot.n_arm)
        q = pin.integrate(robot.model, controller.state.q, theta)
        t = rng.uniform(0.0, 1.0)
        pin.forwardKinematics(robot.model, data, q)
        collisions.place(data, t)
        n = ck.candidates(q, t, collision.ints, collision.floats, collision._candidates)
        kept = set(collision._candidates[:n].tolist())
        for position in range(len(collisions.pairs)):
            d = collisions.distance(position).min_distance
            if d < influence[position]:
                close_seen += 1
                assert position in kept, (position, d)
        ruled_out += len(collisions.pairs) - n
    assert close_seen > 0 and ruled_out > 0.5 * states * len(collisions.pairs)


def test_coal_gives_the_same_witness_points_whatever_came_before():
    controller, q, v = _controller_near_obstacles("puma", 1)
    collisions = controller.limits["collision"].collisions
    controller.state.update(q, v)
    collisions.place(controller.state.data)
    first = [np.array(collisions.distance(p).getNearestPoint1()) for p in range(12)]
    for p in range(len(collisions.pairs)):  # every other pair in between
        collisions.distance(p)
    again = [np.array(collisions.distance(p).getNearestPoint1()) for p in range(12)]
    assert_close(np.array(again), np.array(first), 0.0, "witness points")


def test_the_benchmark_room_has_no_close_pair_and_its_near_ring_has_some():
    """What the obstacle benchmark says of its worlds holds: in the room the broad phase rules
    every pair out (no Coal call, no row) at every state; the near ring gets rows."""
    from locoman.bench.obstacle_step import bench_obstacle_step

    result = bench_obstacle_step(counts=(5,), repeats=40, states=40)
    assert result["qp_step_obstacles_compiled"]
    assert result["coal_calls_5_obstacles_room_mean"] == 0.0
    assert result["collision_rows_5_obstacles_room_mean"] == 0.0
    assert result["collision_rows_5_obstacles_mean"] > 1.0
