"""Generalized coordinates: unwrapped joint angles <-> Pinocchio configurations.

Pinocchio stores a planar root joint as ``(x, y, cos phi, sin phi)`` with a
velocity ``(v_x, v_y, omega)`` in the *base* frame, and a continuous joint as
``(cos theta, sin theta)``.  The paper works in world-frame, unwrapped
coordinates, e.g. ``(x_c, y_c, phi, theta_r, theta_l)``.  A
:class:`Coordinates` object maps between the two for a given model: the
coordinate vector ``theta`` has one entry per velocity (``nv`` entries), with
angles unwrapped, so that ``phi - c (theta_r - theta_l)`` can be tracked over
many wheel turns.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from locoman.errors import JointError

_PLANAR = "planar"
_CONTINUOUS = "continuous"
_SCALAR = "scalar"


def _joint_kind(joint: pin.JointModel, name: str) -> str:
    short = joint.shortname()
    if short == "JointModelPlanar":
        return _PLANAR
    if joint.nq == 2 and joint.nv == 1:
        return _CONTINUOUS
    if joint.nq == 1 and joint.nv == 1:
        return _SCALAR
    raise JointError(
        f"joint '{name}' has type {short} (nq={joint.nq}, nv={joint.nv}); locoman supports a "
        "planar root joint and revolute, continuous or prismatic joints; lock or remove it"
    )


class Coordinates:
    """Maps unwrapped generalized coordinates ``theta`` (size nv) to configurations ``q``."""

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        planar_q, planar_v, cont_q, cont_v, scal_q, scal_v = [], [], [], [], [], []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            kind = _joint_kind(joint, model.names[jid])
            iq, iv = joint.idx_q, joint.idx_v
            if kind == _PLANAR:
                planar_q.append(iq)
                planar_v.append(iv)
            elif kind == _CONTINUOUS:
                cont_q.append(iq)
                cont_v.append(iv)
            else:
                scal_q.append(iq)
                scal_v.append(iv)
        self._planar_q = np.array(planar_q, dtype=int)
        self._planar_v = np.array(planar_v, dtype=int)
        self._cont_q = np.array(cont_q, dtype=int)
        self._cont_v = np.array(cont_v, dtype=int)
        self._scal_q = np.array(scal_q, dtype=int)
        self._scal_v = np.array(scal_v, dtype=int)
        self._angle_v = np.concatenate([self._planar_v + 2, self._cont_v]).astype(int)
        # One gather per kind: angles stored as (cos, sin), positions copied.
        self._trig_v = self._angle_v
        self._cos_q = np.concatenate([self._planar_q + 2, self._cont_q]).astype(int)
        self._sin_q = self._cos_q + 1
        self._copy_q = np.concatenate([self._planar_q, self._planar_q + 1, self._scal_q]).astype(
            int
        )
        self._copy_v = np.concatenate([self._planar_v, self._planar_v + 1, self._scal_v]).astype(
            int
        )
        self._copy_pairs = list(zip(self._copy_q.tolist(), self._copy_v.tolist(), strict=True))
        self._trig_pairs = list(zip(self._cos_q.tolist(), self._trig_v.tolist(), strict=True))
        self._planar_list = self._planar_v.tolist()

    @property
    def size(self) -> int:
        """Return the number of generalized coordinates (= model.nv)."""
        return self.model.nv

    def to_configuration(self, theta: np.ndarray) -> np.ndarray:
        """Return the Pinocchio configuration q for the coordinates ``theta``."""
        # Plain floats: for the small vectors of a control step, math on Python floats
        # costs a fraction of numpy's per-call overhead.
        values = theta.tolist() if isinstance(theta, np.ndarray) else list(theta)
        q = [0.0] * self.model.nq
        for iq, iv in self._copy_pairs:
            q[iq] = values[iv]
        for iq, iv in self._trig_pairs:
            q[iq] = math.cos(values[iv])
            q[iq + 1] = math.sin(values[iv])
        return np.array(q)

    def from_configuration(self, q: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
        """Return coordinates for ``q``; angles are unwrapped to lie within pi of ``near``."""
        q = np.asarray(q, dtype=float)
        theta = np.empty(self.model.nv)
        for iq, iv in zip(self._planar_q, self._planar_v, strict=True):
            theta[iv : iv + 3] = (q[iq], q[iq + 1], np.arctan2(q[iq + 3], q[iq + 2]))
        theta[self._cont_v] = np.arctan2(q[self._cont_q + 1], q[self._cont_q])
        theta[self._scal_v] = q[self._scal_q]
        if near is not None:
            a = self._angle_v
            theta[a] = near[a] + np.remainder(theta[a] - near[a] + np.pi, 2 * np.pi) - np.pi
        return theta

    def rates_from_velocity(self, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Return d(theta)/dt for the Pinocchio velocity ``v`` (base frame -> world frame)."""
        rates = v.tolist() if isinstance(v, np.ndarray) else list(v)
        for iv in self._planar_list:
            phi = float(theta[iv + 2])
            c, s = math.cos(phi), math.sin(phi)
            vx, vy = rates[iv], rates[iv + 1]
            rates[iv] = c * vx - s * vy
            rates[iv + 1] = s * vx + c * vy
        return np.array(rates)

    def velocity_from_rates(self, theta: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Return the Pinocchio velocity v for coordinate rates ``d(theta)/dt``."""
        v = np.array(rates, dtype=float)
        for iv in self._planar_v:
            phi = theta[iv + 2]
            c, s = np.cos(phi), np.sin(phi)
            xd, yd = rates[iv], rates[iv + 1]
            v[iv] = c * xd + s * yd
            v[iv + 1] = -s * xd + c * yd
        return v

    def velocity_map(self, theta: np.ndarray) -> np.ndarray:
        """Return G(theta) with d(theta)/dt = G v, an nv x nv matrix."""
        g = np.eye(self.model.nv)
        for iv in self._planar_v:
            phi = theta[iv + 2]
            c, s = np.cos(phi), np.sin(phi)
            g[iv : iv + 2, iv : iv + 2] = ((c, -s), (s, c))
        return g
