"""Up-front checks that the arm can follow an operator path at all.

A run is refused (:class:`~locoman.errors.TrajectoryError`) before any work when

- the path starts beyond the arm's reach from its base at the start
  (``|p(0) - base| > reach``: the guided point cannot be put there);
- the path's height leaves the arm's reach at some time (``|z(t) - z_base| >
  reach``: the platform moves in the plane, so no driving brings it closer);
- the path is faster than the platform can drive at some time (the speed over
  one control period exceeds ``top_speed``): the arm would be dragged out of
  reach;
- a hand jump is longer than the arm's reach.

The bounds come from :mod:`locoman.model.workspace`, with a margin of 1 mm and
1e-9 relative so that a path exactly at a limit passes.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from locoman.errors import SingularityError, TrajectoryError
from locoman.model.reference import ReferencePoint, arm_configuration
from locoman.model.robot import MobileManipulator
from locoman.model.workspace import Workspace
from locoman.sim.faults import HandJerk
from locoman.sim.paths import OperatorPath, make_path

_MARGIN = 1e-3
"""Slack on the reach [m]."""

_CHUNK = 65536
"""Path samples checked at a time."""


def _name(path: OperatorPath) -> str:
    source = getattr(path, "source", None)
    return f"the path in {source}" if source else "the path"


def check_path(path: OperatorPath, space: Workspace, duration: float, period: float) -> None:
    """Return None if the arm can follow ``path`` for ``duration`` s, sampled every ``period``.

    :raises TrajectoryError: naming the time, the value and the limit (see the module).
    """
    name = _name(path)
    start = path.position(0.0)
    distance = float(np.linalg.norm(start - space.base))
    if distance > space.reach + _MARGIN:
        raise TrajectoryError(
            f"{name} starts at {np.round(start, 3).tolist()} m, {distance:.3g} m from the arm's "
            f"base at {np.round(space.base, 3).tolist()} m, but the arm reaches at most "
            f"{space.reach:.3f} m; start the path within reach (the hand's start is where the "
            "arm's guided point is at the start)"
        )
    samples = int(np.floor(duration / period)) + 1
    height_max, height_at, z_at = -1.0, 0.0, 0.0
    speed_max, speed_at = -1.0, 0.0
    previous = None
    for first in range(0, samples, _CHUNK):  # an hour of path in a few MB, not hundreds
        times = np.arange(first, min(first + _CHUNK, samples)) * period
        points = path.position(times)
        height = np.abs(points[:, 2] - space.base[2])
        k = int(np.argmax(height))
        if height[k] > height_max:
            height_max, height_at, z_at = float(height[k]), float(times[k]), float(points[k, 2])
        steps = points if previous is None else np.vstack([previous, points])
        if len(steps) > 1:
            speed = np.linalg.norm(np.diff(steps, axis=0), axis=1) / period
            k = int(np.argmax(speed))
            if speed[k] > speed_max:
                speed_max = float(speed[k])
                speed_at = float(times[k] if previous is None else (first + k - 1) * period)
        previous = points[-1:]
    if height_max > space.reach + _MARGIN:
        raise TrajectoryError(
            f"{name} is at height z = {z_at:.3f} m at t = {height_at:.2f} s, "
            f"{height_max:.3g} m from the arm's base height {space.base[2]:.3f} m; the arm "
            f"reaches at most {space.reach:.3f} m"
        )
    if speed_max > space.top_speed * (1.0 + 1e-9):
        raise TrajectoryError(
            f"{name} moves at {speed_max:.3g} m/s at t = {speed_at:.2f} s, faster than "
            f"the platform's top speed {space.top_speed:.3g} m/s; slow the path down"
        )


def check_jump(jump: np.ndarray, space: Workspace) -> None:
    """Return None if a hand jump of ``jump`` (3,) [m] stays within the arm's reach.

    :raises TrajectoryError: the jump is longer than the reach.
    """
    size = float(np.linalg.norm(jump))
    if not np.isfinite(size) or size > space.reach:
        raise TrajectoryError(
            f"a hand jump of {size:.3g} m is longer than the arm's reach {space.reach:.3f} m; "
            "the arm cannot follow it"
        )


W_MIN = 1e-6
"""The smallest manipulability w_max a run accepts (below it the arm cannot move its point)."""


def check_manipulability(robot, reference) -> None:
    """Return None if the arm can move its guided point in the plane (w_max >= :data:`W_MIN`).

    :raises SingularityError: naming the frame, and why it may be fixed.
    """
    w = reference.manipulability
    if w >= W_MIN:
        return
    frame = robot.model.frames[robot.guided_frame_id]
    moving = [robot.model.joints[robot.model.getJointId(n)].shortname() for n in robot.arm_joints]
    if frame.type == pin.FrameType.JOINT:
        why = (
            f"'{frame.name}' is the frame of a joint, at its origin, which that joint does not move"
        )
    elif moving and all("P" in kind for kind in moving):
        why = "the arm's joints are all prismatic and do not move it in two directions of the plane"
    else:
        why = "its arm joints cannot move it in two directions of the plane"
    raise SingularityError(
        f"the arm cannot move its guided point '{frame.name}': its manipulability w_max = {w:.3g}"
        f" is below {W_MIN:g} in every configuration ({why}); choose a link frame on the arm's "
        "last link as ee=FRAME, or an arm with revolute joints",
        parameter="ee",
    )


def start_of_path(robot: MobileManipulator, reference: ReferencePoint, tip: str) -> np.ndarray:
    """Return the world position of the path's frame with the platform at the origin, heading
    +X, and the arm at its preferred configuration [m]."""
    frame = robot.ee_frame_id if tip == "ee" else robot.guided_frame_id
    q = arm_configuration(robot, reference.arm_configuration)
    return robot.frame_placement(q, frame).translation.copy()


def check_feasible(scenario, robot, reference, path, duration: float) -> None:
    """Return None if the arm can follow ``path`` for ``duration`` [s], its hand jumps too
    (the scenario's, or one the path carries as a :class:`HandJerk`).

    :raises TrajectoryError: out of reach or too fast (above).
    :raises SingularityError: the arm cannot move its guided point at all.
    """
    from locoman.model.workspace import workspace

    check_manipulability(robot, reference)
    frame = scenario.tip_frame_id(robot)
    space = workspace(robot, frame, arm_configuration(robot, reference.arm_configuration))
    jumps = []
    while isinstance(path, HandJerk):  # a jump is a fault on purpose, not a path's speed
        jumps.append(path.offset)
        path = path.path
    if scenario.faults.hand_jump is not None:
        jumps.append(np.array([*scenario.faults.hand_jump[1:], 0.0]))
    check_path(path, space, duration, scenario.loop.period)
    for jump in jumps:
        check_jump(jump, space)


def checked_path(scenario, robot, reference) -> OperatorPath:
    """Return the operator's path of ``scenario`` for ``robot`` (with its ``reference``
    point), refused if the arm cannot follow it; the hand jump, a fault, is added by
    :func:`~locoman.sim.scenario.build`.

    :raises TrajectoryError: see :func:`check_path` and :func:`check_jump`.
    """
    start = start_of_path(robot, reference, scenario.tip_frame)
    duration = scenario.duration
    path = make_path(scenario.trajectory, start, scenario.speed, duration or 20.0)
    check_feasible(scenario, robot, reference, path, duration or path.duration)
    return path
