"""The collision limit on the compiled path: a compiled broad phase, Coal for the close pairs.

:class:`CompiledCollision` lays out the tables of :mod:`locoman.control.qp.collision_kernels`
for one :class:`~locoman.control.qp.limits.CollisionLimit` and rewrites the limit's rows of
the compiled QP at each step: the broad phase in one kernel call, then one Coal call per
pair it could not rule out (:func:`pinocchio.computeDistance` on the limit's geometry,
placed only when there is such a pair), then the rows in a second kernel call from
Pinocchio's joint Jacobians of the same step.  It computes what
:meth:`CollisionLimit.compute_bounds` computes, which stays the oracle.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.errors import JointError
from locoman.model.collision import OBSTACLE
from locoman.model.joints import joint_motion

from . import collision_kernels as ck
from .limits import CollisionLimit
from .state import WholeBodyState

_SHAPES = {"box": 0, "cylinder": 1, "sphere": 2}


def _joint_tables(model: pin.Model) -> tuple[np.ndarray, np.ndarray] | None:
    """Return the kinematic tree's tables (``joints``, ``frames``), or None for a joint the
    kernel does not walk (a root that is not planar, a joint of several degrees of freedom)."""
    joints, frames = [], []
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        if jid == 1 and joint.shortname() == "JointModelPlanar":
            kind, axis = 0, np.zeros(3)
        else:
            try:
                motion, axis = joint_motion(model, jid)
            except JointError:
                return None
            kind = 1 if motion == "revolute" else 2
        joints.append((model.parents[jid] - 1, kind, joint.idx_q, joint.nq))
        placement = model.jointPlacements[jid]
        frames.append(np.r_[placement.rotation.reshape(-1), placement.translation, axis])
    return np.array(joints, dtype=np.int64), np.array(frames, dtype=float)


def _support(model: pin.Model) -> np.ndarray:
    """Return (njoints, nv): 1 where a velocity moves the joint (its support), else 0."""
    support = np.zeros((model.njoints, model.nv), dtype=np.uint8)
    for jid in range(1, model.njoints):
        k = jid
        while k > 0:
            joint = model.joints[k]
            support[jid, joint.idx_v : joint.idx_v + joint.nv] = 1
            k = model.parents[k]
    return support


def _boxes(limit: CollisionLimit) -> tuple[np.ndarray, np.ndarray] | None:
    """Return each robot geometry's joint row and its box (rotation, centre, half extents in
    the joint's frame) and bounding sphere's radius, or None for a geometry on the world."""
    objects = limit.collisions.geometry.geometryObjects
    rows, boxes = [], []
    for g in limit.collisions.robot_geometries:
        obj = objects[g]
        if obj.parentJoint == 0:
            return None
        shape = obj.geometry
        shape.computeLocalAABB()
        low, high = np.array(shape.aabb_local.min_), np.array(shape.aabb_local.max_)
        placement = obj.placement
        rows.append(obj.parentJoint - 1)
        boxes.append(np.r_[placement.rotation.reshape(-1), placement.act(0.5 * (low + high)),
                           0.5 * (high - low), shape.aabb_radius])  # fmt: skip
    return np.array(rows, dtype=np.int64), np.array(boxes, dtype=float)


def _shapes(limit: CollisionLimit) -> np.ndarray:
    """Return the obstacles' table (kind, centre, velocity, size, cos and sin of the yaw)."""
    table = np.zeros((len(limit.collisions.obstacles), 12))
    for k, o in enumerate(limit.collisions.obstacles):
        size = np.zeros(3)
        size[: len(o.size)] = o.size
        table[k] = np.r_[_SHAPES[o.shape], o.center, o.velocity, size, np.cos(o.yaw),
                         np.sin(o.yaw)]  # fmt: skip
    return table


def _pack(parts: dict) -> tuple[np.ndarray, np.ndarray]:
    """Return the kernels' ``ints`` and ``floats``: a header (counts, offsets), the tables."""
    ints, floats = [0] * ck.HEADER, []
    for slot, count in parts["counts"].items():
        ints[slot] = count
    for slot, table in parts["ints"].items():
        ints[slot] = len(ints)
        ints.extend(np.asarray(table, dtype=np.int64).reshape(-1).tolist())
    for slot, table in parts["floats"].items():
        ints[slot] = len(floats)
        floats.extend(np.asarray(table, dtype=float).reshape(-1).tolist())
    return np.array(ints, dtype=np.int64), np.array(floats, dtype=float)


class CompiledCollision:
    """The collision limit's rows of the compiled QP (see the module's notes).

    :param state: the whole-body state (its data's ``J`` and ``dJ`` are read in place).
    :param limit: the collision limit.
    :param tables: from :func:`compiled_collision`.
    """

    def __init__(self, state: WholeBodyState, limit: CollisionLimit, tables: tuple) -> None:
        self.limit = limit
        collisions = limit.collisions
        joints, frames, box_joint, boxes = tables
        objects = collisions.geometry.geometryObjects
        pairs = collisions.pairs
        table = np.array(
            [(p.kind, p.first, p.obstacle if p.kind == OBSTACLE else p.second,
              objects[p.first].parentJoint, objects[p.second].parentJoint) for p in pairs],
            dtype=np.int64,
        ).reshape(len(pairs), 5)  # fmt: skip
        numbers = np.zeros((len(pairs), 4))  # the obstacle's velocity, the margin
        for position, p in enumerate(pairs):
            if p.kind == OBSTACLE:
                numbers[position, :3] = collisions.obstacles[p.obstacle].velocity
        numbers[:, 3] = limit._margin
        self._influence = np.asarray(limit._influence, dtype=float)
        self.ints, self.floats = _pack({
            "counts": {ck.NJ: len(joints), ck.NG: len(boxes), ck.NO: len(collisions.obstacles),
                       ck.NP: len(pairs), ck.NV: state.nv},
            "ints": {ck.I_JOINTS: joints, ck.I_BOX_JOINT: box_joint, ck.I_PAIRS: table,
                     ck.I_SUPPORT: _support(collisions.model)},
            "floats": {ck.F_FRAMES: frames, ck.F_BOXES: boxes, ck.F_SHAPES: _shapes(limit),
                       ck.F_INFLUENCE: self._influence, ck.F_NUMBERS: numbers,
                       ck.F_RATE: [limit.settings.rate],
                       ck.F_REACH: [limit.settings.influence]},
        })  # fmt: skip
        self._index = [p.index for p in pairs]
        self._second_moves = [bool(joint) for joint in table[:, 4]]
        self._reach = self._influence.tolist()  # Python floats: the loop compares them
        self._J, self._dJ = state.data.J, state.data.dJ  # views Pinocchio rewrites in place
        self._S = state.S
        self.coal_calls = 0
        """The pairs the broad phase could not rule out at the last step (Coal's calls)."""
        self._candidates = np.empty(len(pairs), dtype=np.int64)
        self._found = np.empty(len(pairs), dtype=np.int64)
        self._close = np.empty((len(pairs), 10))
        self._chosen = np.empty(limit.settings.max_rows, dtype=np.int64)

    def update(self, state: WholeBodyState, C: np.ndarray, lower: np.ndarray) -> int:
        """Rewrite the limit's rows ``C`` and lower bounds for the state's (q, v), updated by
        the same step; return the number of rows in use (the others are inactive)."""
        limit, collisions = self.limit, self.limit.collisions
        n = self.coal_calls = ck.candidates(
            state.q, limit.time, self.ints, self.floats, self._candidates
        )
        count = 0
        if n:
            collisions.place(state.data, limit.time)
            geometry, data, compute = collisions.geometry, collisions.data, pin.computeDistance
            index, influence, close, found = self._index, self._reach, self._close, self._found
            second_moves = self._second_moves
            for position in self._candidates[:n].tolist():
                result = compute(geometry, data, index[position])
                d = result.min_distance
                if d < influence[position]:
                    row = close[count]
                    row[0] = d
                    row[1:4] = result.normal
                    row[4:7] = result.getNearestPoint1()
                    if second_moves[position]:  # an obstacle's own point is not used
                        row[7:10] = result.getNearestPoint2()
                    found[count] = position
                    count += 1
        if not count:
            lower.fill(-np.inf)
            C.fill(0.0)
            limit.last_pairs = []
            return 0
        used = ck.rows(
            state.v, self._J, self._dJ, self._S, self.ints, self.floats, self._close,
            self._found, count, C, lower, self._chosen,
        )  # fmt: skip
        chosen = self._chosen[:used].tolist()
        limit.last_pairs = [(int(self._found[k]), float(self._close[k, 0])) for k in chosen]
        return used


def compiled_collision(state: WholeBodyState, limit: CollisionLimit) -> CompiledCollision | None:
    """Return the compiled rows of ``limit``, or None when the kernel cannot walk the robot's
    tree or the world holds other robots (their geometry is placed from their own state, in
    Python): the step then runs the Python path."""
    if limit.collisions.partners:
        return None
    joints = _joint_tables(limit.collisions.model)
    boxes = _boxes(limit)
    if joints is None or boxes is None:
        return None
    return CompiledCollision(state, limit, (*joints, *boxes))
