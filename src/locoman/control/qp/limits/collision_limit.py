r"""Collision avoidance: a barrier of relative degree two on each close pair's distance.

The QP's variable is :math:`\dot\nu` (wheel and arm accelerations), so the distance
:math:`d` of a pair (:mod:`locoman.model.collision`) is two derivatives away from it.
With :math:`h = d - m` (margin :math:`m`) the limit asks, for every pair closer than
the influence distance, the critically damped barrier

.. math:: \ddot h + 2a\,\dot h + a^2 h \ge 0,

whose solutions with :math:`h(0) \ge 0` and :math:`\dot h(0) + a h(0) \ge 0` never
cross :math:`h = 0` (a second-order velocity damper).  With the witness points
:math:`p_1` (robot) and :math:`p_2` (obstacle or another link), the normal :math:`n`
from :math:`p_1` to :math:`p_2`, the point Jacobians :math:`J_i` and their drifts
:math:`\dot J_i v`:

.. math::
    \dot d = n^T(\dot p_2 - J_1 v), \qquad
    \ddot d \approx n^T (J_2 - J_1) S\,\dot\nu + n^T(\dot J_2 v - \dot J_1 v),

one row :math:`n^T(J_2 - J_1)S\,\dot\nu \ge -2a\dot d - a^2(d - m) - n^T(\dot J_2 v -
\dot J_1 v)` per pair (:math:`J_2 = 0` and :math:`\dot p_2` the obstacle's constant
velocity for an obstacle, the velocity of the body point for another robot).  The
approximation leaves out the turning of the normal, a term that is zero at rest and, for
convex shapes that translate, adds to
:math:`\ddot d` (the row is conservative there).  Because the row acts on the wheel
accelerations through :math:`S`, the platform can only answer by rolling and turning:
it never slides sideways past an obstacle.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.control.qp.blocks import Bounds
from locoman.control.qp.settings import CollisionSettings
from locoman.control.qp.state import WholeBodyState
from locoman.model.collision import SELF, CollisionModel

from .limit import Limit

_LWA = pin.LOCAL_WORLD_ALIGNED


class CollisionLimit(Limit):
    """Keep every watched pair at least its margin apart (robot-obstacle and self pairs).

    The block has ``settings.max_rows`` rows at every step (the closest pairs within
    their influence distance; unused rows are inactive, with infinite bounds), so the
    QP's layout does not change.

    :param state: the whole-body state (its model and data are read).
    :param collisions: the collision model of the robot and the obstacles.
    :param settings: margins, influence distances, rate, row count.
    :param name: limit name.
    """

    def __init__(
        self,
        state: WholeBodyState,
        collisions: CollisionModel,
        settings: CollisionSettings,
        name: str = "collision",
    ) -> None:
        super().__init__(name)
        self.collisions = collisions
        self.settings = settings
        self.time = 0.0
        """The world's time [s]: where the moving obstacles are (set by the controller)."""
        n = settings.max_rows
        self._matrix = np.zeros((n, state.nx))
        self._lower = np.full(n, -np.inf)
        self._upper = np.full(n, np.inf)
        self._margin = np.where(collisions.kinds != SELF, settings.margin, settings.self_margin)
        self._influence = np.where(
            collisions.kinds != SELF, settings.influence, settings.self_influence
        )
        self._objects = collisions.geometry.geometryObjects
        self.last_pairs: list[tuple[int, float]] = []
        """(position in ``collisions.pairs``, distance [m]) of the rows of the last step."""

    def compute_bounds(self, state: WholeBodyState) -> Bounds:
        """Return the rows of the closest pairs within their influence distance."""
        collisions = self.collisions
        collisions.place(state.data, self.time)
        close = []
        for position in collisions.candidates(self._influence):
            result = collisions.distance(position)
            if result.min_distance < self._influence[position]:
                close.append((result.min_distance, position, result))
        close.sort(key=lambda item: item[0])
        close = close[: self.settings.max_rows]
        self._matrix.fill(0.0)
        self._lower.fill(-np.inf)
        joints: dict = {}
        a = self.settings.rate
        for row, (d, position, result) in enumerate(close):
            rate, matrix, drift = self.pair_terms(state, position, result, joints)
            self._matrix[row] = matrix
            self._lower[row] = -2.0 * a * rate - a * a * (d - self._margin[position]) - drift
        self.last_pairs = [(position, d) for d, position, _ in close]
        return Bounds("acceleration", slice(None), self._lower, self._upper,
                      matrix=self._matrix)  # fmt: skip

    def pair_terms(self, state: WholeBodyState, position: int, result, joints=None):
        r"""Return (:math:`\dot d`, the row :math:`n^T(J_2 - J_1)S`, the drift
        :math:`n^T(\dot J_2 v - \dot J_1 v)`) of the pair at ``position`` for Coal's
        ``result``, so that :math:`\ddot d \approx` row :math:`\cdot\,\dot\nu` + drift.
        ``joints`` caches each joint's terms within one control step."""
        joints = {} if joints is None else joints
        pair = self.collisions.pairs[position]
        normal = np.asarray(result.normal)
        first = self._objects[pair.first].parentJoint
        row, drift = _point_terms(state, joints, first, result.getNearestPoint1(), normal)
        row, drift = -row, -drift
        second = self._objects[pair.second].parentJoint
        if second != 0:  # another link (an obstacle is fixed to the world)
            row2, drift2 = _point_terms(state, joints, second, result.getNearestPoint2(), normal)
            row += row2
            drift += drift2
        rate = row.dot(state.v)
        if pair.kind != SELF:  # an obstacle or another robot, moving on its own
            rate += normal.dot(self.collisions.second_velocity(position, result.getNearestPoint2()))
        return rate, row.dot(state.S), drift


def _point_terms(state: WholeBodyState, joints: dict, joint: int, point, normal: np.ndarray):
    r"""Return (:math:`n^T J_p`, :math:`n^T \dot J_p v`) for the body point at ``point``
    (world) fixed to ``joint``: with :math:`r = p - o_j`, :math:`n^T J_p = n^T J_v +
    (r \times n)^T J_\omega` and :math:`\dot J_p v = a_j + \alpha \times r +
    \omega \times (\omega \times r)` (classical accelerations at :math:`\dot v = 0`)."""
    terms = joints.get(joint)
    if terms is None:
        model, data = state.model, state.data
        terms = joints[joint] = (
            pin.getJointJacobian(model, data, joint, _LWA),
            data.oMi[joint].translation,
            pin.getVelocity(model, data, joint, _LWA).angular,
            pin.getClassicalAcceleration(model, data, joint, _LWA),
        )
    jacobian, origin, w, acceleration = terms
    r = np.asarray(point) - origin
    moment = _cross(r, normal)
    row = normal.dot(jacobian[:3]) + moment.dot(jacobian[3:])
    drift = (
        normal.dot(acceleration.linear)
        + moment.dot(acceleration.angular)
        + normal.dot(_cross(w, _cross(w, r)))
    )
    return row, drift


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return a x b for 3-vectors (numpy's cross costs ten times as much on one pair)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
