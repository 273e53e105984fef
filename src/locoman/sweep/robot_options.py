"""A sweep's robot with its own base: the keys that name it, and the robot each run loads.

``locoman simulate --robot NAME_OR_PATH [--wheels R L] [--wheel-radius R] [--track T]
[--lock J ...] [--package-dir NAME=DIR ...] [--xacro-arg NAME:=VALUE ...]`` loads a robot
that is not a :class:`~locoman.sim.scenario.Scenario` field; a SPEC names it with the same
keys (``robot``, ``wheels``, ``wheel_radius``, ``track``, ``lock``, ``package_dir``,
``xacro_arg``, and ``ee`` as for an arm), in ``[base]`` or as axes.  Each worker process
loads each robot once (:func:`run_robot`); a run's robot is loaded and checked, like every
other axis value, before the sweep starts.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from locoman.errors import ParameterError
from locoman.model.reference import ReferencePoint, reference_point
from locoman.model.robot import MobileManipulator, load_robot
from locoman.sim.option_table import OPTIONS, SCENARIO, Option

ROBOT_OPTIONS = (
    Option("robot", str, None, "a robot with its own base: a name (tiago) or a URDF/xacro "
           "path (with wheels)", SCENARIO),
    Option("wheels", str, None, "driving-wheel joints of a robot file", SCENARIO, nargs=2,
           metavar=("RIGHT_JOINT", "LEFT_JOINT")),
    Option("wheel_radius", float, None, "wheel tread radius [m] where the geometry does not "
           "tell it", SCENARIO),
    Option("track", float, None, "2b: distance between the wheel treads [m] where the "
           "geometry does not tell it", SCENARIO),
    Option("lock", str, None, "joints of the robot to lock at neutral", SCENARIO, nargs="*"),
    Option("package_dir", str, None, "folders of package:// packages, NAME=DIR", SCENARIO,
           nargs="*"),
    Option("xacro_arg", str, None, "arguments of a xacro description, NAME:=VALUE", SCENARIO,
           nargs="*"),
)  # fmt: skip
"""The options of ``simulate`` that name a robot with its own base (its command-line
options, with underscores); ``ee`` is the option table's."""

ROBOT_KEYS = tuple(o.name for o in ROBOT_OPTIONS)
SIMULATE_OPTIONS = (*OPTIONS, *ROBOT_OPTIONS)
"""Every key of a SPEC of ``simulate``'s runs: the option table's and the robot's."""
SIMULATE_BY_NAME = {o.name: o for o in SIMULATE_OPTIONS}


@functools.cache
def loaded_robot(arm: str, ee: str | None) -> tuple[MobileManipulator, ReferencePoint]:
    """Return the robot ``arm`` (end effector ``ee``) and its reference point, loaded once
    per process."""
    robot = load_robot(arm, ee=ee)
    return robot, reference_point(robot)


@functools.cache
def _own_base_robot(key: tuple) -> tuple[MobileManipulator, ReferencePoint]:
    from locoman.model.packages import parse_package_dirs, parse_xacro_args
    from locoman.model.robots import load_own_base_robot

    name, wheels, ee, radius, track, lock, package_dir, xacro_arg = key
    robot = load_own_base_robot(
        name, wheels, ee, list(lock or ()), parse_package_dirs(list(package_dir or ())),
        wheel_radius=radius, track=track, xacro_args=parse_xacro_args(list(xacro_arg or ())),
    )  # fmt: skip
    return robot, reference_point(robot)


def _key(options: Mapping[str, Any]) -> tuple:
    lists = (options.get(k) for k in ("wheels", "lock", "package_dir", "xacro_arg"))
    wheels, lock, package_dir, xacro_arg = (tuple(v) if v else None for v in lists)
    return (options["robot"], wheels, options.get("ee"), options.get("wheel_radius"),
            options.get("track"), lock, package_dir, xacro_arg)  # fmt: skip


def check_robot_keys(options: Mapping[str, Any]) -> None:
    """Refuse robot keys that would do nothing: any of them without ``robot``, or
    ``robot`` with an ``arm`` on the LABMATE (as ``simulate`` refuses ``--arm`` with
    ``--robot``)."""
    if options.get("robot") is None:
        given = [k for k in ROBOT_KEYS if options.get(k)]
        if given:
            raise ParameterError(
                f"{given[0]} is set but robot is not: it names a robot with its own base; set "
                "robot, or remove it",
                parameter=given[0],
            )
    elif options.get("arm", "planar2") != "planar2":
        raise ParameterError(
            "give either arm (mounted on the LABMATE) or robot, not both", parameter="robot"
        )


def run_robot(options: Mapping[str, Any]) -> tuple[MobileManipulator, ReferencePoint]:
    """Return the robot a run of ``options`` uses and its reference point: its robot with
    its own base, else its arm on the LABMATE (each loaded once per process)."""
    if options.get("robot") is None:
        return loaded_robot(options["arm"], options.get("ee"))
    return _own_base_robot(_key(options))


def with_robot_limits(options: Mapping[str, Any], robot: MobileManipulator) -> dict[str, Any]:
    """Return ``options`` with the wheel torque limit ``simulate`` takes from a robot's
    description (its wheels' effort) where the run does not set one."""
    options = dict(options)
    if options.get("robot") is not None and options.get("wheel_torque_limit") is None:
        options["wheel_torque_limit"] = robot.wheel_effort_limit or None
    return options
