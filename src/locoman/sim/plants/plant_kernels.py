r"""The compiled arithmetic of the full plant's RK4 step (Pinocchio's CRBA and RNEA stay calls).

Each of RK4's four stages is two kernel calls around Pinocchio's ``crba`` and
``nonLinearEffects``: :func:`stage_in` forms the stage's coordinates, its
configuration q and velocity :math:`v = S\nu` in a work buffer whose views Pinocchio
reads; :func:`stage_out` solves :math:`S^T M S\,\dot\nu = \tau - S^T h` (eq. (6); a motor
on the sloping part of its line adds the step times its slope to the diagonal), maps
v to the coordinates' rates and, after the fourth stage, combines the stages.  The
arithmetic and its order are :class:`~locoman.sim.plants.full_plant.WholeBodyDynamics`'s
(the tests compare both).

Work buffer ``w``: theta0 (nv), nu0 (nx), k_theta (4 x nv), k_nu (4 x nx), the stage's
theta (nv) and nu (nx), q (nq), v (nv), tau (nx), the external force (nx), the motors'
stall torques (nx) and no-load speeds (nx), then dt and 1 when the motors clip tau.
``ip``: nv, nx, nq, the number of copied, trigonometric and planar entries, then their
(q index, v index) pairs and the planar roots' v indices; ``fp``: S (nv x nx).
"""

from __future__ import annotations

import math

import numpy as np

from locoman.model.jit import kernel


def work_size(nv: int, nx: int, nq: int) -> int:
    """Return the length of the work buffer."""
    return 7 * nv + 10 * nx + nq + 2


def work_views(w: np.ndarray, nv: int, nx: int, nq: int) -> tuple:
    """Return the views (theta0, nu0, theta, nu, q, v, tau, external, stall, no_load, flags)."""
    o = 5 * (nv + nx)
    sizes = [nv, nx, nq, nv, nx, nx, nx, nx, 2]
    parts = np.split(w[o:], np.cumsum(sizes)[:-1])
    return (w[:nv], w[nv : nv + nx], *parts)


@kernel
def _offsets(nv, nx, nq):
    """Return the offsets of theta0, nu0, k_theta, k_nu, theta, nu, q, v, tau, external, stall,
    no_load and the flags (dt, motors on) in the work buffer."""
    kt = nv + nx
    kn = kt + 4 * nv
    th = kn + 4 * nx
    nu = th + nv
    q = nu + nx
    v = q + nq
    tau = v + nv
    external = tau + nx
    stall = external + nx
    no_load = stall + nx
    flags = no_load + nx
    return 0, nv, kt, kn, th, nu, q, v, tau, external, stall, no_load, flags


@kernel
def _solve(matrix, rhs):
    """Return x with matrix x = rhs: Gaussian elimination with partial pivoting (LAPACK's
    gesv, written out: it compiles in a fraction of numba's LAPACK binding's time)."""
    n = len(rhs)
    a = matrix.copy()
    x = rhs.copy()
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(a[row, col]) > abs(a[pivot, col]):
                pivot = row
        if pivot != col:
            for j in range(n):
                a[col, j], a[pivot, j] = a[pivot, j], a[col, j]
            x[col], x[pivot] = x[pivot], x[col]
        for row in range(col + 1, n):
            factor = a[row, col] / a[col, col]
            for j in range(col, n):
                a[row, j] -= factor * a[col, j]
            x[row] -= factor * x[col]
    for row in range(n - 1, -1, -1):
        total = x[row]
        for j in range(row + 1, n):
            total -= a[row, j] * x[j]
        x[row] = total / a[row, row]
    return x


@kernel
def stage_in(w, fp, ip, stage):
    """Form stage ``stage`` (0-3)'s theta, nu, q and v = S nu in ``w``."""
    nv, nx, nq = ip[0], ip[1], ip[2]
    theta0, nu0, kt, kn, th, nu, q, v, _, _, _, _, flags = _offsets(nv, nx, nq)
    step = w[flags]
    scale = 0.0 if stage == 0 else (step if stage == 3 else 0.5 * step)
    previous = max(stage - 1, 0)
    for i in range(nv):
        w[th + i] = w[theta0 + i] + scale * w[kt + previous * nv + i] if stage else w[theta0 + i]
    for i in range(nx):
        w[nu + i] = w[nu0 + i] + scale * w[kn + previous * nx + i] if stage else w[nu0 + i]
    n_copy, n_trig = ip[3], ip[4]
    o = 6
    for k in range(n_copy):
        w[q + ip[o + 2 * k]] = w[th + ip[o + 2 * k + 1]]
    o += 2 * n_copy
    for k in range(n_trig):
        angle = w[th + ip[o + 2 * k + 1]]
        w[q + ip[o + 2 * k]] = math.cos(angle)
        w[q + ip[o + 2 * k] + 1] = math.sin(angle)
    S = fp[: nv * nx].reshape((nv, nx))
    for i in range(nv):
        total = 0.0
        for j in range(nx):
            total += S[i, j] * w[nu + j]
        w[v + i] = total


@kernel
def stage_out(w, fp, ip, M, h, stage):
    """Write stage ``stage``'s rates: d theta/dt from v, d nu/dt from (S^T M S)^-1 (tau - S^T h)
    with tau clipped to the motors' torque-speed line (when on) plus the external force;
    after the last stage, replace (theta0, nu0) by the RK4 combination."""
    nv, nx, nq = ip[0], ip[1], ip[2]
    theta0, nu0, kt, kn, th, nu, _, v, tau, external, stall, no_load, flags = _offsets(nv, nx, nq)
    S = fp[: nv * nx].reshape((nv, nx))
    mass = np.empty((nv, nv))
    for a in range(nv):
        for b in range(nv):
            mass[a, b] = M[a, b] if a <= b else M[b, a]  # CRBA fills the upper triangle
    product = np.zeros((nv, nx))
    for a in range(nv):
        for b in range(nv):
            if mass[a, b] != 0.0:
                for j in range(nx):
                    product[a, j] += mass[a, b] * S[b, j]
    reduced = np.zeros((nx, nx))
    for a in range(nv):
        for i in range(nx):
            if S[a, i] != 0.0:
                for j in range(nx):
                    reduced[i, j] += S[a, i] * product[a, j]
    rhs = np.empty(nx)
    for i in range(nx):
        total = 0.0
        for a in range(nv):
            total += S[a, i] * h[a]
        torque = w[tau + i]
        if w[flags + 1] != 0.0:  # MotorRatings.limits at the stage's rate
            peak, line = w[stall + i], 1.0 - w[nu + i] / w[no_load + i]
            high, low = min(peak, peak * line), max(-peak, -peak * (2.0 - line))
            rate = w[nu + i]  # on the line or at its corner: the drag acts within the step
            if (torque > high and rate >= 0.0) or (torque < low and rate <= 0.0):
                reduced[i, i] += w[flags] * peak / w[no_load + i]  # the line's drag, implicit
            torque = min(max(torque, low), high)
        rhs[i] = (torque + w[external + i]) - total
    nu_dot = _solve(reduced, rhs)
    for i in range(nx):
        w[kn + stage * nx + i] = nu_dot[i]
    for i in range(nv):
        w[kt + stage * nv + i] = w[v + i]
    o = 6 + 2 * ip[3] + 2 * ip[4]
    for k in range(ip[5]):
        iv = ip[o + k]
        c, s = math.cos(w[th + iv + 2]), math.sin(w[th + iv + 2])
        vx, vy = w[v + iv], w[v + iv + 1]
        w[kt + stage * nv + iv] = c * vx - s * vy
        w[kt + stage * nv + iv + 1] = s * vx + c * vy
    if stage == 3:
        sixth = w[flags] / 6.0
        for i in range(nv):
            k1, k2, k3, k4 = w[kt + i], w[kt + nv + i], w[kt + 2 * nv + i], w[kt + 3 * nv + i]
            w[theta0 + i] = w[theta0 + i] + sixth * (k1 + 2.0 * (k2 + k3) + k4)
        for i in range(nx):
            k1, k2, k3, k4 = w[kn + i], w[kn + nx + i], w[kn + 2 * nx + i], w[kn + 3 * nx + i]
            w[nu0 + i] = w[nu0 + i] + sixth * (k1 + 2.0 * (k2 + k3) + k4)
