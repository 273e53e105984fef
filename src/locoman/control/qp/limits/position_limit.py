r"""Joint position limits on the acceleration: a look-ahead over one period and a horizon.

For the distance :math:`d = q_{max} - m - q \ge 0` to the upper limit (margin
:math:`m`) and look-ahead times :math:`T` (one period) and :math:`H`:

.. math:: q + \dot q\,t + \tfrac12\ddot q\,t^2 \le q_{max} - m
          \;\Leftrightarrow\; \ddot q \le \frac{2(d - \dot q\,t)}{t^2},
          \qquad t \in \{T, H\},

and the same for the lower limit.  The one-period row keeps the next sample
inside; the horizon row brakes early enough, like a velocity damper.
"""

from __future__ import annotations

import numpy as np

from locoman.control.qp.blocks import Bounds
from locoman.control.qp.state import WholeBodyState, as_index
from locoman.errors import ParameterError

from .limit import Limit, check_positive


class PositionLimit(Limit):
    """q_min + margin <= q(t) <= q_max - margin over the look-ahead, for bounded arm joints.

    :param state: the whole-body state.
    :param lower: lower limit per arm joint [rad] (-inf for none).
    :param upper: upper limit per arm joint [rad] (inf for none).
    :param period: T [s], the control period.
    :param horizon: H [s] >= T, the braking look-ahead.
    :param margin: m [rad] kept from each limit.
    :param name: limit name.
    """

    def __init__(
        self,
        state: WholeBodyState,
        lower: np.ndarray,
        upper: np.ndarray,
        period: float,
        horizon: float = 0.2,
        margin: float = 0.01,
        name: str = "position",
    ) -> None:
        super().__init__(name)
        lower, upper = (np.asarray(x, dtype=float) for x in (lower, upper))
        n = len(state.arm_v)
        if lower.shape != (n,) or upper.shape != (n,) or np.any(lower >= upper):
            raise ParameterError(
                f"limit '{name}': needs lower < upper for each of the {n} arm joints, got "
                f"{lower} and {upper}"
            )
        self.period = check_positive(name, "period", period)
        self.horizon = check_positive(name, "horizon", horizon)
        if self.horizon < self.period:
            raise ParameterError(
                f"limit '{name}': horizon {horizon} s must be >= the period {period} s"
            )
        if not (np.isfinite(margin) and margin >= 0.0):
            raise ParameterError(f"limit '{name}': margin must be >= 0 rad, got {margin!r}")
        bounded = np.flatnonzero(np.isfinite(lower) & np.isfinite(upper))
        if np.any(upper[bounded] - lower[bounded] <= 2.0 * margin):
            raise ParameterError(f"limit '{name}': margin {margin} rad leaves no joint range")
        self.margin = float(margin)
        self.lower, self.upper = lower, upper
        self.joints = bounded
        self.indices = state.arm_v[bounded]
        self._columns = state.columns_of(self.indices)
        self._lo = lower[bounded] + margin
        self._hi = upper[bounded] - margin
        self._positions = as_index(bounded)
        self._rates = as_index(self.indices)
        self._map, self._offset = self._candidates(period, horizon)

    def _candidates(self, t: float, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Return (K, c): the four bounds per joint, K (min(q, hi), max(q, lo), qdot) + c.

        With d_up = hi - min(q, hi) = max(hi - q, 0), the upper bounds at look-ahead s are
        2 (d_up - qdot s) / s^2, linear in (min(q, hi), qdot); the lower ones likewise.
        """
        n = len(self.joints)
        eye = np.eye(n)
        zero = np.zeros((n, n))
        rows, offsets = [], []
        for s in (t, h):
            c = 2.0 / s**2
            rows.append(np.hstack([-c * eye, zero, -c * s * eye]))
            offsets.append(c * self._hi)
        for s in (t, h):
            c = 2.0 / s**2
            rows.append(np.hstack([zero, -c * eye, -c * s * eye]))
            offsets.append(c * self._lo)
        return np.vstack(rows), np.concatenate(offsets)

    def compute_bounds(self, state: WholeBodyState) -> Bounds:
        """Return the tightest of the one-period and horizon bounds on the accelerations."""
        q = state.arm_positions()[self._positions]
        z = np.concatenate((np.minimum(q, self._hi), np.maximum(q, self._lo), state.v[self._rates]))
        candidates = self._map.dot(z)
        candidates += self._offset
        t_up, h_up, t_down, h_down = candidates.reshape(4, -1)
        return Bounds(
            "acceleration",
            self._columns,
            np.maximum(t_down, h_down),
            np.minimum(t_up, h_up),
        )
