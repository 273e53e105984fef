"""Assemble the whole-body controller of the QP mode from the robot and its settings."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from locoman.control.qp.whole_body_qp import WholeBodyQp
from locoman.model.collision import CollisionModel, shipped_srdf
from locoman.model.obstacles import Obstacle
from locoman.model.reference import ReferencePoint, arm_configuration
from locoman.model.robot import MobileManipulator

from .fallback import SafeStop
from .limits import CollisionLimit, JointHold, PositionLimit, TorqueLimit, VelocityLimit
from .settings import QpSettings
from .solvers import make_solver
from .state import WholeBodyState
from .tasks import (
    FrameTask,
    ManipulabilityTask,
    PostureTask,
    ReferencePointTask,
    YawDampingTask,
)

_UNBOUNDED = 1e300  # URDF loaders store "no limit" as inf or as the largest double


def actuator_effort(robot: MobileManipulator, settings: QpSettings) -> np.ndarray:
    """Return the torque limit per actuator [N m] (right wheel, left wheel, arm); inf for none."""
    independent = robot.constraints.independent_v
    effort = np.array(robot.model.effortLimit, dtype=float)[independent]
    effort[effort >= _UNBOUNDED] = np.inf
    if settings.wheel_torque_limit is not None:
        effort[:2] = settings.wheel_torque_limit
    return effort


def build_controller(
    robot: MobileManipulator,
    reference: ReferencePoint,
    settings: QpSettings,
    period: float = 0.01,
    obstacles: Sequence[Obstacle] = (),
) -> WholeBodyQp:
    """Return the controller with the tasks platform, end_effector, manipulability, posture,
    yaw_damping (each weighted by ``settings.weights``, by name).

    Limits: ``torque`` (every actuator), ``position`` and ``velocity`` (arm joints,
    from the model), ``wheel_speed`` if ``settings.wheel_speed_limit`` is set, and
    ``hold`` (nu_dot_arm = 0) if ``settings.hold_arm``, ``collision`` (robot-obstacle and,
    with ``settings.collision.self_collision``, self pairs) if there are ``obstacles``.
    ``period`` [s] is the control period, the step of the limits' look-ahead.
    """
    state = WholeBodyState(robot, reference.position_platform)
    weights = settings.weights
    tasks = [
        ReferencePointTask(state, weights.platform),
        FrameTask(robot.ee_frame_id, settings.end_effector_gains, weight=weights.end_effector),
        ManipulabilityTask(
            state,
            robot.reference_manipulability,
            reference.manipulability,
            settings.manipulability_gain,
            settings.manipulability_damping,
            weights.manipulability,
        ),
        PostureTask(state, reference.arm_configuration, settings.posture_gains, weights.posture),
        YawDampingTask(state, settings.yaw_damping, weights.yaw_damping),
    ]
    effort = actuator_effort(robot, settings)
    lower, upper = robot.arm_limits()
    limits = [
        TorqueLimit(state, effort),
        PositionLimit(
            state,
            lower,
            upper,
            period,
            settings.position_horizon,
            settings.position_margin,
        ),
    ]
    rates = np.array(robot.model.velocityLimit, dtype=float)[robot.arm_v]
    bounded = np.flatnonzero((rates > 0.0) & (rates < _UNBOUNDED))
    if len(bounded):
        limits.append(
            VelocityLimit(
                state,
                robot.arm_v[bounded],
                rates[bounded],
                period,
                settings.velocity_scale,
            )
        )
    if settings.wheel_speed_limit is not None:
        wheels = robot.constraints.wheel_v
        limits.append(
            VelocityLimit(
                state,
                wheels,
                np.full(2, settings.wheel_speed_limit),
                period,
                settings.velocity_scale,
                name="wheel_speed",
            )
        )
    if settings.hold_arm:
        limits.append(JointHold(state, robot.arm_v))
    if obstacles:
        limits.append(
            CollisionLimit(
                state, collision_model(robot, reference, settings, obstacles), settings.collision
            )
        )
    solver = make_solver(settings.solver, settings.native)
    fallback = SafeStop(state, effort, settings.fallback_rate)
    return WholeBodyQp(state, tasks, limits, solver, fallback, settings.regularization)


def collision_model(
    robot: MobileManipulator,
    reference: ReferencePoint,
    settings: QpSettings,
    obstacles: Sequence[Obstacle],
    partners: Sequence = (),
) -> CollisionModel:
    """Return the collision model the QP watches: the pairs the arm's SRDF disables (when it
    ships one) and self pairs already within their influence distance in the preferred
    configuration are left out (links close by design, such as a wrist's neighbours, would
    hold rows at every step)."""
    collision = settings.collision
    return CollisionModel(
        robot,
        obstacles,
        collision.self_collision,
        srdf=shipped_srdf(robot),
        preferred=arm_configuration(robot, reference.arm_configuration),
        self_clearance=collision.self_influence,
        partners=partners,
    )
