"""The compiled QP step equals the Python tasks, limits and build_qp (the oracle) to 1e-10."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ALL_ARMS, assert_close
from test_qp_in_place import assert_same_qp, reference_torques
from test_qp_problem import controller_at

from locoman.control.qp import TaskWeights, solve_qp
from locoman.control.qp.compiled import CompiledQp
from locoman.control.qp.limits import Limit
from locoman.control.qp.solvers import DaqpBackend
from locoman.control.qp.tasks import Task
from locoman.model.jit import COMPILED_ENV

EVERY_PART = {
    "wheel_torque_limit": 2.0,
    "wheel_speed_limit": 3.0,
    "weights": TaskWeights(yaw_damping=0.5),
}
"""Every task on (yaw damping too) and every limit (wheel torque and speed caps)."""


def compiled_against_oracle(controller, q, v) -> CompiledQp:
    """Assert the compiled QP at (q, v) equals build_qp's and solves to the same nu_dot."""
    compiled = controller.compiled
    assert isinstance(compiled, CompiledQp)
    assert compiled.update(q, v)
    reference = controller.build(q, v)  # the Python tasks and limits, build_qp
    assert_same_qp(compiled.to_problem(), reference, 1e-10)
    expected = solve_qp(reference, "daqp")
    solution = DaqpBackend().solve_in_place(compiled)
    assert expected.found and solution.found
    assert_close(solution.x, expected.x, 1e-10, "nu_dot")
    return compiled


@pytest.mark.parametrize("arm", ALL_ARMS)
@pytest.mark.parametrize("seed", [1, 2])
def test_the_compiled_qp_equals_the_python_oracle_at_random_states(arm, seed):
    controller, q, v = controller_at(arm, seed, **EVERY_PART)
    compiled_against_oracle(controller, q, v)


@pytest.mark.parametrize("arm", ["puma", "panda", "planar2"])
def test_held_joints_and_weight_changes_in_the_compiled_qp(arm):
    """hold_arm's equality rows; a task switched off and on again re-lays the compiled QP out."""
    controller, q, v = controller_at(arm, 5, hold_arm=True, **EVERY_PART)
    for weight in (0.0, 0.3):
        controller.set_weight("manipulability", weight)
        controller.set_weight("end_effector", 100.0 - 50.0 * weight)
        compiled_against_oracle(controller, q, v)


@pytest.mark.parametrize("off", ["platform", "end_effector", "posture"])
def test_each_task_can_be_off_in_the_compiled_qp(off):
    controller, q, v = controller_at("panda", 9, **EVERY_PART)
    controller.set_weight(off, 0.0)
    compiled_against_oracle(controller, q, v)


@pytest.mark.parametrize("arm", ["puma", "kinova"])
def test_the_compiled_step_returns_the_oracle_torques(arm):
    controller, q, v = controller_at(arm, 3, **EVERY_PART)
    reference = controller.build(q, v)
    command = controller.step(q, v)
    assert command.found and command.problem is controller.compiled
    assert_close(command.acceleration, solve_qp(reference, "daqp").x, 1e-10, "nu_dot")
    state = controller.state
    torques = reference_torques(state, command.acceleration)
    assert_close(command.torques, torques, 1e-10 * max(1.0, np.max(np.abs(torques))), "tau")


class _Speed(Task):
    """A task written in Python: the first wheel's acceleration towards zero."""

    def compute_jacobian(self, state):
        jac = np.zeros((1, state.nv))
        jac[0, state.wheel_v[0]] = 1.0
        return jac

    def compute_error(self, state):
        return state.v[state.wheel_v[:1]]


class _Box(Limit):
    """A limit written in Python: the wheels' accelerations within 1 rad/s^2."""

    def compute_bounds(self, state):
        from locoman.control.qp.blocks import Bounds

        return Bounds("acceleration", slice(0, 2), -np.ones(2), np.ones(2))


@pytest.mark.parametrize("custom", ["task", "limit"])
def test_a_task_or_limit_written_in_python_runs_the_python_path(custom):
    from locoman.control.qp.whole_body_qp import WholeBodyQp

    base, q, v = controller_at("puma", 4)
    tasks, limits = list(base.tasks.values()), list(base.limits.values())
    if custom == "task":
        tasks.append(_Speed("wheel", 1.0))
    else:
        limits.append(_Box("wheel_box"))
    controller = WholeBodyQp(base.state, tasks, limits, DaqpBackend(), base.fallback)
    assert controller.compiled is None
    reference = controller.build(q, v)
    command = controller.step(q, v)
    assert command.found and command.problem is controller.qp
    assert_close(command.acceleration, solve_qp(reference, "daqp").x, 1e-10, "nu_dot")


def test_a_python_task_switched_on_later_hands_the_step_to_python():
    from locoman.control.qp.whole_body_qp import WholeBodyQp

    base, q, v = controller_at("ur5", 6)
    tasks = [*base.tasks.values(), _Speed("wheel", 0.0)]
    controller = WholeBodyQp(base.state, tasks, list(base.limits.values()), DaqpBackend(),
                             base.fallback)  # fmt: skip
    assert controller.step(q, v).problem is controller.compiled  # the Python task is off
    controller.set_weight("wheel", 2.0)
    reference = controller.build(q, v)
    command = controller.step(q, v)
    assert command.problem is controller.qp
    assert_close(command.acceleration, solve_qp(reference, "daqp").x, 1e-10, "nu_dot")


def test_a_singular_arm_takes_the_python_gradient():
    """The PUMA's stretched elbow (joint 3 at 90 deg): det(J J^T) ~ 0, the kernel hands the
    step to the SVD form of the Python task; the step equals the oracle."""
    controller, q, v = controller_at("puma", 8)
    robot = controller.state.robot
    theta = robot.coordinates.from_configuration(q)
    theta[robot.arm_v] = 0.0
    theta[robot.arm_v[2]] = np.pi / 2
    q = robot.coordinates.to_configuration(theta)
    assert not controller.compiled.update(q, v)
    reference = controller.build(q, v)
    command = controller.step(q, v)
    assert command.found and command.problem is controller.qp
    assert_close(command.acceleration, solve_qp(reference, "daqp").x, 1e-10, "nu_dot")


def test_the_compiled_path_can_be_switched_off(monkeypatch):
    monkeypatch.setenv(COMPILED_ENV, "0")
    controller, _, _ = controller_at("planar2", 1)
    assert controller.compiled is None


def test_targets_set_after_the_build_reach_the_compiled_qp():
    controller, q, v = controller_at("z1", 10, **EVERY_PART)
    controller.task("posture").target = controller.task("posture").target + 0.3
    controller.task("platform").set_target(np.array([0.5, -0.4]))
    compiled_against_oracle(controller, q, v)


def test_a_heading_set_after_the_build_reaches_the_compiled_qp():
    """The yaw task's heading target (a platform turning with the path) is read every step."""
    controller, q, v = controller_at("puma", 11, **EVERY_PART)
    controller.task("yaw_damping").set_heading(2.5, -0.3)
    compiled_against_oracle(controller, q, v)
