r"""The compiled arithmetic of the QP step: the default tasks and limits, assembly, torques.

One call of :func:`assemble` per control step does, after Pinocchio's calls, what
the Python tasks, limits and :class:`~locoman.control.qp.in_place.InPlaceQp`
do (and stay the oracle of: the tests compare both at random states):

.. math::
    R = \mathrm{diag}(\sqrt{w})\,J S, \quad H = R^T R + D, \quad
    f = R^T \mathrm{diag}(\sqrt{w})\,e + \textstyle\sum_{joint} w\,e,

the box bounds of the velocity and position limits, the equality rows of the
joint holds and the rows :math:`S^T M S` of the torque limits with their bounds
shifted by :math:`S^T h` (eq. (6)).  Its data come in two packed arrays laid out
by :mod:`locoman.control.qp.compiled`: ``ip`` (counts, indices and the offsets of
each part, header slots below) and ``fp`` (gains, weights, targets, bounds, S);
every result goes into one flat buffer ``out`` whose views the solver reads.
A call of a compiled function costs about 0.1-0.3 us per argument here, hence the
packing.
"""

from __future__ import annotations

import math

import numpy as np

from locoman.model.jit import kernel

# ip header: sizes, then per part its count and the ip offsets of its index arrays
NV, NX, ROOT_Q, N_ROWS, N_C, N_EQ = 0, 1, 2, 3, 4, 5
EE_N, EE_AXES, PR_ON, YAW_ON = 6, 7, 8, 9
M_ROWS, M_COLS, M_ROW_IDX, M_VIDX, M_XCOLS = 10, 11, 12, 13, 14
P_N, P_VIDX, P_XCOLS, P_QIDX, P_KIND = 15, 16, 17, 18, 19
V_N, V_XCOL, V_VIDX = 20, 21, 22
X_N, X_XCOL, X_QIDX, X_KIND, X_VIDX = 23, 24, 25, 26, 27
T_N, T_XCOL, H_N, H_XCOL = 28, 29, 30, 31
# ... and the fp offsets of each part's numbers
F_EE, F_PR, F_YAW, F_M, F_P, F_V, F_X, F_T, F_H, F_DIAG, F_S = range(32, 43)
HEADER = 43
SINGULAR = 1e-10
"""det(J J^T) below this times (tr / m)^m: the gradient's closed form is not used."""


@kernel
def _joint_position(q, index, kind):
    """Return a joint's value from q: scalar joints (kind 1), continuous (cos, sin) (kind 2)."""
    if kind == 2:
        return math.atan2(q[index + 1], q[index])
    return q[index]


@kernel
def _reduced_terms(M, nle, S, nv, nx, rm, rb):
    """Write S^T M S into rm and S^T h into rb."""
    product = np.empty((nv, nx))
    for a in range(nv):
        for j in range(nx):
            total = 0.0
            for b in range(nv):
                total += M[a, b] * S[b, j]
            product[a, j] = total
    for i in range(nx):
        for j in range(nx):
            total = 0.0
            for a in range(nv):
                total += S[a, i] * product[a, j]
            rm[i, j] = total
        total = 0.0
        for a in range(nv):
            total += S[a, i] * nle[a]
        rb[i] = total


@kernel
def _row_tasks(q, v, jac_ee, drift_ee, pos_ee, ff_ee, outer, fp, ip, jac, err):
    """Fill the stacked rows J (rows x nv) and errors e of the platform, end effector and yaw
    damping tasks, each row scaled by sqrt(w)."""
    nv = ip[NV]
    jac[:, :] = 0.0
    r = 0
    if ip[PR_ON]:  # P_r on the root body: closed-form Jacobian and drift (omega e_z x rate)
        o = ip[F_PR]
        scale, rx, ry = fp[o], fp[o + 1], fp[o + 2]
        i = ip[ROOT_Q]
        c, s = q[i + 2], q[i + 3]
        rows = ((c, -s, -c * ry - s * rx), (s, c, -s * ry + c * rx))
        rate = np.zeros(2)
        for a in range(2):
            for k in range(3):
                jac[r + a, k] = rows[a][k]
                rate[a] += rows[a][k] * v[k]
        err[r] = scale * (-v[2] * rate[1] - outer[0])
        err[r + 1] = scale * (v[2] * rate[0] - outer[1])
        for a in range(2):
            for k in range(3):
                jac[r + a, k] *= scale
        r += 2
    n = ip[EE_N]
    if n:
        o = ip[F_EE]
        scale, kp, kd = fp[o], fp[o + 1], fp[o + 2]
        for k in range(n):
            a = ip[ip[EE_AXES] + k]
            rate = 0.0
            for b in range(nv):
                rate += jac_ee[a, b] * v[b]
                jac[r, b] = scale * jac_ee[a, b]
            err[r] = scale * (rate * kd + drift_ee[a] + kp * pos_ee[a] - ff_ee[a])
            r += 1
    if ip[YAW_ON]:
        o = ip[F_YAW]
        jac[r, 2] = fp[o]
        err[r] = fp[o] * (fp[o + 1] * v[2] - fp[o + 2])


@kernel
def _manipulability(q, v, jac_g, hess, fp, ip, f):
    """Add w times the manipulability task's error to f; return False near a singular G."""
    m, n, nv = ip[M_ROWS], ip[M_COLS], ip[NV]
    rows, cols = ip[ip[M_ROW_IDX] : ip[M_ROW_IDX] + m], ip[ip[M_VIDX] : ip[M_VIDX] + n]
    jac = np.empty((m, n))
    for a in range(m):
        for b in range(n):
            jac[a, b] = jac_g[rows[a], cols[b]]
    gram = np.zeros((m, m))
    for a in range(m):
        for b in range(m):
            for c in range(n):
                gram[a, b] += jac[a, c] * jac[b, c]
    adj = np.empty((m, m))
    if m == 3:
        a, b, c, e, g, i = gram[0, 0], gram[0, 1], gram[0, 2], gram[1, 1], gram[1, 2], gram[2, 2]
        c00, c01, c02, c12 = e * i - g * g, c * g - b * i, b * g - c * e, b * c - a * g
        adj[0, 0], adj[0, 1], adj[0, 2] = c00, c01, c02
        adj[1, 0], adj[1, 1], adj[1, 2] = c01, a * i - c * c, c12
        adj[2, 0], adj[2, 1], adj[2, 2] = c02, c12, a * e - b * b
        det, scale = a * c00 + b * c01 + c * c02, ((a + e + i) / 3.0) ** 3
    elif m == 2:
        a, b, d = gram[0, 0], gram[0, 1], gram[1, 1]
        adj[0, 0], adj[0, 1], adj[1, 0], adj[1, 1] = d, -b, -b, a
        det, scale = a * d - b * b, ((a + d) / 2.0) ** 2
    else:
        det, scale = gram[0, 0], gram[0, 0]
        adj[0, 0] = 1.0
    if not det > SINGULAR * scale:
        return False
    w = math.sqrt(det)
    o = ip[F_M]
    weight, gain, damping, w_max = fp[o], fp[o + 1], fp[o + 2], fp[o + 3]
    product = np.zeros((m, n))
    for a in range(m):
        for b in range(n):
            for c in range(m):
                product[a, b] += adj[a, c] * jac[c, b]
    factor = -gain * (w / det) / w_max
    xcols = ip[M_XCOLS]
    for k in range(n):
        direction = 0.0
        for a in range(m):
            for b in range(n):
                direction += product[a, b] * hess[rows[a] + 6 * cols[b] + 6 * nv * cols[k]]
        f[ip[xcols + k]] += weight * (direction * factor + damping * v[cols[k]])
    return True


@kernel
def _posture(q, v, target, fp, ip, f):
    """Add w times the posture task's error K_d qdot - K_p (q* - q) to f."""
    o = ip[F_P]
    weight, kp, kd = fp[o], fp[o + 1], fp[o + 2]
    for k in range(ip[P_N]):
        value = _joint_position(q, ip[ip[P_QIDX] + k], ip[ip[P_KIND] + k])
        rate = v[ip[ip[P_VIDX] + k]]
        f[ip[ip[P_XCOLS] + k]] += weight * (kd * rate - kp * (target[k] - value))


@kernel
def _limits(q, v, rm, rb, fp, ip, C, upper, lower):
    """Write the box bounds, the joint holds' equality rows and the torque limits' rows."""
    nx = ip[NX]
    upper[:nx] = np.inf
    lower[:nx] = -np.inf
    o = ip[F_V]
    for k in range(ip[V_N]):
        col = ip[ip[V_XCOL] + k]
        scaled = v[ip[ip[V_VIDX] + k]] * fp[o + 3 * k + 2]
        lower[col] = max(lower[col], fp[o + 3 * k] - scaled)
        upper[col] = min(upper[col], fp[o + 3 * k + 1] - scaled)
    o = ip[F_X]
    for k in range(ip[X_N]):
        col = ip[ip[X_XCOL] + k]
        value = _joint_position(q, ip[ip[X_QIDX] + k], ip[ip[X_KIND] + k])
        rate = v[ip[ip[X_VIDX] + k]]
        lo, hi, t, h = fp[o + 4 * k], fp[o + 4 * k + 1], fp[o + 4 * k + 2], fp[o + 4 * k + 3]
        ct, ch = 2.0 / t**2, 2.0 / h**2
        top, bottom = min(value, hi), max(value, lo)
        up = min(ct * hi - ct * top - ct * t * rate, ch * hi - ch * top - ch * h * rate)
        down = max(ct * lo - ct * bottom - ct * t * rate, ch * lo - ch * bottom - ch * h * rate)
        lower[col] = max(lower[col], down)
        upper[col] = min(upper[col], up)
    C[:, :] = 0.0
    o = ip[F_H]
    for k in range(ip[H_N]):
        C[k, ip[ip[H_XCOL] + k]] = 1.0
        upper[nx + k] = lower[nx + k] = fp[o + k]
    o, start = ip[F_T], ip[H_N]
    for k in range(ip[T_N]):
        col = ip[ip[T_XCOL] + k]
        row = start + k
        for j in range(nx):
            C[row, j] = rm[col, j]
        lower[nx + row] = fp[o + 2 * k] - rb[col]
        upper[nx + row] = fp[o + 2 * k + 1] - rb[col]


@kernel
def assemble(
    q, v, M, nle, jac_ee, drift_ee, pos_ee, ff_ee, outer, jac_g, hess, target, fp, ip, out
):
    """Rewrite the QP in ``out`` for the state (q, v); return 0, or 1 when the manipulability
    gradient is near a singular configuration (the caller then runs the Python path)."""
    nv, nx, nrows, nc = ip[NV], ip[NX], ip[N_ROWS], ip[N_C]
    S = fp[ip[F_S] : ip[F_S] + nv * nx].reshape((nv, nx))
    start = 0
    H = out[start : start + nx * nx].reshape((nx, nx))
    start += nx * nx
    f = out[start : start + nx]
    start += nx
    C = out[start : start + nc * nx].reshape((nc, nx))
    start += nc * nx
    upper = out[start : start + nx + nc]
    start += nx + nc
    lower = out[start : start + nx + nc]
    start += nx + nc
    rm = out[start : start + nx * nx].reshape((nx, nx))
    start += nx * nx
    rb = out[start : start + nx]
    start += nx
    jac = np.empty((nrows, nv))
    err = np.empty(nrows)
    _reduced_terms(M, nle, S, nv, nx, rm, rb)
    _row_tasks(q, v, jac_ee, drift_ee, pos_ee, ff_ee, outer, fp, ip, jac, err)
    reduced = np.zeros((nrows, nx))
    for r in range(nrows):
        for a in range(nv):
            if jac[r, a] != 0.0:
                for j in range(nx):
                    reduced[r, j] += jac[r, a] * S[a, j]
    diagonal = ip[F_DIAG]
    for i in range(nx):
        for j in range(nx):
            total = 0.0
            for r in range(nrows):
                total += reduced[r, i] * reduced[r, j]
            H[i, j] = total
        H[i, i] += fp[diagonal + i]
        total = 0.0
        for r in range(nrows):
            total += err[r] * reduced[r, i]
        f[i] = total
    if ip[M_ROWS] and not _manipulability(q, v, jac_g, hess, fp, ip, f):
        return 1
    if ip[P_N]:
        _posture(q, v, target, fp, ip, f)
    _limits(q, v, rm, rb, fp, ip, C, upper, lower)
    return 0


@kernel
def torques(rm, rb, x):
    r"""Return :math:`\tau = S^T M S\,\dot\nu + S^T h` [N m] (eq. (6))."""
    n = len(rb)
    tau = np.empty(n)
    for i in range(n):
        total = rb[i]
        for j in range(n):
            total += rm[i, j] * x[j]
        tau[i] = total
    return tau
