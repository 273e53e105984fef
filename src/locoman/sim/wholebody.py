r"""The whole-body QP mode: the plant of platform + arm and its closed loop (:func:`simulate_qp`).

Every control period ``T``:

1. the paper's controller (:class:`~locoman.sim.simulation.PaperController`) reads the
   odometry and the arm's joints ``delay`` samples late, smooths the guided
   point's position into ``y_d`` and returns the law's ``v`` for P_r;
2. the operator's path gives the end effector's target (position, velocity,
   acceleration);
3. the whole-body QP (:mod:`locoman.control.qp`) returns the torques of both wheels and
   every arm joint (or the safe stop, counted, if it fails);
4. the plant integrates the full constrained dynamics of platform + arm over ``T``
   by fixed-step RK4 with ``substeps`` steps, torques held:

.. math::
    \dot\theta = G(\theta)\,S\nu, \qquad
    \dot\nu = (S^T M S)^{-1}(\tau - S^T h) \qquad \text{(eqs. (5), (6), } \dot S = 0)

so the nonholonomic constraints hold by construction.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from locoman.control.qp.builder import actuator_effort, build_controller
from locoman.control.qp.settings import QpSettings, TaskWeights
from locoman.errors import ParameterError, SolverError
from locoman.model.reference import ReferencePoint, reference_point
from locoman.model.robot import MobileManipulator

from .paths import OperatorPath, path_targets
from .recording import RunSummary, Sample, SummaryRecorder
from .simulation import PaperController, SimulationResult, platform_dynamics_for, sample_count
from .whole_body_plant import WholeBodyPlant, locked_arm_dynamics

__all__ = [
    "QpSettings",
    "TaskWeights",
    "WholeBodyPlant",
    "locked_arm_dynamics",
    "path_targets",
    "simulate_qp",
]


def simulate_qp(
    robot: MobileManipulator,
    path: OperatorPath,
    duration: float | None = None,
    settings: QpSettings | None = None,
    reference: ReferencePoint | None = None,
    progress: Callable[[float], None] | None = None,
    summary_only: bool = False,
) -> SimulationResult | RunSummary:
    """Return the time series of the whole-body QP's closed loop for ``robot`` following ``path``.

    The platform starts at rest at the origin heading +X with the arm at rest at
    its preferred configuration; ``path`` is the end effector's and should start
    at its initial position.  In the result, ``hand`` is the operator's path,
    ``arm_tip`` the actual end effector, ``reference_desired`` the y_d the
    paper's controller gives P_r, and ``info`` holds the QP counters.  With
    ``summary_only`` only running extremes are kept (memory stays flat, for soak runs).
    """
    settings = settings or QpSettings()
    reference = reference or reference_point(robot)
    T = settings.period
    steps = sample_count(path, duration, T)
    check_start(robot, reference, settings)
    controller = build_controller(robot, reference, settings)
    state = controller.state
    dyn = platform_dynamics_for(robot)
    paper = PaperController(robot, dyn, reference, settings.paper_settings(), path)
    plant = WholeBodyPlant(robot)
    platform_task, ee_task = controller.task("platform"), controller.task("end_effector")
    cons = robot.constraints
    wheels, arm_v = cons.wheel_v, robot.arm_v
    reading_v = np.concatenate([[0, 1, 2], arm_v]).astype(int)
    c = cons.radius / (2.0 * cons.half_track)
    axle = cons.axle_midpoint[:2]
    theta = np.zeros(robot.model.nv)
    theta[arm_v] = reference.arm_configuration
    nu = np.zeros(state.nx)
    theta_p = np.zeros(5)
    rows = 1 if summary_only else steps  # summary: one row, folded into the recorder each step
    summary = SummaryRecorder(steps) if summary_only else None
    worst_limit = worst_residual = 0.0
    rec = {
        k: np.zeros((rows,) + s)
        for k, s in (
            ("platform", (5,)),
            ("rates", (2,)),
            ("arm", (robot.n_arm,)),
            ("arm_rates", (robot.n_arm,)),
            ("hand", (3,)),
            ("tip", (3,)),
            ("desired", (2,)),
            ("actual", (2,)),
            ("axle", (2,)),
            ("fwd", ()),
            ("w", ()),
            ("tau", (state.nx,)),
            ("outer", (2,)),
            ("ydd", (2,)),
            ("viol", ()),
            ("hol", ()),
            ("residual", ()),
        )
    }
    failure_times: list[float] = []
    h = T / settings.substeps
    start = time.perf_counter()
    for k in range(steps):
        t = k * T
        i = 0 if summary_only else k
        q = robot.coordinates.to_configuration(theta)
        v = state.S @ nu
        theta_p[:3] = theta[:3]
        theta_p[dyn.constraints.wheel_v] = theta[wheels]
        out, y_d = paper.step(t, dyn.configuration(theta_p), nu[:2], theta[reading_v])
        platform_task.set_target(out.outer)
        hand, hand_rate, hand_acc = path_targets(path, t)
        ee_task.set_target(hand, hand_rate, hand_acc)
        command = controller.step(q, v)
        if not command.found:
            failure_times.append(t)
        nu_dot = plant.acceleration(theta, nu, command.torques)
        jac_r = state.frame_jacobian(state.reference_frame_id)[:2]
        phi = theta[2]
        rot = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        rec["platform"][i] = theta[[0, 1, 2, wheels[0], wheels[1]]]
        rec["rates"][i] = nu[:2]
        rec["arm"][i] = theta[arm_v]
        rec["arm_rates"][i] = nu[2:]
        rec["hand"][i] = hand
        rec["tip"][i] = state.frame_position(robot.ee_frame_id)
        rec["desired"][i] = y_d
        rec["actual"][i] = out.output
        rec["axle"][i] = theta[:2] + rot @ axle
        rec["fwd"][i] = v[0]
        rec["w"][i] = robot.reference_manipulability.value(q)
        rec["tau"][i] = command.torques
        rec["outer"][i] = out.outer
        rec["ydd"][i] = jac_r @ (state.S @ nu_dot) + state.frame_drift(state.reference_frame_id)[:2]
        rec["viol"][i] = cons.violation(q, v)
        rec["hol"][i] = phi - c * (theta[wheels[0]] - theta[wheels[1]])
        if command.found:
            rec["residual"][i] = state.constraint_residual(state.S @ command.acceleration)
        if summary is not None:
            summary.record(k, _sample(rec))
            worst_residual = max(worst_residual, float(rec["residual"][0]))
            worst_limit = max(worst_limit, limit_violation(
                robot, settings, rec["arm"], rec["arm_rates"], rec["rates"], rec["tau"]
            ))  # fmt: skip
        if k == steps - 1:
            break
        theta, nu = plant.integrate(theta, nu, command.torques, h, settings.substeps)
        if progress is not None:
            progress((k + 1) / (steps - 1))
    wall = time.perf_counter() - start
    if summary is not None:
        result = summary.summary
        result.wall_time_s = wall
        result.info = {
            "controller": "qp", "solver": settings.solver, "arm": robot.arm_name,
            "qp_failures": controller.failures, "max_limit_violation": worst_limit,
            "max_constraint_residual": worst_residual,
        }  # fmt: skip
        result.faults = _qp_faults(controller.failures, T)
        return result
    violation = limit_violation(
        robot, settings, rec["arm"], rec["arm_rates"], rec["rates"], rec["tau"]
    )
    return SimulationResult(
        time=np.arange(steps) * T,
        platform=rec["platform"],
        wheel_rates=rec["rates"],
        arm=rec["arm"],
        hand=rec["hand"],
        arm_tip=rec["tip"],
        reference_desired=rec["desired"],
        reference_actual=rec["actual"],
        axle_midpoint=rec["axle"],
        forward_velocity=rec["fwd"],
        manipulability=rec["w"],
        torques=rec["tau"][:, :2],
        outer=rec["outer"],
        output_acceleration=rec["ydd"],
        constraint_violation=rec["viol"],
        holonomic=rec["hol"],
        reference=reference,
        w_max=reference.manipulability,
        wall_time_s=wall,
        faults=_qp_faults(controller.failures, T),
        info={
            "controller": "qp",
            "solver": settings.solver,
            "native": settings.native,
            "qp_failures": controller.failures,
            "qp_failure_times": failure_times,
            "max_limit_violation": violation,
            "max_constraint_residual": float(np.max(rec["residual"])),
            "weights": controller.weights(),
            "arm_torques": rec["tau"][:, 2:],
            "arm_rates": rec["arm_rates"],
            "delay": settings.delay,
            "period": T,
            "substeps": settings.substeps,
            "dropped": paper.sensor.dropped,
            "arm": robot.arm_name,
        },
    )


def _qp_faults(failures: int, period: float) -> dict:
    """Return the faults section for ``failures`` failed solves (empty when there were none)."""
    return (
        {"qp_failures": {"samples": failures, "duration_s": failures * period}} if failures else {}
    )


def check_start(robot: MobileManipulator, reference: ReferencePoint, settings: QpSettings) -> None:
    """Raise before any work if the limits make the QP infeasible at the initial state.

    The arm starts at rest at its preferred configuration: each joint must lie inside its
    position limits by the QP's margin, and the first QP (at rest) must have a solution.
    """
    lower, upper = robot.arm_limits()
    margin = settings.position_margin
    for name, value, lo, hi in zip(
        robot.arm_joints, reference.arm_configuration, lower, upper, strict=True
    ):
        if not (lo + margin <= value <= hi - margin):
            raise ParameterError(
                f"joint '{name}' starts at {np.degrees(value):.2f} deg, outside its limits "
                f"[{np.degrees(lo):.2f}, {np.degrees(hi):.2f}] deg less the QP's margin "
                f"{np.degrees(margin):.2f} deg: the QP is infeasible at the start; widen the "
                "limits or start the arm inside them"
            )
    trial = build_controller(robot, reference, settings)
    theta = np.zeros(robot.model.nv)
    theta[robot.arm_v] = reference.arm_configuration
    q = robot.coordinates.to_configuration(theta)
    at_rest = np.zeros(3)
    trial.task("platform").set_target(np.zeros(2))
    trial.task("end_effector").set_target(
        robot.frame_placement(q, robot.ee_frame_id).translation.copy(), at_rest, at_rest
    )
    command = trial.step(q, np.zeros(robot.model.nv))
    if not command.found:
        raise SolverError(
            f"the QP has no solution at the start (solver {settings.solver}): the limits "
            "cannot all hold with the robot at rest; check the torque and joint limits"
        )


def _sample(rec: dict[str, np.ndarray]) -> Sample:
    """Return row 0 of the recording arrays as a recording.Sample."""
    return Sample(
        platform=rec["platform"][0], wheel_rates=rec["rates"][0], arm=rec["arm"][0],
        hand=rec["hand"][0], arm_tip=rec["tip"][0], reference_desired=rec["desired"][0],
        reference_actual=rec["actual"][0], axle_midpoint=rec["axle"][0],
        forward_velocity=float(rec["fwd"][0]), manipulability=float(rec["w"][0]),
        torques=rec["tau"][0, :2], outer=rec["outer"][0], output_acceleration=rec["ydd"][0],
        constraint_violation=float(rec["viol"][0]), holonomic=float(rec["hol"][0]),
    )  # fmt: skip


def limit_violation(
    robot: MobileManipulator,
    settings: QpSettings,
    arm: np.ndarray,
    arm_rates: np.ndarray,
    wheel_rates: np.ndarray,
    torques: np.ndarray,
) -> float:
    """Return the largest excess over any limit of the model (positions, rates, torques), >= 0."""
    lower, upper = robot.arm_limits()
    excess = [np.max(arm - upper), np.max(lower - arm)]
    rate_limit = np.array(robot.model.velocityLimit, dtype=float)[robot.arm_v]
    excess.append(np.max(np.abs(arm_rates) - rate_limit))
    if settings.wheel_speed_limit is not None:
        excess.append(np.max(np.abs(wheel_rates)) - settings.wheel_speed_limit)
    excess.append(np.max(np.abs(torques) - actuator_effort(robot, settings)))
    return float(max(0.0, *excess))
