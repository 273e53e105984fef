r"""The QP step's compiled path: Pinocchio's calls, then one kernel call for the whole QP.

:class:`CompiledQp` holds the same QP as :class:`~locoman.control.qp.in_place.InPlaceQp`
(the same layout: box bounds, equality rows, then one two-sided row per torque limit)
and rewrites it with :func:`locoman.control.qp.kernels.assemble`.  It covers the tasks
and limits of :func:`~locoman.control.qp.builder.build_controller` (the classes, not
subclasses); :func:`compile_qp` returns None for any other task or limit with a
weight or rows, and the controller then runs the Python path, which stays the oracle.
The platform task's Jacobian and drift are the closed forms of a point on the root body
(the tests compare them with Pinocchio's); the end effector's velocity is J v.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import attrgetter

import numpy as np
import pinocchio as pin
from qpsolvers import Problem

from . import kernels as k
from .compiled_collision import compiled_collision
from .in_place import EQUALITY, InPlaceQp
from .limits import CollisionLimit, JointHold, PositionLimit, TorqueLimit, VelocityLimit
from .limits.limit import Limit
from .state import WholeBodyState
from .tasks import FrameTask, ManipulabilityTask, PostureTask, ReferencePointTask, YawDampingTask
from .tasks.task import Task

_LWA = pin.LOCAL_WORLD_ALIGNED
_weight = attrgetter("weight")
_TASKS = (FrameTask, ManipulabilityTask, PostureTask, ReferencePointTask, YawDampingTask)
_LIMITS = (CollisionLimit, JointHold, PositionLimit, TorqueLimit, VelocityLimit)


def compilable(tasks: Sequence[Task], limits: Sequence[Limit]) -> bool:
    """Return True if the kernel covers every active task and every limit (one task of each
    class at most; a manipulability task on at most 3 task rows; one collision limit at
    most, after the torque limits: its rows come last)."""
    active = [task for task in tasks if task.weight != 0.0]
    kinds = [type(task) for task in active]
    if any(kind not in _TASKS for kind in kinds) or len(set(kinds)) != len(kinds):
        return False
    if any(isinstance(t, ManipulabilityTask) and len(t.rows) > 3 for t in active):
        return False
    if not all(type(limit) in _LIMITS for limit in limits):
        return False
    kinds = [type(limit) for limit in limits if type(limit) in (CollisionLimit, TorqueLimit)]
    return CollisionLimit not in kinds or kinds.index(CollisionLimit) == len(kinds) - 1


class _Packer:
    """Collects the kernel's integers and floats, each part at an offset the header records."""

    def __init__(self) -> None:
        self.ints = [0] * k.HEADER
        self.floats: list[float] = []

    def ints_at(self, slot: int, values) -> None:
        self.ints[slot] = len(self.ints)
        self.ints.extend(int(x) for x in values)

    def floats_at(self, slot: int, values) -> None:
        self.ints[slot] = len(self.floats)
        self.floats.extend(float(x) for x in values)


def _columns(nx: int, columns) -> np.ndarray:
    return np.arange(nx)[columns]


class CompiledQp:
    """The controller's QP, rewritten by one compiled call per step (see the module's notes).

    :param state: the whole-body state.
    :param tasks: the tasks (:func:`compilable` must hold).
    :param limits: the limits.
    :param regularization: epsilon on |nu_dot|^2.
    """

    def __init__(
        self,
        state: WholeBodyState,
        tasks: Sequence[Task],
        limits: Sequence[Limit],
        regularization: float = 1e-9,
    ) -> None:
        self.state, self.tasks, self.limits = state, list(tasks), list(limits)
        self.regularization = float(regularization)
        self.nx = state.nx
        layout = InPlaceQp(state, self.tasks, self.limits, regularization)
        self.n_equalities = layout.n_equalities
        self._blocks = [len(rows) for rows, _, _ in layout._inequalities]
        self._rows = len(layout.C)
        collision = [x for x in self.limits if isinstance(x, CollisionLimit)]
        self.collision = compiled_collision(state, collision[0]) if collision else None
        """The collision limit's rows (None without one), the last rows of C."""
        self.layout()

    def layout(self) -> None:
        """Pack the tasks' and limits' numbers and allocate the QP's buffer and views.

        Targets (``set_target``, the posture's ``target``) are read at every step; the
        other numbers (gains, limits) when laid out: at construction, when a weight
        changes, or by calling this method after changing one.
        """
        state, nx, nc = self.state, self.nx, self._rows
        self._weights = tuple(map(_weight, self.tasks))
        pack = _Packer()
        active = {type(t): t for t in self.tasks if t.weight != 0.0}
        rows = self._pack_tasks(pack, active)
        self._pack_limits(pack)
        ip, hdr = pack.ints, k
        ip[hdr.NV], ip[hdr.NX], ip[hdr.ROOT_Q] = state.nv, nx, state.model.joints[1].idx_q
        ip[hdr.N_ROWS], ip[hdr.N_C], ip[hdr.N_EQ] = rows, nc, self.n_equalities
        pack.floats_at(hdr.F_S, state.S.reshape(-1))
        self.ip = np.array(ip, dtype=np.int64)
        self.fp = np.array(pack.floats, dtype=float)
        sizes = [nx * nx, nx, nc * nx, nx + nc, nx + nc, nx * nx, nx]
        self.out = np.zeros(sum(sizes))
        views = np.split(self.out, np.cumsum(sizes)[:-1])
        self.H, self.f = views[0].reshape(nx, nx), views[1]
        self.C, self.upper, self.lower = views[2].reshape(nc, nx), views[3], views[4]
        self.reduced_mass, self.reduced_bias = views[5].reshape(nx, nx), views[6]
        self.sense = np.zeros(nx + nc, dtype=np.int32)
        self.sense[nx : nx + self.n_equalities] = EQUALITY
        if self.collision is not None:
            n = self.collision.limit.settings.max_rows
            self._collision_rows = self.C[nc - n :], self.lower[nx + nc - n :]
            self.upper[nx + nc - n :] = np.inf

    def _pack_tasks(self, pack: _Packer, active: dict) -> int:
        """Pack the active tasks; return the number of stacked task rows."""
        state, hdr = self.state, k
        diagonal = np.full(self.nx, self.regularization)
        rows = 0
        task = active.get(ReferencePointTask)
        if task is not None:
            pack.ints[hdr.PR_ON] = 1
            pack.floats_at(hdr.F_PR, [np.sqrt(task.weight), *state.reference_xy])
            rows += 2
        task = self.end_effector = active.get(FrameTask)
        if task is not None:
            pack.ints[hdr.EE_N] = len(task.axes)
            pack.ints_at(hdr.EE_AXES, task.axes)
            pack.floats_at(hdr.F_EE, [np.sqrt(task.weight), task.gains.kp, task.gains.kd])
            rows += len(task.axes)
        task = self.yaw = active.get(YawDampingTask)
        if task is not None:
            pack.ints[hdr.YAW_ON] = 1
            pack.floats_at(hdr.F_YAW, [np.sqrt(task.weight), task.damping, 0.0])
            rows += 1
        task = self.manipulability = active.get(ManipulabilityTask)
        if task is not None:
            pack.ints[hdr.M_ROWS], pack.ints[hdr.M_COLS] = len(task.rows), len(task.indices)
            pack.ints_at(hdr.M_ROW_IDX, task.rows)
            pack.ints_at(hdr.M_VIDX, task.indices)
            pack.ints_at(hdr.M_XCOLS, state.x_index[task.indices])
            pack.floats_at(hdr.F_M, [task.weight, task.gain, task.damping, task.w_max])
            diagonal[task.columns] += task.weight
        task = active.get(PostureTask)
        if task is not None:
            arm_q = [state._arm_q[i] for i in range(len(state.arm_v))]
            pack.ints[hdr.P_N] = len(task.indices)
            pack.ints_at(hdr.P_VIDX, task.indices)
            pack.ints_at(hdr.P_XCOLS, state.x_index[task.indices])
            pack.ints_at(hdr.P_QIDX, [i for i, _ in arm_q])
            pack.ints_at(hdr.P_KIND, [n for _, n in arm_q])
            pack.floats_at(hdr.F_P, [task.weight, task.gains.kp, task.gains.kd])
            diagonal[task.columns] += task.weight
        pack.floats_at(hdr.F_DIAG, diagonal)
        self.platform = active.get(ReferencePointTask)
        self.posture = task
        return rows

    def _pack_limits(self, pack: _Packer) -> None:
        """Pack the velocity, position, hold and torque limits' numbers."""
        state, nx, hdr = self.state, self.nx, k
        velocity = [x for x in self.limits if isinstance(x, VelocityLimit)]
        vidx = [i for x in velocity for i in x.indices]
        pack.ints[hdr.V_N] = len(vidx)
        pack.ints_at(hdr.V_XCOL, state.x_index[np.array(vidx, dtype=int)])
        pack.ints_at(hdr.V_VIDX, vidx)
        pack.floats_at(hdr.F_V, [
            value for x in velocity
            for lo, hi in zip(x._reach_low, x._reach_high, strict=True)
            for value in (lo, hi, x._inverse_period)
        ])  # fmt: skip
        position = [x for x in self.limits if isinstance(x, PositionLimit)]
        joints = [(x, j) for x in position for j in x.joints]
        pack.ints[hdr.X_N] = len(joints)
        pack.ints_at(hdr.X_XCOL, [state.x_index[state.arm_v[j]] for _, j in joints])
        pack.ints_at(hdr.X_QIDX, [state._arm_q[j][0] for _, j in joints])
        pack.ints_at(hdr.X_KIND, [state._arm_q[j][1] for _, j in joints])
        pack.ints_at(hdr.X_VIDX, [state.arm_v[j] for _, j in joints])
        pack.floats_at(hdr.F_X, [
            value for x in position for lo, hi in zip(x._lo, x._hi, strict=True)
            for value in (lo, hi, x.period, x.horizon)
        ])  # fmt: skip
        holds = [x.compute_bounds(state) for x in self.limits if isinstance(x, JointHold)]
        pack.ints[hdr.H_N] = sum(len(b.lower) for b in holds)
        pack.ints_at(hdr.H_XCOL, [c for b in holds for c in _columns(nx, b.columns)])
        pack.floats_at(hdr.F_H, [value for b in holds for value in b.lower])
        torques = [x.compute_bounds(state) for x in self.limits if isinstance(x, TorqueLimit)]
        torques = [b for b in torques if not b.inactive]
        pack.ints[hdr.T_N] = sum(len(b.lower) for b in torques)
        pack.ints_at(hdr.T_XCOL, [c for b in torques for c in _columns(nx, b.columns)])
        pack.floats_at(hdr.F_T, [
            value for b in torques for lo, hi in zip(b.lower, b.upper, strict=True)
            for value in (lo, hi)
        ])  # fmt: skip

    def update(self, q: np.ndarray, v: np.ndarray) -> bool:
        """Run Pinocchio at (q, v) and rewrite the QP; return False if the Python path must
        take this step (a task without a target, a task the kernel does not cover switched
        on, or the manipulability gradient near a singular configuration)."""
        inputs = self.inputs(q, v)
        if inputs is None or k.assemble(*inputs) != 0:
            return False
        if self.collision is not None:
            self.collision.update(self.state, *self._collision_rows)
        return True

    def inputs(self, q: np.ndarray, v: np.ndarray) -> tuple | None:
        """Run Pinocchio at (q, v); return the arguments of :func:`kernels.assemble`, or None
        when the Python path must take the step."""
        if self._weights != tuple(map(_weight, self.tasks)):
            if not compilable(self.tasks, self.limits):
                return None  # a weight switched on a task the kernel does not cover
            self.layout()
        state = self.state
        state.update_model(q, v)
        state.reduced_mass, state.reduced_bias = self.reduced_mass, self.reduced_bias
        model, data = state.model, state.data
        ee, platform, manip = self.end_effector, self.platform, self.manipulability
        if ee is not None:
            if ee._feedforward is None:
                return None
            frame = ee.frame_id
            jac_ee = pin.getFrameJacobian(model, data, frame, _LWA)
            drift = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear
            position, feedforward = state.frame_position(frame), ee._feedforward
        else:
            jac_ee, drift, position, feedforward = self._no_frame()
        outer = platform.outer if platform is not None else self._no_frame()[3][:2]
        if manip is not None:
            same = ee is not None and manip.frame_id == ee.frame_id
            jac_g = jac_ee if same else pin.getFrameJacobian(model, data, manip.frame_id, _LWA)
            hessian = state.frame_hessian_buffer(manip.frame_id)
        else:
            jac_g, hessian = jac_ee, self._no_frame()[3]
        target = self.posture.target if self.posture is not None else self._no_frame()[3]
        if self.yaw is not None:  # the heading's part of the yaw target, read every step
            self.fp[self.ip[k.F_YAW] + 2] = self.yaw.target_acceleration(q)
        return (
            q, v, data.M, data.nle, jac_ee, drift, position, feedforward, outer, jac_g, hessian,
            target, self.fp, self.ip, self.out,
        )  # fmt: skip

    def _no_frame(self) -> tuple:
        """Return stand-ins for the end effector's arrays when its task is off (same types)."""
        cached = getattr(self, "_stand_ins", None)
        if cached is None:
            nv = self.state.nv
            cached = self._stand_ins = (np.zeros((6, nv)), np.zeros(3), np.zeros(3), np.zeros(3))
        return cached

    def torques(self, nu_dot: np.ndarray) -> np.ndarray:
        r"""Return :math:`\tau = S^T M S\,\dot\nu + S^T h` [N m] (eq. (6)), compiled."""
        return k.torques(self.reduced_mass, self.reduced_bias, nu_dot)

    def to_problem(self) -> Problem:
        """Return a copy of the QP as a ``qpsolvers.Problem`` (as :meth:`InPlaceQp.to_problem`)."""
        nx, neq = self.nx, self.n_equalities
        upper, lower = self.upper[nx:], self.lower[nx:]
        G, h, start = [], [], neq
        for n in self._blocks:  # the infinite sides left out, as build_qp does
            rows = self.C[start : start + n]
            for matrix, side in ((rows, upper[start : start + n]),
                                 (-rows, -lower[start : start + n])):  # fmt: skip
                finite = np.isfinite(side)
                G.append(matrix[finite])
                h.append(side[finite])
            start += n
        return Problem(
            self.H.copy(), self.f.copy(),
            np.vstack(G) if G else None, np.concatenate(h) if h else None,
            self.C[:neq].copy() if neq else None, upper[:neq].copy() if neq else None,
            self.lower[:nx].copy(), self.upper[:nx].copy(),
        )  # fmt: skip


def compile_qp(
    state: WholeBodyState,
    tasks: Sequence[Task],
    limits: Sequence[Limit],
    regularization: float = 1e-9,
) -> CompiledQp | None:
    """Return the compiled QP for these tasks and limits, or None when the kernel does not
    cover them (or ``LOCOMAN_COMPILED=0``): the step then runs the Python path."""
    from locoman.model.jit import compiled_enabled

    if not (compiled_enabled() and compilable(tasks, limits)):
        return None
    qp = CompiledQp(state, tasks, limits, regularization)
    if qp.collision is None and any(isinstance(x, CollisionLimit) for x in limits):
        return None  # a tree the collision kernel does not walk
    return qp
