"""A carrying robot's platform driven by the whole-body QP, which keeps it clear of its partner.

The paper's law (:class:`~locoman.control.paper_controller.PaperController`) knows nothing
of the other robot: two carrying platforms may drive into each other.
:class:`AvoidingPlatform` gives the same robot the QP instead
(:class:`~locoman.control.qp_controller.QpController`): the same estimator and outer loop
give the ``platform`` task its target, and the ``collision`` limit watches the partner
robot's collision geometry (platform and arm, :class:`~locoman.model.partner_geometry.
PartnerGeometry`) at the partner's current pose and joints, a moving obstacle, beside the
world's obstacles.

The arm stays what it is in the carrying application, compliant: its torques are the
load-sharing compensation, not the QP's.  So the QP holds the arm in its own model
(``hold_arm``: the arm's accelerations are zero there, the rows act through the wheels
only) and the robot's own links are not watched (a self pair's distance does not change
with the wheels, so its row could only make the QP infeasible).  With the arm held and the
end-effector task off, the QP with its platform task solves the paper law's problem on the
platform and locked-arm model, plus the limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from locoman.control.command import Command
from locoman.control.paper_controller import PaperController
from locoman.control.qp_controller import QpController
from locoman.control.settings import ControllerSettings, EstimatorSettings
from locoman.model.obstacles import Obstacle
from locoman.model.partner_geometry import PartnerGeometry


def avoiding_settings(settings: ControllerSettings) -> ControllerSettings:
    """Return ``settings`` with the QP holding the arm in its model and no self pairs."""
    qp = settings.qp
    collision = replace(qp.collision, self_collision=False)
    return replace(settings, qp=replace(qp, hold_arm=True, collision=collision))


class AvoidingPlatform:
    """The QP drives the wheels, kept clear of the partner robot; the arm is compliant.

    :param robot: this robot (the controller's model).
    :param reference: its P_r and preferred configuration.
    :param settings: its controller settings (gains, the QP's settings and margins).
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
        self.qp = QpController(
            robot, reference, avoiding_settings(settings), estimator, period, link_faults,
            obstacles=obstacles, told_target=False, partners=(partner,),
        )  # fmt: skip
        self.free_arm = free_arm
        self.partner, self.partner_state = partner, partner_state

    def reset(self, pose: np.ndarray, reading=None) -> None:
        """Start the odometry at ``pose`` (x_c, y_c, phi) [m, rad]."""
        self.qp.reset(pose, reading)

    def step(self, t: float, reading, operator) -> Command:
        """Return the QP's wheel torques and the compliant arm's torques at ``t`` [s]."""
        state = self.partner_state()
        self.partner.update_coordinates(state.theta, state.velocity)
        command = self.qp.step(t, reading, operator)
        torques = command.torques.copy()
        torques[2:] = self.free_arm.torques(reading.arm_positions, reading.arm_rates)
        return Command(torques, command.diagnostics)

    def fault_counts(self) -> dict[str, int]:
        """Return the measurement link's counts."""
        return self.qp.fault_counts()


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
