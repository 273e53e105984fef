r"""The pulling operator: a spring-damper between the operator's hand and the arm's end point.

.. math::
    F = K\,(p_h - p) + D\,(\dot p_h - \dot p)

with :math:`p_h` the hand and :math:`p` the guided point (world frame).  The defaults
are of the order of a relaxed human arm's end-point impedance: stiffness 300-1000
N/m (Mussa-Ivaldi, Hogan & Bizzi, J. Neurosci. 5(10), 1985) and viscosity 5-30
N s/m (Tsuji, Morasso, Goto & Ito, Biol. Cybern. 72, 1995).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from locoman.errors import ParameterError

from .plant import OperatorAction


@dataclass(frozen=True)
class OperatorSpring:
    """Stiffness and damping of the operator's hold on the end point."""

    stiffness: float = 500.0
    """K [N/m]."""
    damping: float = 20.0
    """D [N s/m]."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.stiffness) and self.stiffness > 0.0):
            raise ParameterError(
                f"operator stiffness must be a positive finite number [N/m], got "
                f"{self.stiffness!r}; a relaxed human arm is 300-1000 N/m"
            )
        if not (math.isfinite(self.damping) and self.damping >= 0.0):
            raise ParameterError(
                f"operator damping must be a finite number >= 0 [N s/m], got {self.damping!r}"
            )

    def force(
        self, action: OperatorAction, t: float, point: np.ndarray, velocity: np.ndarray
    ) -> np.ndarray:
        """Return the (3,) force [N] on the end point at ``point`` moving at ``velocity``.

        The hand moves on from ``action`` (taken at ``action.time``) with its velocity
        and acceleration held, so the force is smooth within a control period.
        """
        s = t - action.time
        hand = action.hand + s * action.hand_velocity + 0.5 * s * s * action.hand_acceleration
        hand_velocity = action.hand_velocity + s * action.hand_acceleration
        return self.stiffness * (hand - point) + self.damping * (hand_velocity - velocity)
