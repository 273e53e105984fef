r"""The collision limit's compiled arithmetic: the broad phase and the rows of the close pairs.

:func:`candidates` walks the kinematic tree from q (:math:`{}^oM_i = {}^oM_{\lambda(i)}
P_i M_J(q_i)`), places every robot geometry's bounding box (its local AABB, as Coal
computes it) and bounding sphere, and keeps the pairs whose lower bound on the distance is
below the influence distance; Coal is called for those only.  A pair's bound is the
largest of three closed forms, each a lower bound of the distance: the distance between
the two bounding spheres, and from either sphere's centre to the other's box (less the
sphere's radius); for an obstacle, the distance from the robot geometry's sphere to the
obstacle itself (a box, a vertical cylinder, a sphere) replaces the first.

:func:`rows` writes the rows of :class:`~locoman.control.qp.limits.CollisionLimit` for the
pairs Coal found close, from the witness points, the normal and Pinocchio's world-frame
joint Jacobians ``data.J`` and their time derivatives ``data.dJ``: for a point
:math:`p` fixed to joint :math:`j` with world twist :math:`(v_o, \omega) = J_j v` and
:math:`(a_o, \alpha) = \dot J_j v`,

.. math::
    n^T J_p = n^T J_{j,lin} + (p \times n)^T J_{j,ang}, \qquad
    \ddot p|_{\dot v = 0} = a_o + \alpha \times p + \omega \times (v_o + \omega \times p).

Tables (laid out by :mod:`locoman.control.qp.compiled_collision`): ``joints`` per joint
1..: parent row (-1: the root), kind (0 planar root, 1 revolute, 2 prismatic), idx_q, nq;
``frames`` per joint: the placement's rotation (9), translation (3), axis (3);
``boxes`` per robot geometry: its joint row, then (float) the box's rotation in the
joint's frame (9), centre (3), half extents (3), the sphere's radius; ``shapes`` per
obstacle: kind (0 box, 1 cylinder, 2 sphere), centre (3), velocity (3), size (3), cos and
sin of the yaw, its bounding sphere's radius; ``pairs`` per watched pair: kind (0
obstacle, 1 self), first geometry row, second (obstacle or geometry row), and for
:func:`rows` the two joints (0: the world).
"""

from __future__ import annotations

import math

import numpy as np

from locoman.model.jit import kernel

SLACK = 1e-9
"""[m] added to the influence distance in the broad phase, so that rounding never drops a
pair whose bound is exact (a sphere against an obstacle)."""
# ints header: counts, then the offsets of each table in ints (I_) and in floats (F_)
NJ, NG, NO, NP, NV = 0, 1, 2, 3, 4
I_JOINTS, I_BOX_JOINT, I_PAIRS, I_SUPPORT = 5, 6, 7, 8
F_FRAMES, F_BOXES, F_SHAPES, F_INFLUENCE, F_NUMBERS, F_RATE, F_REACH = 9, 10, 11, 12, 13, 14, 15
HEADER = 16


@kernel
def _placements(q, joints, frames, rotations, origins):
    """Write every joint's world rotation and origin for the configuration ``q``."""
    motion, local = np.empty((3, 3)), np.empty((3, 3))
    shift, offset = np.empty(3), np.empty(3)
    world, place = np.empty((3, 3)), np.empty(3)
    for k in range(joints.shape[0]):
        parent, kind, iq, nq = joints[k, 0], joints[k, 1], joints[k, 2], joints[k, 3]
        f = frames[k]
        shift[:] = 0.0
        if kind == 2:
            motion[:, :] = 0.0
            for i in range(3):
                motion[i, i] = 1.0
                shift[i] = f[12 + i] * q[iq]
        else:
            if kind == 0:
                c, s = q[iq + 2], q[iq + 3]
                a0, a1, a2 = 0.0, 0.0, 1.0
                shift[0], shift[1] = q[iq], q[iq + 1]
            elif nq == 2:
                c, s = q[iq], q[iq + 1]
                a0, a1, a2 = f[12], f[13], f[14]
            else:
                c, s = math.cos(q[iq]), math.sin(q[iq])
                a0, a1, a2 = f[12], f[13], f[14]
            t = 1.0 - c  # Rodrigues: c I + s [a]x + (1 - c) a a^T
            motion[0, 0], motion[1, 1], motion[2, 2] = (
                c + t * a0 * a0,
                c + t * a1 * a1,
                c + t * a2 * a2,
            )
            motion[0, 1], motion[1, 0] = t * a0 * a1 - s * a2, t * a0 * a1 + s * a2
            motion[0, 2], motion[2, 0] = t * a0 * a2 + s * a1, t * a0 * a2 - s * a1
            motion[1, 2], motion[2, 1] = t * a1 * a2 - s * a0, t * a1 * a2 + s * a0
        for i in range(3):
            offset[i] = f[9 + i]
            for j in range(3):
                offset[i] += f[3 * i + j] * shift[j]
                total = 0.0
                for m in range(3):
                    total += f[3 * i + m] * motion[m, j]
                local[i, j] = total
        if parent < 0:
            rotations[k] = local
            origins[k] = offset
            continue
        above = rotations[parent]  # into work arrays first: in place, it compiled 4x slower
        for i in range(3):
            total = origins[parent, i]
            for j in range(3):
                total += above[i, j] * offset[j]
                world[i, j] = (above[i, 0] * local[0, j] + above[i, 1] * local[1, j]
                               + above[i, 2] * local[2, j])  # fmt: skip
            place[i] = total
        rotations[k] = world
        origins[k] = place


@kernel
def _to_obstacle(point, shape, t):
    """Return the distance from ``point`` to the obstacle (a ``shapes`` row) at time t, 0 inside."""
    kind = shape[0]
    ox = point[0] - shape[1] - t * shape[4]
    oy = point[1] - shape[2] - t * shape[5]
    oz = point[2] - shape[3] - t * shape[6]
    if kind == 2.0:
        return max(math.sqrt(ox * ox + oy * oy + oz * oz) - shape[7], 0.0)
    c, s = shape[10], shape[11]
    if kind == 1.0:  # a vertical axis: the yaw does not matter
        z = max(abs(oz) - 0.5 * shape[8], 0.0)
        return math.hypot(max(math.hypot(ox, oy) - shape[7], 0.0), z)
    x = max(abs(c * ox + s * oy) - 0.5 * shape[7], 0.0)
    y = max(abs(c * oy - s * ox) - 0.5 * shape[8], 0.0)
    z = max(abs(oz) - 0.5 * shape[9], 0.0)
    return math.sqrt(x * x + y * y + z * z)


@kernel
def _sat_gap(axes_a, center_a, half_a, axes_b, center_b, half_b, cross):
    """Return the largest gap between two boxes along their six face normals: a lower bound
    on their distance (negative when no face normal separates them); ``cross`` is work space."""
    for i in range(3):
        for j in range(3):
            cross[i, j] = (axes_a[0, i] * axes_b[0, j] + axes_a[1, i] * axes_b[1, j]
                           + axes_a[2, i] * axes_b[2, j])  # fmt: skip
    best = -np.inf
    for i in range(3):
        along_a = 0.0
        along_b = 0.0
        for m in range(3):
            along_a += axes_a[m, i] * (center_b[m] - center_a[m])
            along_b += axes_b[m, i] * (center_b[m] - center_a[m])
        reach_a = half_a[i]
        reach_b = half_b[i]
        for j in range(3):
            reach_a += half_b[j] * abs(cross[i, j])
            reach_b += half_a[j] * abs(cross[j, i])
        best = max(best, abs(along_a) - reach_a, abs(along_b) - reach_b)
    return best


@kernel
def _obstacle_boxes(shapes, t, axes, centers, halves):
    """Write each obstacle's box (a cylinder's or a sphere's bounding box) at time t."""
    for o in range(shapes.shape[0]):
        shape = shapes[o]
        c, s = shape[10], shape[11]
        axes[o, :, :] = 0.0
        axes[o, 0, 0], axes[o, 0, 1], axes[o, 1, 0], axes[o, 1, 1] = c, -s, s, c
        axes[o, 2, 2] = 1.0
        for i in range(3):
            centers[o, i] = shape[1 + i] + t * shape[4 + i]
        if shape[0] == 0.0:
            halves[o] = 0.5 * shape[7:10]
        elif shape[0] == 1.0:
            halves[o, 0], halves[o, 1], halves[o, 2] = shape[7], shape[7], 0.5 * shape[8]
        else:
            halves[o, :] = shape[7]


@kernel
def candidates(q, t, ints, floats, out):
    """Write into ``out`` the pairs (positions) whose distance may be below their influence
    distance at (q, t); return their count (in the order of the pairs)."""
    nj, ng, no, npairs = ints[NJ], ints[NG], ints[NO], ints[NP]
    joints = ints[ints[I_JOINTS] : ints[I_JOINTS] + 4 * nj].reshape((nj, 4))
    box_joint = ints[ints[I_BOX_JOINT] : ints[I_BOX_JOINT] + ng]
    pairs = ints[ints[I_PAIRS] : ints[I_PAIRS] + 5 * npairs].reshape((npairs, 5))
    frames = floats[ints[F_FRAMES] : ints[F_FRAMES] + 15 * nj].reshape((nj, 15))
    boxes = floats[ints[F_BOXES] : ints[F_BOXES] + 16 * ng].reshape((ng, 16))
    shapes = floats[ints[F_SHAPES] : ints[F_SHAPES] + 12 * no].reshape((no, 12))
    influence = floats[ints[F_INFLUENCE] : ints[F_INFLUENCE] + npairs]
    rotations, origins = np.empty((nj, 3, 3)), np.empty((nj, 3))
    _placements(q, joints, frames, rotations, origins)
    axes, centers = np.empty((ng, 3, 3)), np.empty((ng, 3))
    for g in range(ng):
        k, box = box_joint[g], boxes[g]
        rotation = rotations[k]
        for i in range(3):
            total = origins[k, i]
            for j in range(3):
                total += rotation[i, j] * box[9 + j]
                axes[g, i, j] = (rotation[i, 0] * box[j] + rotation[i, 1] * box[3 + j]
                                 + rotation[i, 2] * box[6 + j])  # fmt: skip
            centers[g, i] = total
    obstacle_axes, obstacle_centers = np.empty((no, 3, 3)), np.empty((no, 3))
    obstacle_halves = np.empty((no, 3))
    _obstacle_boxes(shapes, t, obstacle_axes, obstacle_centers, obstacle_halves)
    # one sphere about the root's origin holds every geometry: an obstacle farther than the
    # influence distance from it needs none of its pairs looked at
    extent = 0.0
    for g in range(ng):
        x, y, z = centers[g] - origins[0]
        extent = max(extent, math.sqrt(x * x + y * y + z * z) + boxes[g, 15])
    near = np.empty(no, dtype=np.bool_)
    for o in range(no):
        near[o] = _to_obstacle(origins[0], shapes[o], t) - extent < floats[ints[F_REACH]] + SLACK
    count = 0
    cross = np.empty((3, 3))  # cross[i, j] = a_i . b_j of the pair's boxes
    for p in range(npairs):
        a, b = pairs[p, 1], pairs[p, 2]
        reach = influence[p] + SLACK
        if pairs[p, 0] == 0:
            if not near[b]:
                continue
            bound = _to_obstacle(centers[a], shapes[b], t) - boxes[a, 15]
            if bound < reach:
                gap = _sat_gap(axes[a], centers[a], boxes[a, 12:15], obstacle_axes[b],
                               obstacle_centers[b], obstacle_halves[b], cross)  # fmt: skip
                bound = max(bound, gap)
        else:
            x, y = centers[a, 0] - centers[b, 0], centers[a, 1] - centers[b, 1]
            z = centers[a, 2] - centers[b, 2]
            bound = math.sqrt(x * x + y * y + z * z) - boxes[a, 15] - boxes[b, 15]
            if bound < reach:
                gap = _sat_gap(axes[a], centers[a], boxes[a, 12:15], axes[b], centers[b],
                               boxes[b, 12:15], cross)  # fmt: skip
                bound = max(bound, gap)
        if bound < reach:
            out[count] = p
            count += 1
    return count


@kernel
def _point_terms(J, dJ, support, v, joint, point, normal, row):
    """Add n^T J_p of the point fixed to ``joint`` to ``row``; return n^T (J_p-dot v)."""
    moment = _cross(point, normal)
    twist, rate = np.zeros(6), np.zeros(6)
    for c in range(J.shape[1]):
        if support[joint, c]:
            value = 0.0
            for i in range(3):
                value += normal[i] * J[i, c] + moment[i] * J[3 + i, c]
            row[c] += value
            for i in range(6):
                twist[i] += J[i, c] * v[c]
                rate[i] += dJ[i, c] * v[c]
    w = twist[3:]
    velocity = twist[:3] + _cross(w, point)
    acceleration = rate[:3] + _cross(rate[3:], point) + _cross(w, velocity)
    total = 0.0
    for i in range(3):
        total += normal[i] * acceleration[i]
    return total


@kernel
def _cross(a, b):
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


@kernel
def rows(v, J, dJ, S, ints, floats, close, found, count, C, lower, chosen):
    """Write the rows of the ``len(chosen)`` closest pairs of ``close`` (per pair found
    close: d, n, p1, p2; ``found``: its position) into C and ``lower`` (the unused rows
    inactive) and their entries of ``close`` into ``chosen``; return how many rows are used.
    """
    nv, npairs = ints[NV], ints[NP]
    pairs = ints[ints[I_PAIRS] : ints[I_PAIRS] + 5 * npairs].reshape((npairs, 5))
    support = ints[ints[I_SUPPORT] : ints[I_SUPPORT] + (ints[NJ] + 1) * nv].reshape((-1, nv))
    numbers = floats[ints[F_NUMBERS] : ints[F_NUMBERS] + 4 * npairs].reshape((npairs, 4))
    rate = floats[ints[F_RATE]]
    order = np.empty(count, dtype=np.int64)  # by distance, ties in pair order (stable)
    for k in range(count):
        j = k
        while j > 0 and close[order[j - 1], 0] > close[k, 0]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = k
    used = min(count, len(chosen))
    C[:, :] = 0.0
    lower[:] = -np.inf
    row = np.empty(nv)
    for r in range(used):
        k = order[r]
        chosen[r] = k
        p = found[k]
        d, normal = close[k, 0], close[k, 1:4]
        row[:] = 0.0  # n^T (J_2 - J_1): the robot's point p1 counts against
        drift = _point_terms(J, dJ, support, v, pairs[p, 3], close[k, 4:7], -normal, row)
        if pairs[p, 4] != 0:
            drift += _point_terms(J, dJ, support, v, pairs[p, 4], close[k, 7:10], normal, row)
        closing = 0.0
        for c in range(nv):
            closing += row[c] * v[c]
        for i in range(3):
            closing += normal[i] * numbers[p, i]
        for j in range(S.shape[1]):
            total = 0.0
            for c in range(nv):
                total += row[c] * S[c, j]
            C[r, j] = total
        lower[r] = -2.0 * rate * closing - rate * rate * (d - numbers[p, 3]) - drift
    return used
