"""Command-line interface: a thin layer over the library.

Every command's work is a library call; errors a user can cause are
:class:`~locoman.errors.LocomanError`, printed as one line with exit status 2.
Exit statuses and signals: :mod:`locoman.terminal`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import sys

from locoman.cli import commands, runs, sweeps
from locoman.cli.arguments import (
    COUNT,
    POSITIVE,
    ROBOT_HELP,
    add_robot_options,
    add_run_options,
    add_table_options,
)
from locoman.cli.live import add_live_parser
from locoman.errors import (
    LocomanError,
    OutputExistsError,
    UnstableSimulationError,
    UnsupportedOptionError,
)
from locoman.interrupts import signals_held
from locoman.sim import kinds
from locoman.sim.option_table import BY_NAME, OPTIONS, SCENARIO
from locoman.terminal import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_UNSTABLE,
    Interrupted,
    say,
    signals_as_interrupts,
)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        # no abbreviations: "--arm" must not silently mean another command's "--arms"
        super().__init__(*args, allow_abbrev=False, **kwargs)

    def error(self, message: str) -> None:  # one line, exit 2, like every other bad input
        command = " ".join(self.prog.split()[1:])
        hint = f"locoman {command} -h" if command else "locoman -h"
        self.exit(2, f"locoman: error: {message} (see '{hint}')\n")


def _add_sweep_parsers(sub) -> None:
    """Add ``sweep`` and ``sweep-plot`` to the subcommands ``sub``."""
    sweep = sub.add_parser("sweep", help="many runs from a TOML SPEC, on a Dask cluster")
    sweep.add_argument("spec", help="TOML file: [base], [grid], [random], [repeats]")
    sweep.add_argument("--out", required=True, help="output directory (resumed if a sweep's)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--workers", type=COUNT, help="local worker processes (default: cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    sweep.add_argument(
        "--timeout",
        type=POSITIVE,
        default=15.0,
        help="seconds to wait for --scheduler to answer and for its first worker",
    )
    sweep.add_argument("--batch-size", type=COUNT, help="runs per task (default: ~4 per worker)")
    sweep.add_argument(
        "--force",
        action="store_true",
        help="replace another sweep's results (never a folder without its marker)",
    )
    sweep.add_argument(
        "--max-runs",
        type=COUNT,
        default=10_000,
        help="refuse a SPEC of more runs than this (default 10000)",
    )
    sweep.add_argument("--yes", action="store_true", help="run any number of runs")
    sweep.set_defaults(func=sweeps.sweep)

    splot = sub.add_parser("sweep-plot", help="a metric of a sweep over one or two axes")
    splot.add_argument("dir", help="the sweep's output directory")
    splot.add_argument("--x", required=True, help="option on the x axis")
    splot.add_argument("--y", help="option on the y axis (heatmap); none: a line plot")
    splot.add_argument("--metric", required=True, help="metric column, e.g. max_tracking_error_m")
    splot.add_argument("--reduce", choices=("max", "min", "mean"), default="max",
                       help="how runs at the same axis values combine")  # fmt: skip
    splot.add_argument("--where", action="append", default=[], metavar="KEY=VALUE",
                       help="keep only runs with this option value (repeatable)")  # fmt: skip
    splot.add_argument("--output", metavar="FILE", help="figure file (default: in DIR)")
    splot.add_argument("--format", default="png", help="png, svg or pdf (without --output)")
    splot.add_argument("--dpi", type=int, default=150, help="figure resolution [dots/inch]")
    splot.set_defaults(func=sweeps.sweep_plot)


def add_simulation_options(parser: argparse.ArgumentParser) -> None:
    """Add the options that say what runs: robot, arm, controller, plant, physics, faults
    (the option table's, but the path and the duration, which the caller adds or sets)."""
    parser.add_argument("--robot", help=ROBOT_HELP)
    add_robot_options(parser)
    scenario = [o.name for o in OPTIONS if o.group == SCENARIO]
    add_table_options(parser, [n for n in scenario if n not in ("trajectory", "duration")])
    add_run_options(parser)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``locoman`` command."""
    parser = _Parser(prog="locoman", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    info = sub.add_parser("info", help="the available platform and arms with their key numbers")
    info.add_argument("--details", action="store_true", help="load each arm: w_max and P_r")
    info.set_defaults(func=commands.info)

    check = sub.add_parser("check-urdf", help="consistency report of a mobile-manipulator URDF")
    check.add_argument("path", help=ROBOT_HELP)
    check.add_argument("--ee", help="end-effector frame (default: printed rule)")
    add_robot_options(check)
    check.set_defaults(func=commands.check_urdf)

    rep = sub.add_parser("reproduce", help="run the paper's section 5 simulations")
    rep.add_argument("--out", default="out/reproduce", help="output directory")
    rep.add_argument("--scenario", choices=(*runs.SCENARIOS, "all"), default="all")
    rep.add_argument("--robot", help=ROBOT_HELP)
    rep.add_argument("--ee", help="end-effector frame of --robot (default: printed rule)")
    add_robot_options(rep)
    add_run_options(rep)
    rep.set_defaults(func=runs.reproduce)

    sim = sub.add_parser("simulate", help="one scenario with any arm")
    sim.add_argument("--out", default="out/simulate", help="output directory")
    add_table_options(sim, ("trajectory", "duration"))
    add_simulation_options(sim)
    sim.set_defaults(func=runs.simulate)

    add_live_parser(sub, add_simulation_options)

    for app in kinds.kinds(kinds.APPLICATION):
        command = sub.add_parser(app.name, help=app.help)
        app.add_arguments(command)
        command.set_defaults(func=app.command)

    _add_sweep_parsers(sub)

    bench = sub.add_parser("bench", help="time the control step and a whole scenario")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--repeats", type=COUNT, default=2000, help="timed control steps")
    bench.add_argument(
        "--profile", nargs="?", const="qp", choices=("qp", "paper", "mujoco"),
        help="print where a whole 20 s scenario's time goes, part by part (default qp)",
    )  # fmt: skip
    bench.set_defaults(func=commands.bench)
    return parser


_OPTIONS = (
    ("ee=FRAME", "--ee FRAME"),
    ("wheel_radius=R", "--wheel-radius R"),
    ("track=T", "--track T"),
    ("controller=qp", "--controller qp"),
    ("xacro_args={'NAME': 'VALUE'}", "--xacro-arg NAME:=VALUE"),
    ("force=True", "--force"),
    ("another out_dir", "another --out"),
    ("package_dirs['", "--package-dir "),
    ("'] = DIR", "=DIR"),
    ("lock=", "--lock "),
    ("load_robot_urdf(PATH, wheels=(RIGHT, LEFT))", "--robot PATH --wheels RIGHT LEFT"),
    ("wheels=(RIGHT, LEFT)", "--wheels RIGHT LEFT"),
    ("arm=PATH", "--arm PATH"),
    ("as out_dir", "as --out"),
    ("for out_dir", "for --out"),
    ("sweep's out_dir", "sweep's --out"),
)
"""How the library's parameter names read as this command's options."""

_SPEC_KEYS = (
    ("wheels=(RIGHT, LEFT)", 'wheels = ["RIGHT", "LEFT"]'),
    ("wheel_radius=R", "wheel_radius = R"),
    ("track=T", "track = T"),
    ("xacro_args={'NAME': 'VALUE'}", 'xacro_arg = ["NAME:=VALUE"]'),
    ("ee=FRAME", "ee = FRAME"),
    ("arm=PATH", "arm = PATH"),
)
"""How the library's parameter names read as a sweep SPEC's keys (a robot's, in a run)."""


_FLAGGED = ("simulate", "reproduce")
"""The commands whose run options are flags (a sweep SPEC's keys keep their names)."""


def _flag(match: re.Match) -> str:
    name = match.group(1)
    return BY_NAME[name].flag if name in BY_NAME else match.group(0)


def _unsupported(exc: UnsupportedOptionError) -> str:
    flag = BY_NAME[exc.parameter].flag if exc.parameter in BY_NAME else exc.parameter
    if exc.part == kinds.APPLICATION:
        return f"{flag} is not supported by locoman {exc.kind}"
    parts = BY_NAME[exc.parameter].parts if exc.parameter in BY_NAME else (exc.part,)
    takers = [f"--{p} {' or '.join(kinds.accepting(p, exc.parameter))}"
              for p in parts if kinds.accepting(p, exc.parameter)]  # fmt: skip
    instead = f" (use it with {' or '.join(takers)})" if takers else ""
    return f"{flag} is not supported by --{exc.part} {exc.kind}{instead}"


def _message(exc: LocomanError, command: str | None = None) -> str:
    """Return what the CLI says of ``exc``, in the words of ``command``'s options."""
    message = " ".join(str(exc).split())
    flagged = command in _FLAGGED
    if flagged and isinstance(exc, UnsupportedOptionError) and exc.part is not None:
        return _unsupported(exc)
    # the library names run options in backquotes; a SPEC's keys keep their names
    message = re.sub(r"`(\w+)`", _flag if flagged else (lambda m: m.group(1)), message)
    if command == "sweep":
        message = re.sub(r"package_dirs\['([^']*)'\] = DIR", r'package_dir = ["\1=DIR"]', message)
    for library, option in (*(_SPEC_KEYS if command == "sweep" else ()), *_OPTIONS):
        message = message.replace(library, option)
    if command in _FLAGGED and exc.parameter in BY_NAME:
        name = exc.parameter
        message = re.sub(rf"(?<![\w-]){name}(?!\w)", BY_NAME[name].flag, message)
    if isinstance(exc, OutputExistsError):
        return f"{message}; pass --force to replace it, or choose another path"
    return message


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush cannot fail again."""
    with contextlib.suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


_RUN_MODULES = (
    "locoman.sim.scenario",
    "locoman.model.workspace",
    "locoman.outputs.run_dir",
)
_MODULES = {
    "info": ("locoman.model.arms",),
    "check-urdf": ("locoman.model.robot", "locoman.outputs.analysis"),
    "reproduce": _RUN_MODULES,
    "simulate": _RUN_MODULES,
    "live": (*_RUN_MODULES, "locoman.outputs.live.session"),
    "bench": ("locoman.bench",),
    "sweep": ("locoman.sweep",),
    "sweep-plot": ("locoman.sweep.plot",),
}
"""What each command imports: numpy, scipy, pinocchio, matplotlib and the modules on them."""


def _start_up(args: argparse.Namespace) -> None:
    """Import what the command needs with Ctrl-C held back until the imports are done.

    A KeyboardInterrupt raised inside an extension module's initialisation (numpy's)
    crashed the interpreter; held back, it is acted on right after.
    """
    extra = ("locoman.outputs.visualize",) if getattr(args, "html", None) else ()
    with signals_held():
        for name in (*_MODULES.get(args.command, _RUN_MODULES), *extra):
            importlib.import_module(name)


def main(argv: list[str] | None = None) -> int:
    """Run the ``locoman`` command; return its exit status (see :mod:`locoman.terminal`)."""
    args = None
    with signals_as_interrupts():
        try:
            args = build_parser().parse_args(argv)
            _start_up(args)
            status = args.func(args)
            sys.stdout.flush()
            return status
        except UnstableSimulationError as exc:
            say(f"error: {_message(exc)}")
            return EXIT_UNSTABLE
        except LocomanError as exc:
            say(f"error: {_message(exc, getattr(args, 'command', None))}")
            return EXIT_BAD_INPUT
        except BrokenPipeError:
            _quiet_stdout()
            say("error: standard output was closed before everything was printed")
            return EXIT_BROKEN_PIPE
        except Interrupted as exc:
            say(f"interrupted ({exc}); nothing half-written is left")
            return exc.exit_status
        except KeyboardInterrupt:
            say("interrupted; nothing half-written is left")
            return 130


def console_main() -> None:
    """Entry point of the console script."""
    sys.exit(main())


if __name__ == "__main__":
    console_main()
