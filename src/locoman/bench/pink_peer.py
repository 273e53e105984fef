"""A peer in the same benchmark run: Pink's differential-IK step on the same mobile manipulator.

Pink (``pip install locoman[bench]``) solves a velocity-level QP: a frame task on
the end effector's position, a posture task, the model's configuration and
velocity limits, and here the wheels' rolling constraint :math:`A v = 0` as an
equality (a small Pink task whose Jacobian is the constraint matrix and whose
error is zero).  One step is what a Pink control loop does each period:
``Configuration.update(q)`` (forward kinematics and Jacobians), ``solve_ik`` with
DAQP through qpsolvers, and the integration ``pin.integrate(q, v dt)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from locoman.model.robot import MobileManipulator


def pink_available() -> str | None:
    """Return None if Pink can be imported, else the reason it cannot."""
    try:
        import pink  # noqa: F401
    except ImportError as exc:
        return f"Pink is not installed ({exc}); pip install 'locoman[bench]' adds it"
    return None


def _rolling_constraint(robot: MobileManipulator):
    """Return a Pink task :math:`A\\,\\Delta q = 0` for the wheels' rolling constraint."""
    from pink.tasks import Task

    matrix = robot.constraints.constraint_matrix(None)

    class RollingConstraint(Task):
        """The rolling constraint: Jacobian A (constant for a planar root), error 0."""

        def __init__(self) -> None:
            super().__init__(cost=0.0)

        def compute_error(self, configuration) -> np.ndarray:
            return np.zeros(matrix.shape[0])

        def compute_jacobian(self, configuration) -> np.ndarray:
            return matrix

        def __repr__(self) -> str:
            return f"RollingConstraint(rows={matrix.shape[0]})"

    return RollingConstraint()


def pink_stepper(
    robot: MobileManipulator,
    samples: list[tuple[np.ndarray, np.ndarray]],
    target: np.ndarray,
    posture: np.ndarray,
    period: float = 0.01,
) -> Callable[[int], float]:
    """Return a callable that runs one Pink step at sample ``i`` and returns its time [s].

    :param robot: the mobile manipulator (its model, as locoman's controller uses it).
    :param samples: configurations (q, v) to step through (v is not used by Pink).
    :param target: the end-effector position target [m] (world).
    :param posture: the posture task's target configuration q.
    :param period: the integration step dt [s].
    """
    import pink
    from pink.tasks import FrameTask, PostureTask

    model = robot.model
    configuration = pink.Configuration(model, model.createData(), samples[0][0])
    end_effector = FrameTask(robot.ee_frame, position_cost=1.0, orientation_cost=0.0)
    placement = configuration.get_transform_frame_to_world(robot.ee_frame).copy()
    placement.translation = target
    end_effector.set_target(placement)
    posture_task = PostureTask(cost=1e-3)
    posture_task.set_target(posture)
    tasks = [end_effector, posture_task]
    constraints = [_rolling_constraint(robot)]
    clock = time.perf_counter

    def step(i: int) -> float:
        q = samples[i % len(samples)][0]
        t0 = clock()
        configuration.update(q)
        velocity = pink.solve_ik(
            configuration, tasks, period, solver="daqp", constraints=constraints
        )
        pin.integrate(model, q, velocity * period)
        return clock() - t0

    return step
