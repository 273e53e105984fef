r"""A carrying robot's platform that keeps clear of its partner: the paper's law through a QP.

The paper's law (:class:`~locoman.control.paper_controller.PaperController`) knows nothing
of the other robot: two carrying platforms may drive into each other.
:class:`AvoidingPlatform` keeps the law and passes its wheel torques through a small QP
with the whole-body QP's ``collision`` limit
(:class:`~locoman.control.qp.limits.collision_limit.CollisionLimit`): the geometry the
wheels carry (:func:`platform_geometry`) is kept clear of the partner robot's whole
collision geometry (platform and arm, :class:`~locoman.model.partner_geometry.
PartnerGeometry`, at the partner's current pose and joints: a moving obstacle) and of the
world's obstacles.  Where no row binds the torques are the law's own, so a run differs
from the paper's law only where the limit acts:

.. math:: \min_{\dot\nu_w} \tfrac12 (\dot\nu_w - \dot\nu_w^{law})^T M_{ww}
    (\dot\nu_w - \dot\nu_w^{law}) \quad\text{s.t. the limit's rows},
    \qquad \tau_w = M_{ww}\dot\nu_w + h_w,

with :math:`M_{ww}, h_w` the wheels' block of the reduced dynamics with the arm held (as the
law models it) and :math:`\dot\nu_w^{law}` what the law's torques give there.

The arm stays what it is in the carrying application, compliant: its torques are the
load-sharing compensation.  The rows act through the wheels only; the robot's own links
are not watched (a self pair's distance does not change with the wheels), nor are its
arm's links against the partner (the object moves them, not the wheels): the arms are
kept apart by nobody, each platform is kept clear of the other robot.  A row no wheel
acceleration within the motors' reach satisfies is left out; at a step whose rows contradict
each other (two pairs asking for opposite turns) the law's torques are kept and the step is
counted (``relaxed``); the run's verdict is the scorers' (distances and contacts).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import pinocchio as pin

from locoman.control.command import Command
from locoman.control.paper_controller import PaperController
from locoman.control.qp.builder import collision_model
from locoman.control.qp.limits.collision_limit import CollisionLimit
from locoman.control.qp.settings import QpSettings
from locoman.control.qp.state import WholeBodyState
from locoman.control.settings import ControllerSettings, EstimatorSettings
from locoman.model.obstacles import Obstacle
from locoman.model.partner_geometry import PartnerGeometry
from locoman.sim.plants.motors import motor_ratings


def platform_geometry(robot):
    """Return ``robot`` with only the collision geometry its wheels carry: the platform's
    body, wheels and casters and what is fixed on them (an arm's base).

    A carrying arm is compliant and its hand goes where the object takes it: the QP's rows
    could not move its links away from anything, and a row that asks for it only makes the
    QP infeasible.  Its links stay obstacles for the partner's QP.
    """
    arm = {robot.model.getJointId(name) for name in robot.arm_joints}
    geometry = pin.GeometryModel()
    for obj in robot.collision_model.geometryObjects:
        if obj.parentJoint not in arm:
            geometry.addGeometryObject(obj)
    return replace(robot, collision_model=geometry)


def _without_self_pairs(qp: QpSettings) -> QpSettings:
    """Return the QP settings ``qp`` watching no pair of the robot's own links."""
    return replace(qp, collision=replace(qp.collision, self_collision=False))


class AvoidingPlatform:
    """The paper's law on the wheels, through a QP that keeps them clear of the partner.

    :param robot: this robot (the controller's model).
    :param reference: its P_r and preferred configuration.
    :param settings: its controller settings (gains, the QP's collision margins).
    :param estimator: delay, smoothing and odometry.
    :param period: the control period [s].
    :param link_faults: faults of the measurement link.
    :param free_arm: the arm's compliant torques (``torques(q, q_dot)``).
    :param partner: the other robot's geometry, updated every step from ``partner_state``.
    :param partner_state: returns the other robot's current state (``theta``, ``velocity``):
        what it reports of its pose and joints.
    :param obstacles: the world's obstacles.
    """

    def __init__(
        self,
        robot,
        reference,
        settings: ControllerSettings,
        estimator: EstimatorSettings,
        period: float,
        link_faults,
        free_arm,
        partner: PartnerGeometry,
        partner_state,
        obstacles: Sequence[Obstacle] = (),
    ) -> None:
        self.law = PaperController(robot, reference, settings, estimator, period, link_faults,
                                   free_arm=free_arm)  # fmt: skip
        watched = platform_geometry(robot)
        qp = _without_self_pairs(settings.qp)
        self.state = WholeBodyState(watched, reference.position_platform)
        collisions = collision_model(watched, reference, qp, obstacles, (partner,))
        self.limit = CollisionLimit(self.state, collisions, qp.collision)
        self.robot = robot
        stall = motor_ratings(robot).stall_torque[:2]
        self._reach = float(stall.min() / self.state.reduced_mass[[0, 1], [0, 1]].max())
        """The largest wheel acceleration [rad/s^2] the motors give at rest: stall torque
        over the wheel's inertia in the reduced dynamics (the arm at neutral)."""
        self.partner, self.partner_state = partner, partner_state
        self._theta = np.zeros(robot.model.nv)
        self.filtered = 0
        """Control steps at which the limit changed the law's wheel torques."""
        self.relaxed = 0
        """Control steps whose rows contradicted each other (the law's torques were kept)."""

    def reset(self, pose: np.ndarray, reading=None) -> None:
        """Start the odometry at ``pose`` (x_c, y_c, phi) [m, rad]."""
        self.law.reset(pose, reading)

    def step(self, t: float, reading, operator) -> Command:
        """Return the law's torques at ``t`` [s], the wheels' moved as little as the collision
        limit needs (in the metric of the wheels' inertia)."""
        other = self.partner_state()
        self.partner.update_coordinates(other.theta, other.velocity)
        command = self.law.step(t, reading, operator)
        diagnostics = dict(command.diagnostics)
        torques = command.torques.copy()
        state = self.state
        theta, robot = self._theta, self.robot
        theta[:3] = diagnostics["pose_estimate"]
        theta[robot.constraints.wheel_v] = reading.wheel_angles
        theta[robot.arm_v] = reading.arm_positions
        nu = np.concatenate([reading.wheel_rates, reading.arm_rates])
        state.update(robot.coordinates.to_configuration(theta), state.S @ nu)
        self.limit.time = t
        bounds = self.limit.compute_bounds(state)
        mass, bias = state.reduced_mass[:2, :2], state.reduced_bias[:2]
        nominal = np.linalg.solve(mass, torques[:2] - bias)  # the arm held, as the law models it
        matrix, lower = bounds.matrix[:, :2], bounds.lower
        with np.errstate(divide="ignore", invalid="ignore"):
            needed = (lower - matrix @ nominal) / np.linalg.norm(matrix, axis=1)
        # a row no wheel acceleration within the motors' reach can satisfy (a pair the
        # platform's motion barely changes: the partner's wrist beside the axle, a normal
        # across the heading) is beyond this robot: left to the scorers, never infeasible
        rows = np.isfinite(lower) & (needed <= self._reach)
        matrix, lower = matrix[rows], lower[rows]
        if np.all(matrix @ nominal >= lower):
            return Command(torques, diagnostics)
        wheels = closest_feasible(mass, nominal, matrix, lower)
        if wheels is None:  # rows that contradict each other: none is favoured
            self.relaxed += 1
            return Command(torques, diagnostics)
        self.filtered += 1
        torques[:2] = mass @ wheels + bias
        return Command(torques, diagnostics)

    def fault_counts(self) -> dict[str, int]:
        """Return the measurement link's counts."""
        return self.law.fault_counts()


def closest_feasible(
    mass: np.ndarray, nominal: np.ndarray, matrix: np.ndarray, lower: np.ndarray
) -> np.ndarray | None:
    r"""Return the x of two entries that minimizes :math:`(x - x_0)^T M (x - x_0)` subject to
    ``matrix`` x >= ``lower``, None if no x satisfies the rows.

    Exact by enumeration: a strictly convex QP in two variables has its optimum at the
    unconstrained point, on one row (the M-projection onto it) or at the corner of two rows;
    the feasible candidate of least cost is it.  (A general solver found none where this
    finds the answer: near-parallel rows of very different scales.)
    """
    inverse = np.linalg.inv(mass)
    candidates = [nominal]
    for a, b in zip(matrix, lower, strict=True):
        along = inverse @ a
        candidates.append(nominal + along * (b - a @ nominal) / (a @ along))
    for i in range(len(lower)):
        for j in range(i + 1, len(lower)):
            pair = matrix[[i, j]]
            if abs(np.linalg.det(pair)) > 1e-12 * np.abs(pair).max() ** 2:
                candidates.append(np.linalg.solve(pair, lower[[i, j]]))
    scale = 1e-9 * (1.0 + np.abs(lower))
    feasible = [x for x in candidates if np.all(matrix @ x >= lower - scale)]
    if not feasible:
        return None
    return min(feasible, key=lambda x: (x - nominal) @ mass @ (x - nominal))


def platform_controller(
    kind: str, robot, reference, scenario, estimator: EstimatorSettings, free_arm, partner,
    partner_state,
):  # fmt: skip
    """Return the platform controller of one carrying robot: the paper's law (``kind``
    ``"paper"``, blind to the partner and the obstacles) or the avoiding QP (``"qp"``).

    :param scenario: the master's :class:`~locoman.sim.scenario.Scenario` (gains, period,
        link faults, the world's obstacles).
    :param partner: the other robot (its model is read, never changed).
    """
    base = scenario
    if kind == "paper":
        return PaperController(
            robot, reference, base.controller, estimator, base.loop.period, base.faults.link,
            free_arm=free_arm,
        )  # fmt: skip
    return AvoidingPlatform(
        robot, reference, base.controller, estimator, base.loop.period, base.faults.link,
        free_arm, PartnerGeometry(partner), partner_state, base.obstacles,
    )  # fmt: skip
