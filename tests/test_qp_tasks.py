"""Tasks of the whole-body QP against finite differences, a second algorithm, and the closed-form
response each task is designed to give when it alone drives the robot."""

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


def task_acceleration(state: WholeBodyState, tasks, q: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Return the wheel and arm accelerations that minimise the tasks' cost alone (no limits)."""
    state.update(q, state.S @ nu)
    problem = build_qp(state, tasks, regularization=1e-12)
    return np.linalg.lstsq(problem.P, -problem.q, rcond=None)[0]


def closed_loop(state: WholeBodyState, tasks, q, nu, duration: float, dt: float, observe):
    """Return ``observe(state)`` along the motion that the tasks alone command, integrated by
    RK4 in (q, nu) from (q, nu) for ``duration`` [s]: one row per step, the start included.

    v = S nu with S constant (the differential drive in the platform frame), so the motion is
    the robot's own: the test compares it with the closed-form response a task is designed to
    give, an independent truth for its error, Jacobian and drift together."""
    model, S = state.model, state.S
    state.update(q, S @ nu)
    rows = [observe(state)]
    for _ in range(int(round(duration / dt))):
        k1 = task_acceleration(state, tasks, q, nu)
        n2 = nu + k1 * dt / 2
        k2 = task_acceleration(state, tasks, pin.integrate(model, q, S @ (nu * dt / 2)), n2)
        n3 = nu + k2 * dt / 2
        k3 = task_acceleration(state, tasks, pin.integrate(model, q, S @ (n2 * dt / 2)), n3)
        n4 = nu + k3 * dt
        k4 = task_acceleration(state, tasks, pin.integrate(model, q, S @ (n3 * dt)), n4)
        q = pin.integrate(model, q, S @ (nu + 2 * n2 + 2 * n3 + n4) * (dt / 6))
        nu = nu + (k1 + 2 * k2 + 2 * k3 + k4) * (dt / 6)
        state.update(q, S @ nu)
        rows.append(observe(state))
    return np.array(rows)


def pd_response(gains: Gains, e0: np.ndarray, de0: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Return e(t) of e'' + kd e' + kp e = 0 from (e0, de0), by the matrix exponential."""
    from scipy.linalg import expm

    system = np.array([[0.0, 1.0], [-gains.kp, -gains.kd]])
    return np.array([(expm(system * t) @ np.vstack([e0, de0]))[0] for t in times])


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


def test_frame_task_makes_the_end_effector_error_decay_as_its_pd_law():
    """Alone, the task drives the end effector to a still target 3.7 cm away along
    e'' + kd e' + kp e = 0 (kp = 10, kd = 0.8: underdamped), from a random moving start.
    Measured: 3e-11 m from the closed form over 2 s; RK4 at 2 ms errs far below 1e-9 m."""
    state, q, _ = random_state("puma", seed=3)
    nu = np.random.default_rng(1).normal(size=state.nx) * 0.1
    state.update(q, state.S @ nu)
    frame = state.robot.ee_frame_id
    gains = Gains(10.0, 0.8)
    target = state.frame_position(frame) + np.array([0.01, -0.02, 0.03])
    e0, de0 = state.frame_position(frame) - target, state.frame_velocity(frame).copy()
    task = FrameTask(frame, gains)
    task.set_target(target, np.zeros(3), np.zeros(3))
    dt = 2e-3
    errors = closed_loop(state, [task], q, nu, 2.0, dt, lambda s: s.frame_position(frame) - target)
    expected = pd_response(gains, e0, de0, dt * np.arange(len(errors)))
    assert_close(errors, expected, 1e-9, "end-effector error against the PD closed form")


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


def test_manipulability_task_climbs_to_the_preferred_configuration():
    """Alone, from an arm pose where w = 0.88 w_max, the task's gradient ascent with damping
    brings the arm to the maximum the reference-point search found: w rises to w_max within
    1e-4 relative, and the arm comes to rest there (the search's optimum is the truth)."""
    robot, ref = setup("planar2")
    state = WholeBodyState(robot, ref.position_platform)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = ref.arm_configuration + np.array([0.4, -0.5])
    q = robot.coordinates.to_configuration(theta)
    task = ManipulabilityTask(
        state, robot.reference_manipulability, ref.manipulability, gain=7.0, damping=3.0
    )
    nu = np.zeros(state.nx)
    ratio = closed_loop(
        state, [task], q, nu, 8.0, 1e-2,
        lambda s: (robot.reference_manipulability.value(s.q) / ref.manipulability,
                   np.linalg.norm(s.v[robot.arm_v])),
    )  # fmt: skip
    assert ratio[0, 0] < 0.9
    assert ratio[-1, 0] == pytest.approx(1.0, abs=1e-4)
    assert ratio[-1, 1] < 1e-3  # at rest at the optimum [rad/s]


def test_posture_task_makes_each_joint_follow_its_pd_law():
    """Alone, the task brings each arm joint to the preferred configuration along
    e'' + kd e' + kp e = 0 (kp = 2, kd = 0.5), from a random pose and joint rates; the wheels,
    which it does not name, keep their speeds.  Measured with RK4 at 5 ms: 1.2e-9 rad from
    the closed form (it halves with the step squared)."""
    state, q, _ = random_state("puma", seed=4)
    robot, ref = setup("puma")
    nu = np.random.default_rng(2).normal(size=state.nx) * 0.2
    gains = Gains(2.0, 0.5)
    task = PostureTask(state, ref.arm_configuration, gains)
    arm = robot.coordinates.from_configuration(q)[robot.arm_v]
    arm_nu = [state.x_of_v[int(i)] for i in robot.arm_v]
    dt = 5e-3
    joints = closed_loop(
        state, [task], q, nu, 3.0, dt,
        lambda s: robot.coordinates.from_configuration(s.q)[robot.arm_v] - ref.arm_configuration,
    )  # fmt: skip
    expected = pd_response(
        gains, arm - ref.arm_configuration, nu[arm_nu], dt * np.arange(len(joints))
    )
    assert_close(joints, expected, 3e-9, "joint errors against the PD closed form")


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


def test_yaw_damping_makes_the_turn_rate_decay_exponentially():
    """Alone, the task makes the platform's yaw rate decay as omega0 exp(-k t) (k = 3 / s)
    while it drives: the closed form of omega' = -k omega, to 1e-9 rad/s over 2 s."""
    state, q, _ = random_state("puma", seed=6)
    nu = np.zeros(state.nx)
    nu[:2] = (1.0, -0.5)  # the right wheel forwards, the left backwards: a turn
    task = YawDampingTask(state, damping=3.0, weight=1.0)
    dt = 1e-2
    omega = closed_loop(state, [task], q, nu, 2.0, dt, lambda s: s.v[2])
    assert abs(omega[0]) > 0.1
    expected = omega[0] * np.exp(-3.0 * dt * np.arange(len(omega)))
    assert_close(omega, expected, 1e-9, "yaw rate against omega0 exp(-k t)")


def test_yaw_task_with_a_heading_turns_the_platform_onto_it_as_its_pd_law():
    """Given a fixed heading phi_d, alone, the task makes phi follow phi'' = -k_phi phi' +
    k_h (phi_d - phi): critically damped at k_phi = 2, k_h = 1, phi_d - phi = e0 (1 + t)
    exp(-t) from rest, to 1e-8 rad over 3 s (a heading across +-pi wraps the error)."""
    state, q, _ = random_state("puma", seed=7)
    phi0 = float(np.arctan2(q[3], q[2]))
    task = YawDampingTask(state, damping=2.0, weight=1.0, heading_gain=1.0)
    target = phi0 + 0.8 - 2.0 * np.pi  # 0.8 rad ahead, given one turn off
    task.set_heading(target, 0.0)
    dt = 1e-2
    phi = closed_loop(state, [task], q, np.zeros(state.nx), 3.0, dt, lambda s: np.arctan2(
        s.q[3], s.q[2]
    ))  # fmt: skip
    t = dt * np.arange(len(phi))
    error = np.remainder(target - phi + np.pi, 2.0 * np.pi) - np.pi
    assert_close(error, 0.8 * (1.0 + t) * np.exp(-t), 1e-8, "heading error against e0 (1+t) e^-t")


def test_the_path_heading_is_the_tangent_nearest_the_platform_and_turns_with_curvature():
    """A circle of radius R at speed s: the tangent's direction, forwards or backwards,
    whichever is nearer the platform's heading, turning at s / R; a hand at rest: none."""
    from locoman.control.qp_controller import path_heading

    radius, speed, angle = 2.0, 0.1, 0.7  # on the circle at polar angle 0.7, anticlockwise
    velocity = speed * np.array([-np.sin(angle), np.cos(angle), 0.0])
    acceleration = -(speed**2 / radius) * np.array([np.cos(angle), np.sin(angle), 0.0])
    tangent = angle + np.pi / 2
    heading, rate = path_heading(velocity, acceleration, 1.9)
    assert_close([heading, rate], [tangent, speed / radius], 1e-12, "forwards")
    heading, rate = path_heading(velocity, acceleration, tangent + np.pi - 0.2 + 4 * np.pi)
    assert_close([heading, rate], [tangent + 5 * np.pi, speed / radius], 1e-12, "backwards")
    assert path_heading(np.zeros(3), acceleration, 0.3) == (None, 0.0)
