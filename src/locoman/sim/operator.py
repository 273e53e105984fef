"""The operator: where the hand is each period (the path the controller does not know).

:class:`PathOperator` moves the hand along an :class:`~locoman.sim.paths.OperatorPath`;
the plant decides what the hand does to the robot (a kinematic arm follows it; a pulling
operator drags the end effector through a spring-damper).
"""

from __future__ import annotations

from typing import Protocol

from locoman.sim.plants.plant import OperatorAction

from .paths import OperatorPath


class Operator(Protocol):
    """Anything that says what the operator does at time ``t``."""

    def act(self, t: float) -> OperatorAction:
        """Return the operator's action at time ``t`` [s]."""


class PathOperator:
    """The hand moves along ``path``; its derivatives are the path's (:meth:`OperatorPath.targets`).

    :param path: the hand's path (world frame).
    :param period: the control period [s] (to place the path's events in a period).
    """

    def __init__(self, path: OperatorPath, period: float) -> None:
        self.path = path
        self.period = period
        self._events = getattr(path, "event", None)  # operator-side faults, e.g. HandJerk

    def act(self, t: float) -> OperatorAction:
        """Return where the hand is at ``t`` [s], and the event acting then, if any."""
        event = self._events(t, self.period) if self._events is not None else None
        return OperatorAction(t, self.path.position(t), self.path.targets, event)
