"""Tasks of the whole-body QP against finite differences and the library's own formulas."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close, cached_robot, random_coordinates

from locoman.control.platform_law import Gains
from locoman.control.qp import QpSettings, WholeBodyState, build_controller, build_qp, stack_tasks
from locoman.control.qp.tasks import (
    FrameTask,
    ManipulabilityTask,
    PostureTask,
    ReferencePointTask,
    YawDampingTask,
)
from locoman.errors import ParameterError
from locoman.model.reference import reference_point


@functools.cache
def setup(arm: str):
    robot = cached_robot(arm)
    return robot, reference_point(robot)


def random_state(arm: str, seed: int = 0) -> tuple[WholeBodyState, np.ndarray, np.ndarray]:
    """Return a state updated at a random (q, v) with v = S nu, and that (q, v)."""
    robot, ref = setup(arm)
    rng = np.random.default_rng(seed)
    state = WholeBodyState(robot, ref.position_platform)
    q = robot.coordinates.to_configuration(random_coordinates(robot, rng))
    v = state.S @ rng.normal(size=state.nx)
    state.update(q, v)
    return state, q, v


def position_along(state: WholeBodyState, frame_id: int, q: np.ndarray, v: np.ndarray, t: float):
    """Return the frame origin's world position at pin.integrate(q, t v)."""
    data = state.model.createData()
    pin.framesForwardKinematics(state.model, data, pin.integrate(state.model, q, t * v))
    return data.oMf[frame_id].translation.copy()


@pytest.mark.parametrize("arm", ["puma", "panda"])
def test_point_tasks_jacobian_and_drift_match_finite_differences(arm):
    """Along q(t) = integrate(q, t v) the velocity is v and dv/dt = 0, so the frame origin's
    first and second derivatives are J v and the drift (classical acceleration at dv = 0)."""
    state, q, v = random_state(arm)
    robot = state.robot
    tasks = [ReferencePointTask(state), FrameTask(robot.ee_frame_id, Gains())]
    h = 1e-4
    for task in tasks:
        p = [position_along(state, task.frame_id, q, v, t)[task.axes] for t in (-h, 0.0, h)]
        rate = (p[2] - p[0]) / (2 * h)
        acceleration = (p[2] - 2 * p[1] + p[0]) / h**2
        jac = task.compute_jacobian(state)
        assert_close(jac @ v, rate, 1e-7, f"{task.name}: J v")
        drift = state.frame_drift(task.frame_id)[task.axes]
        assert_close(drift, acceleration, 2e-5, f"{task.name}: dJ v")


def test_frame_task_error_is_the_pd_law():
    state, q, v = random_state("puma", seed=3)
    robot = state.robot
    gains = Gains(10.0, 0.8)
    task = FrameTask(robot.ee_frame_id, gains)
    target = state.frame_position(robot.ee_frame_id) + np.array([0.01, -0.02, 0.03])
    velocity, acceleration = np.array([0.1, 0.0, -0.1]), np.array([0.2, 0.3, 0.0])
    task.set_target(target, velocity, acceleration)
    rate = state.frame_velocity(robot.ee_frame_id)
    pd = acceleration + gains.kd * (velocity - rate) + gains.kp * np.array([0.01, -0.02, 0.03])
    assert_close(task.target_acceleration(state), pd, 1e-12, "PD acceleration")
    assert_close(
        task.compute_error(state),
        state.frame_drift(robot.ee_frame_id) - pd,
        1e-12,
        "error = drift - a*",
    )


def test_frame_task_without_target_says_so():
    state, _, _ = random_state("puma")
    task = FrameTask(state.robot.ee_frame_id, Gains())
    with pytest.raises(ParameterError, match="set_target"):
        task.compute_error(state)


@pytest.mark.parametrize("arm", ["puma", "panda", "planar2"])
def test_manipulability_gradient_matches_finite_differences_and_the_library(arm):
    state, q, v = random_state(arm, seed=1)
    robot, ref = setup(arm)
    task = ManipulabilityTask(state, robot.reference_manipulability, ref.manipulability)
    w, gradient = task.value_and_gradient(state)
    library_w, library_gradient = robot.reference_manipulability.value_and_gradient(q)
    assert_close(w, library_w, 1e-12, "w")
    assert_close(gradient, library_gradient, 1e-10, "closed form vs SVD form")
    h = 1e-6
    numeric = np.zeros(len(task.indices))
    for k, iv in enumerate(task.indices):
        step = np.zeros(state.nv)
        step[iv] = h
        plus = robot.reference_manipulability.value(pin.integrate(state.model, q, step))
        minus = robot.reference_manipulability.value(pin.integrate(state.model, q, -step))
        numeric[k] = (plus - minus) / (2 * h)
    assert_close(gradient, numeric, 1e-7 * max(1.0, np.max(np.abs(numeric))), "finite differences")


def test_manipulability_gradient_stays_finite_at_a_singular_arm():
    """The PUMA's stretched elbow (joint 3 at 90 deg) is singular: w = 0 there, and the closed
    form gives way to the SVD form."""
    robot, ref = setup("puma")
    state = WholeBodyState(robot, ref.position_platform)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v[2]] = np.pi / 2
    state.update(robot.coordinates.to_configuration(theta), np.zeros(state.nv))
    task = ManipulabilityTask(state, robot.reference_manipulability, ref.manipulability)
    w, gradient = task.value_and_gradient(state)
    library = robot.reference_manipulability.value_and_gradient(state.q)
    assert np.all(np.isfinite(gradient))
    assert w < 1e-12
    assert_close(w, library[0], 1e-12, "w at the singularity")
    assert_close(gradient, library[1], 1e-9, "gradient at the singularity")


def test_manipulability_task_climbs_the_gradient_with_damping():
    state, _, v = random_state("panda", seed=2)
    robot, ref = setup("panda")
    task = ManipulabilityTask(
        state, robot.reference_manipulability, ref.manipulability, gain=7.0, damping=3.0
    )
    _, gradient = task.value_and_gradient(state)
    target = 7.0 * gradient / ref.manipulability - 3.0 * v[task.indices]
    assert_close(-task.compute_error(state), target, 1e-12, "acceleration target")


def test_posture_task_is_a_joint_pd():
    state, _, v = random_state("puma", seed=4)
    robot, ref = setup("puma")
    gains = Gains(2.0, 0.5)
    task = PostureTask(state, ref.arm_configuration, gains)
    arm = robot.coordinates.from_configuration(state.q)[robot.arm_v]
    target = gains.kp * (ref.arm_configuration - arm) - gains.kd * v[robot.arm_v]
    assert_close(-task.compute_error(state), target, 1e-12, "posture acceleration")
    assert_close(task.compute_jacobian(state)[:, robot.arm_v], np.eye(robot.n_arm), 0.0, "J")


@pytest.mark.parametrize("arm", ["puma", "panda"])
def test_joint_tasks_on_the_diagonal_equal_the_stacked_least_squares(arm):
    """build_qp adds joint tasks to P's diagonal; the generic stack must give the same P, q."""
    robot, ref = setup(arm)
    controller = build_controller(robot, ref, QpSettings())
    state, q, v = random_state(arm, seed=5)
    controller.state.update(q, v)
    controller.task("platform").set_target(np.array([0.3, -0.1]))
    p = controller.state.frame_position(robot.ee_frame_id)
    controller.task("end_effector").set_target(p + 0.01, np.full(3, 0.1), np.zeros(3))
    tasks = controller.tasks.values()
    problem = build_qp(controller.state, tasks, regularization=0.0)
    jac, err = stack_tasks(controller.state, tasks)
    reduced = jac @ controller.state.S
    assert_close(problem.P, reduced.T @ reduced, 1e-9, "P")
    assert_close(problem.q, reduced.T @ err, 1e-9, "q")


def test_weights_are_validated_and_set_by_name():
    robot, ref = setup("puma")
    controller = build_controller(robot, ref, QpSettings())
    assert set(controller.weights()) == {
        "platform",
        "end_effector",
        "manipulability",
        "posture",
        "yaw_damping",
    }
    controller.set_weight("manipulability", 0.0)
    assert controller.task("manipulability").weight == 0.0
    with pytest.raises(ParameterError, match="weight of task 'posture'"):
        controller.set_weight("posture", -1.0)
    with pytest.raises(ParameterError, match="the controller's tasks are"):
        controller.set_weight("nope", 1.0)
    with pytest.raises(ParameterError, match="axes"):
        FrameTask(robot.ee_frame_id, Gains(), axes=(0, 0))


def test_yaw_damping_asks_for_a_decaying_turn_rate():
    state, _, v = random_state("puma", seed=6)
    task = YawDampingTask(state, damping=3.0, weight=1.0)
    jac = task.compute_jacobian(state)
    assert_close(jac @ v, v[2:3], 0.0, "J v is the yaw rate")
    assert_close(-task.compute_error(state), -3.0 * v[2:3], 1e-15, "target yaw acceleration")
