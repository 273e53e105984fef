"""The reduced QP over nu_dot equals the (qddot, tau, lambda) formulation; both respect A qddot."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import qpsolvers
from conftest import assert_close, cached_robot, random_coordinates

from locoman.control.qp import (
    QpSettings,
    TaskWeights,
    build_controller,
    build_full_qp,
    build_qp,
    describe_problem,
    solve_qp,
    split_full_solution,
)
from locoman.model.reference import reference_point

SOLVERS = list(qpsolvers.available_solvers)
FULL_SOLVERS = [s for s in SOLVERS if s in ("osqp", "proxqp")]  # P is only semi-definite


@functools.cache
def setup(arm: str):
    robot = cached_robot(arm)
    return robot, reference_point(robot)


def controller_at(arm: str, seed: int, world=None, **settings):
    """Return a controller updated at a random consistent state, with targets that need effort
    (and the obstacles ``world(robot, q)`` returns for that state, if given)."""
    robot, ref = setup(arm)
    rng = np.random.default_rng(seed)
    theta = random_coordinates(robot, rng)
    lo, hi = robot.arm_limits()
    theta[robot.arm_v] = np.clip(ref.arm_configuration + rng.normal(0, 0.2, robot.n_arm), lo, hi)
    q = robot.coordinates.to_configuration(theta)
    obstacles = world(robot, q) if world is not None else ()
    controller = build_controller(robot, ref, QpSettings(**settings), 0.01, obstacles)
    v = controller.state.S @ rng.normal(0, 0.5, controller.state.nx)
    controller.state.update(q, v)
    controller.task("platform").set_target(rng.normal(0, 1.0, 2))
    p = controller.state.frame_position(robot.ee_frame_id)
    controller.task("end_effector").set_target(
        p + rng.normal(0, 0.02, 3), rng.normal(0, 0.1, 3), np.zeros(3)
    )
    return controller, q, v


@pytest.mark.parametrize("solver", FULL_SOLVERS)
@pytest.mark.parametrize("arm", ["puma", "panda"])
def test_reduced_and_full_formulations_agree(arm, solver):
    """Same cost, same limits (a wheel torque limit active): same qddot and tau to 1e-6.

    The posture weight is raised to 1 here: with the default 1e-3, the PUMA's wrist roll (which
    moves no task point) is weighted by 1e-3 only, and OSQP's dual residual after polishing
    (~1e-6) divided by that curvature leaves it 1e-3 rad/s^2 off in the large formulation."""
    weights = TaskWeights(posture=1.0)
    controller, q, v = controller_at(arm, seed=7, wheel_torque_limit=2.0, weights=weights)
    state = controller.state
    tasks, limits = controller.tasks.values(), controller.limits.values()
    reduced = solve_qp(build_qp(state, tasks, limits), "daqp")
    assert reduced.found
    torques = state.torques(reduced.x)
    assert np.max(np.abs(torques[:2])) == pytest.approx(2.0, abs=1e-9), "the limit is active"
    full_problem = build_full_qp(state, tasks, limits)
    full = solve_qp(full_problem, solver, check_convexity=False)
    assert full.found
    acceleration, tau, _ = split_full_solution(state, full.x)
    assert_close(acceleration, state.S @ reduced.x, 1e-6, "qddot")
    assert_close(tau, torques, 1e-6, "tau")
    residual = full_problem.A @ full.x - full_problem.b
    assert_close(residual, np.zeros_like(residual), 1e-9, "dynamics and constraint equalities")


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solution_satisfies_the_differentiated_constraints(solver):
    for seed in range(3):
        controller, q, v = controller_at("panda", seed)
        state = controller.state
        solution = solve_qp(
            build_qp(state, controller.tasks.values(), controller.limits.values()), solver
        )
        assert solution.found
        assert state.constraint_residual(state.S @ solution.x) <= 1e-9


def test_torques_are_the_reduced_dynamics():
    """tau = S^T M S nu_dot + S^T h is what the plant needs to produce nu_dot (eq. (6))."""
    from locoman.sim.plants.full_plant import WholeBodyDynamics

    controller, q, v = controller_at("puma", seed=2)
    robot = controller.state.robot
    nu_dot = np.random.default_rng(0).normal(size=controller.state.nx)
    tau = controller.state.torques(nu_dot)
    theta = robot.coordinates.from_configuration(q)
    nu = v[controller.state.actuated_v]
    assert_close(WholeBodyDynamics(robot).acceleration(theta, nu, tau), nu_dot, 1e-9, "nu_dot")


def test_the_problem_is_a_printable_value():
    controller, q, v = controller_at("puma", seed=1)
    problem = controller.build(q, v)
    text = describe_problem(problem)
    n = controller.state.nx
    assert text.startswith(f"QP: {n} variables, 0 equalities, 12 inequality rows")
    assert "P =" in text and "lb =" in text
    assert np.all(np.linalg.eigvalsh(problem.P) > 0.0)


@pytest.mark.parametrize("arm", ["puma", "panda", "planar2"])
def test_the_elimination_identities_hold(arm):
    """S^T B = I and S^T A^T = 0 make tau affine in nu_dot (eq. (6)); Pinocchio's M is full."""
    import pinocchio as pin

    controller, q, _ = controller_at(arm, seed=3)
    state = controller.state
    assert_close(state.St @ state.B, np.eye(state.nx), 0.0, "S^T B")
    assert_close(state.St @ state.A.T, np.zeros((state.nx, state.A.shape[0])), 1e-15, "S^T A^T")
    upper = pin.crba(state.model, state.model.createData(), q)
    assert_close(state.mass, np.triu(upper) + np.triu(upper, 1).T, 1e-12, "M from computeAllTerms")


def test_passive_joints_are_refused():
    """A joint that is neither a wheel nor an arm joint cannot be actuated by the QP."""
    from dataclasses import replace as copy_with

    from locoman.control.qp import WholeBodyState
    from locoman.errors import ModelError

    robot, ref = setup("puma")
    three_joint_arm = copy_with(robot, arm_joints=robot.arm_joints[:3])
    with pytest.raises(ModelError, match="neither driving wheels nor arm joints"):
        WholeBodyState(three_joint_arm, ref.position_platform)
