"""The options the run commands share: the run options read from the option table
(:mod:`locoman.sim.option_table`), the outputs' and the robots' options."""

from __future__ import annotations

import argparse
import math

from locoman.applications.options import add_obstacle_option
from locoman.sim.option_table import BY_NAME, FAULTS, OPTIONS, PHYSICS, SCENARIO, Option


def number(kind: type, low: float, what: str):
    """Return an argparse type: a finite ``kind`` >= ``low`` (> 0 when ``low`` is 0.0)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if not math.isfinite(value) or value < low or (low == 0.0 and value == 0.0):
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
        return value

    return parse


POSITIVE = number(float, 0.0, "a finite number > 0")


COUNT = number(int, 1, "an integer >= 1")


_TYPES = {"duration": POSITIVE, "speed": POSITIVE}
"""Options the command line refuses itself when they are not positive (argparse's words)."""

_GROUPS = {
    PHYSICS: "operator and contact physics (docs/physics.md)",
    FAULTS: "faults (recorded in metrics.json)",
}


def _help(option: Option) -> str:
    default = option.default
    shown = "" if default is None or option.kind is bool else f" [default {default}]"
    return option.described() + shown


def add_table_options(parser: argparse.ArgumentParser, names) -> None:
    """Add the options ``names`` of :data:`locoman.sim.option_table.OPTIONS` as declared:
    choices and help derived from the kinds' registrations, every default None (unset:
    the table's default), so that what the user gave is known."""
    groups: dict[str, argparse._ArgumentGroup] = {}
    for option in (BY_NAME[name] for name in names):
        where = parser
        if option.group in _GROUPS:
            if option.group not in groups:
                groups[option.group] = parser.add_argument_group(_GROUPS[option.group])
            where = groups[option.group]
        if option.kind is bool:
            where.add_argument(option.flag, action="store_true", default=None, help=_help(option))
            continue
        where.add_argument(
            option.flag, type=_TYPES.get(option.name, option.kind), default=None,
            help=_help(option), choices=option.allowed(), nargs=option.nargs,
            metavar=option.metavar,
        )  # fmt: skip


def add_world_options(parser: argparse.ArgumentParser) -> None:
    add_obstacle_option(parser.add_argument_group("the world's obstacles (docs/obstacles.md)"))


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """Add every run option of the table but those naming the scenario, the obstacles and
    the outputs'."""
    add_world_options(parser)
    add_table_options(parser, [o.name for o in OPTIONS if o.group != SCENARIO])
    add_output_options(parser)


def add_output_options(parser: argparse.ArgumentParser) -> None:
    """Add the options of a run's outputs: the HTML animation, the figures, --force."""
    parser.add_argument(
        "--html", metavar="FILE",
        help="also write the run as one self-contained, offline-playable HTML animation",
    )  # fmt: skip
    parser.add_argument(
        "--html-meshes", choices=("visual", "collision"),
        help="meshes drawn in the HTML animation (default visual; collision: much smaller "
        "pages for example-robot-data arms)",
    )  # fmt: skip
    add_bag_option(parser)
    parser.add_argument("--format", default="png", help="figure format: png, svg or pdf")
    parser.add_argument("--dpi", type=int, default=150, help="figure resolution [dots/inch]")
    parser.add_argument(
        "--force", action="store_true", help="replace a previous locoman result (never other files)"
    )


def add_bag_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--bag", metavar="FILE.mcap",
        help="also write the run as a ROS 2 bag (MCAP) for RViz 2 and Foxglove (docs/ros.md)",
    )  # fmt: skip


ROBOT_HELP = "a robot with its own base: a name (tiago) or a URDF/xacro path (with --wheels)"


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--wheels", nargs=2, metavar=("RIGHT_JOINT", "LEFT_JOINT"),
        help="driving-wheel joints of --robot PATH",
    )  # fmt: skip
    parser.add_argument(
        "--wheel-radius", type=POSITIVE, metavar="R",
        help="wheel tread radius [m] where the geometry does not tell it",
    )  # fmt: skip
    parser.add_argument(
        "--track", type=POSITIVE, metavar="T",
        help="2b: distance between the wheel treads [m] where the geometry does not tell it",
    )  # fmt: skip
    parser.add_argument(
        "--xacro-arg", action="append", metavar="NAME:=VALUE",
        help="an argument of a xacro description (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--lock", nargs="+", default=[], metavar="JOINT",
        help="joints to lock at neutral (others off the arm chain are locked and printed)",
    )  # fmt: skip
    parser.add_argument(
        "--package-dir", action="append", metavar="NAME=DIR",
        help="folder of a package:// package (repeatable)",
    )  # fmt: skip
