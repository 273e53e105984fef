"""The command-line options every application takes: the robot's and the run's (as declared).

The robot options are ``simulate``'s (``--arm``, ``--robot``, ``--ee``, ``--wheels``,
``--lock``, ``--package-dir``); the run options an application accepts are named from
:data:`locoman.sim.option_table.OPTIONS`, so they parse, default and refuse as there.
Building a parser imports no numerical library.
"""

from __future__ import annotations

import argparse
from typing import Any

from locoman.sim.option_table import BY_NAME

ROBOT_OPTIONS = ("arm", "robot", "ee", "wheels", "lock", "package_dir")


def add_robot_options(parser: argparse.ArgumentParser, arm: str) -> None:
    """Add the robot options to ``parser``; ``arm`` is the application's default arm
    (:func:`chosen_arm` gives it when ``--arm`` is not set)."""
    parser.add_argument("--arm", help=f"arm on the LABMATE: name or URDF path "
                        f"(default {arm})")  # fmt: skip
    parser.set_defaults(default_arm=arm)
    parser.add_argument(
        "--robot", help="a robot with its own base: a name (tiago) or a URDF/xacro path "
        "(with --wheels)",
    )  # fmt: skip
    parser.add_argument("--ee", help="end-effector frame (required with an arm URDF path)")
    parser.add_argument(
        "--wheels", nargs=2, metavar=("RIGHT_JOINT", "LEFT_JOINT"),
        help="driving-wheel joints of --robot PATH",
    )  # fmt: skip
    parser.add_argument(
        "--lock", nargs="+", default=[], metavar="JOINT", help="joints to lock at neutral"
    )
    parser.add_argument(
        "--package-dir", action="append", metavar="NAME=DIR",
        help="folder of a package:// package (repeatable)",
    )  # fmt: skip


def add_run_options(parser: argparse.ArgumentParser, names: tuple[str, ...]) -> None:
    """Add the run options ``names`` as :data:`~locoman.sim.option_table.OPTIONS` declares
    them (unset: None, so the application's own defaults hold)."""
    group = parser.add_argument_group("run options (as simulate's)")
    for option in (BY_NAME[name] for name in names):
        if option.kind is bool:
            group.add_argument(option.flag, action="store_true", default=None, help=option.help)
            continue
        group.add_argument(
            option.flag, type=option.kind, default=None, help=option.help,
            choices=option.choices, nargs=option.nargs, metavar=option.metavar,
        )  # fmt: skip


def run_values(args: argparse.Namespace, names: tuple[str, ...]) -> dict[str, Any]:
    """Return the run options of ``names`` the command line set."""
    return {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}


def load_robot_of(args: argparse.Namespace):
    """Return the robot the robot options name (see
    :func:`~locoman.model.robot_choice.load_chosen_robot`)."""
    from locoman.model.packages import parse_package_dirs
    from locoman.model.robot_choice import load_chosen_robot

    return load_chosen_robot(
        args.arm or args.default_arm, args.robot, args.ee, args.wheels, args.lock,
        parse_package_dirs(args.package_dir),
    )  # fmt: skip


def _obstacle(text: str):
    from locoman.errors import ParameterError
    from locoman.model.obstacles import parse_obstacle

    try:
        return parse_obstacle(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_obstacle_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--obstacle`` (repeatable, as ``simulate``'s) to ``parser``."""
    parser.add_argument(
        "--obstacle", action="append", type=_obstacle, default=[], metavar="SHAPE:NUMBERS",
        help="an obstacle, repeatable: box:X,Y,Z,SX,SY,SZ[,YAW_DEG], cylinder:X,Y,Z,R,H, "
        "sphere:X,Y,Z,R or wall:X1,Y1,X2,Y2,H[,T] [m]; append @VX,VY [m/s] to move it",
    )  # fmt: skip
