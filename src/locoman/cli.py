"""Command-line interface: a thin layer over the library.

Every command's work is a library call; errors a user can cause are
:class:`~locoman.errors.LocomanError`, printed as one line with exit status 2.
Exit statuses and signals: :mod:`locoman.terminal`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import os
import sys

from locoman import cli_runs
from locoman.cli_push import add_push_parser
from locoman.errors import LocomanError, OutputExistsError
from locoman.signals import signals_held
from locoman.sim.option_table import BY_NAME, WEIGHT_OPTIONS
from locoman.terminal import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    Interrupted,
    say,
    signals_as_interrupts,
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every other bad input
        command = " ".join(self.prog.split()[1:])
        hint = f"locoman {command} -h" if command else "locoman -h"
        self.exit(2, f"locoman: error: {message} (see '{hint}')\n")


def _number(kind: type, low: float, what: str):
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


_POSITIVE = _number(float, 0.0, "a finite number > 0")
_COUNT = _number(int, 1, "an integer >= 1")


def _cmd_info(args: argparse.Namespace) -> int:
    from locoman.model.arms import ARMS
    from locoman.model.parameters import LABMATE

    p = LABMATE
    print("platform: labmate (assumed parameters; the paper gives none)")
    print(
        f"  b = {p.half_track} m, r = {p.wheel_radius} m, d = {p.com_offset} m, "
        f"c = r/2b = {p.c:.4f}"
    )
    print(
        f"  m_c = {p.chassis_mass} kg, m_w = {p.wheel_mass} kg, I_c = "
        f"{p.chassis_yaw_inertia:.4f} kg m^2 (about P_c), I_w = {p.wheel_spin_inertia:.3e}, "
        f"I_m = {p.wheel_diameter_inertia:.3e} kg m^2"
    )
    print(f"  flange (x_b^c, y_b^c) = {p.flange_xy} m on the top face at {p.body_top_height} m")
    print("arms:")
    if args.details:
        from locoman.model.reference import reference_point
        from locoman.model.robot import load_robot

        for name in ARMS:
            robot = load_robot(name)
            ref = reference_point(robot)
            print(
                f"  {name:8s} {robot.n_arm} joints, w_max = {ref.manipulability:.4g}, "
                f"P_r = ({ref.position_platform[0]:.3f}, {ref.position_platform[1]:.3f}) m"
                f" -- {ARMS[name].summary}"
            )
    else:
        for name, spec in ARMS.items():
            print(f"  {name:8s} {spec.summary}")
        print("  (locoman info --details loads each arm and prints w_max and P_r)")
    _print_robots(args.details)
    return 0


def _print_robots(details: bool) -> None:
    """Print the robots with their own base (``--robot NAME``), loaded with ``details``."""
    from locoman.model.robots import ROBOTS, load_named_robot

    print("robots with their own base (--robot NAME):")
    for name, spec in ROBOTS.items():
        print(f"  {name:8s} {spec.summary}")
        if details:
            from locoman.model.reference import reference_point

            robot = load_named_robot(name)
            ref = reference_point(robot)
            track = 2 * robot.constraints.half_track
            print(
                f"           r = {robot.wheel_radius:.4g} m, 2b = {track:.4g} m, "
                f"{robot.n_arm} arm joints, w_max = {ref.manipulability:.4g}, P_r = "
                f"({ref.position_platform[0]:.3f}, {ref.position_platform[1]:.3f}) m"
            )


def _cmd_check_urdf(args: argparse.Namespace) -> int:
    from locoman.errors import ModelError
    from locoman.model.packages import parse_package_dirs
    from locoman.model.robot_urdf import load_robot_urdf
    from locoman.outputs.analysis import check_robot

    dirs = parse_package_dirs(args.package_dir)
    robot = load_robot_urdf(
        args.path, tuple(args.wheels), args.ee, args.lock, dirs, args.wheel_radius
    )
    report = check_robot(robot)
    for line in report.lines():
        print(line)
    problems = report.problems()
    if problems:
        raise ModelError("; ".join(problems))
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from locoman.bench import run_benchmarks

    results = run_benchmarks(repeats=args.repeats)
    if args.json:
        print(json.dumps(results, sort_keys=True))
    else:
        for key, value in results.items():
            print(f"{key:32s} {value:.6g}" if isinstance(value, float) else f"{key:32s} {value}")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from locoman.sweep import expand, load_spec, open_client, prepare_dir, run_sweep
    from locoman.sweep.engine import pending_runs
    from locoman.sweep.progress import ProgressBar

    runs = expand(load_spec(args.spec))
    out = Path(args.out)
    prepare_dir(out, runs, args.force)
    bar = ProgressBar()
    if not pending_runs(runs, out):
        status = run_sweep(runs, out, progress=bar)
    else:
        with open_client(args.workers, args.scheduler) as client:
            status = run_sweep(runs, out, client, size=args.batch_size, progress=bar)
    print(f"{status.total} runs ({status.resumed} already done, {status.failed} failed) "
          f"in {out}/runs.parquet")  # fmt: skip
    return 0


def _cmd_sweep_plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from locoman.sim.option_table import check_option
    from locoman.sweep.plot import plot_sweep
    from locoman.sweep.table import read_table

    where = {}
    for item in args.where:
        key, _, text = item.partition("=")
        where[key] = check_option(key, json.loads(text) if _is_json(text) else text)
    name = f"{args.metric}_{args.x}" + (f"_{args.y}" if args.y else "")
    out = Path(args.output or Path(args.dir) / f"{name}.{args.format}")
    path = plot_sweep(read_table(Path(args.dir)), out, args.metric, args.x, args.y, where,
                      args.reduce, args.dpi)  # fmt: skip
    print(f"figure in {path}")
    return 0


def _is_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True


def _add_table_options(parser: argparse.ArgumentParser, names: tuple[str, ...]) -> None:
    """Add the options ``names`` of :data:`locoman.sim.options.OPTIONS` as they are declared."""

    for option in (BY_NAME[name] for name in names):
        parser.add_argument(
            option.flag, type=option.kind, default=option.default, help=option.help,
            choices=option.choices, nargs=option.nargs, metavar=option.metavar,
        )  # fmt: skip


def _add_physics_options(parser: argparse.ArgumentParser) -> None:
    physics = parser.add_argument_group("operator and contact physics (docs/physics.md)")
    physics.add_argument(
        "--operator", choices=("path", "pull"), default="path",
        help="path: the hand is a target; pull: it drags the arm's end point through a "
        "spring-damper, the arm compensating gravity only (full and mujoco plants)",
    )  # fmt: skip
    physics.add_argument(
        "--operator-stiffness", type=float, default=500.0, help="the pull's stiffness [N/m]"
    )
    physics.add_argument(
        "--operator-damping", type=float, default=20.0, help="the pull's damping [N s/m]"
    )
    physics.add_argument(
        "--arm-damping", type=float, default=0.0, help="arm joint damping [N m s/rad]"
    )
    physics.add_argument(
        "--friction", type=float, default=1.0, help="wheel-floor friction mu (mujoco plant)"
    )
    physics.add_argument(
        "--physics-step", type=float, default=0.001,
        help="MuJoCo's time step [s]; must divide the control period",
    )  # fmt: skip
    physics.add_argument(
        "--platform-held", action="store_true",
        help="fix the platform where it starts: a fixed-base arm (mujoco plant)",
    )  # fmt: skip
    parser.add_argument(
        "--mass-scale", type=float, default=1.0,
        help="scale the platform body's mass and inertia in the plant only (a model error)",
    )  # fmt: skip


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--delay", type=int, default=5, help="measurement delay [samples]")
    parser.add_argument(
        "--omega-n", type=float, default=2.0,
        help="natural frequency of the outer loop for P_r [rad/s]",
    )  # fmt: skip
    parser.add_argument(
        "--zeta", type=float, default=1.2, help="damping ratio of the outer loop for P_r"
    )
    parser.add_argument(
        "--odometry", choices=("ideal", "encoders"), default="ideal",
        help="the controller's pose: the ideal pose sensor, or dead reckoning from the wheels",
    )  # fmt: skip
    parser.add_argument(
        "--plant", choices=("reduced", "full", "mujoco"),
        help="reduced: platform dynamics + passive arm (paper); full: platform + arm; "
        "mujoco: platform + arm in MuJoCo, wheels and casters on a floor (default: reduced "
        "for the paper controller with --operator path, full otherwise)",
    )  # fmt: skip
    _add_physics_options(parser)
    parser.add_argument("--window", type=int, default=20, help="smoothing window [samples]")
    parser.add_argument("--degree", type=int, default=2, help="smoothing polynomial degree")
    parser.add_argument(
        "--noise",
        type=float,
        default=0.0,
        help="std of the measurement noise on the joints [rad] and odometry [m, rad]",
    )
    faults = parser.add_argument_group("faults (recorded in metrics.json)")
    faults.add_argument("--drop", type=float, default=0.0, help="probability of losing a sample")
    faults.add_argument("--seed", type=int, help="seed of the noise and drops (default 0)")
    faults.add_argument("--wheel-torque-limit", type=float, help="saturate wheel torques [N m]")
    faults.add_argument(
        "--stale-odometry",
        type=float,
        nargs=2,
        metavar=("START", "DURATION"),
        help="freeze the odometry the controller receives [s]",
    )
    faults.add_argument(
        "--hand-jump",
        type=float,
        nargs=3,
        metavar=("TIME", "DX", "DY"),
        help="the operator's hand jumps by (DX, DY) [m] at TIME [s]",
    )
    parser.add_argument(
        "--html", metavar="FILE",
        help="also write the run as one self-contained, offline-playable HTML animation",
    )  # fmt: skip
    parser.add_argument(
        "--html-meshes", choices=("visual", "collision"),
        help="meshes drawn in the HTML animation (default visual; collision: much smaller "
        "pages for example-robot-data arms)",
    )  # fmt: skip
    parser.add_argument("--format", default="png", help="figure format: png, svg or pdf")
    parser.add_argument("--dpi", type=int, default=150, help="figure resolution [dots/inch]")
    parser.add_argument(
        "--force", action="store_true", help="replace a previous locoman result (never other files)"
    )


_ROBOT_HELP = "a robot with its own base: a name (tiago) or a URDF/xacro path (with --wheels)"


def _add_robot_options(parser: argparse.ArgumentParser, wheels: bool = True) -> None:
    if wheels:
        parser.add_argument(
            "--wheels", nargs=2, metavar=("RIGHT_JOINT", "LEFT_JOINT"),
            help="driving-wheel joints of --robot PATH",
        )  # fmt: skip
    parser.add_argument(
        "--lock", nargs="+", default=[], metavar="JOINT",
        help="joints to lock at neutral (others off the arm chain are locked and printed)",
    )  # fmt: skip
    parser.add_argument(
        "--package-dir", action="append", metavar="NAME=DIR",
        help="folder of a package:// package (repeatable)",
    )  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``locoman`` command."""
    parser = _Parser(prog="locoman", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    info = sub.add_parser("info", help="the available platform and arms with their key numbers")
    info.add_argument("--details", action="store_true", help="load each arm: w_max and P_r")
    info.set_defaults(func=_cmd_info)

    check = sub.add_parser("check-urdf", help="consistency report of a mobile-manipulator URDF")
    check.add_argument("path", help="URDF file whose root link is the platform")
    check.add_argument("--wheels", nargs=2, metavar=("RIGHT_JOINT", "LEFT_JOINT"), required=True)
    check.add_argument("--ee", help="end-effector frame (default: printed rule)")
    check.add_argument("--wheel-radius", type=_POSITIVE, help="wheel radius [m] if no geometry")
    _add_robot_options(check, wheels=False)
    check.set_defaults(func=_cmd_check_urdf)

    rep = sub.add_parser("reproduce", help="run the paper's section 5 simulations")
    rep.add_argument("--out", default="out/reproduce", help="output directory")
    rep.add_argument("--scenario", choices=(*cli_runs.SCENARIOS, "all"), default="all")
    rep.add_argument("--robot", help=_ROBOT_HELP)
    rep.add_argument("--ee", help="end-effector frame of --robot (default: printed rule)")
    _add_robot_options(rep)
    _add_run_options(rep)
    rep.set_defaults(func=cli_runs.reproduce)

    sim = sub.add_parser("simulate", help="one scenario with any arm")
    sim.add_argument("--arm", help="arm on the LABMATE: name or URDF path (default planar2)")
    sim.add_argument("--robot", help=_ROBOT_HELP)
    sim.add_argument("--ee", help="end-effector frame (required with an arm URDF path)")
    _add_robot_options(sim)
    sim.add_argument("--trajectory", default="line", help="line, slant, curve or PATH.csv")
    sim.add_argument("--duration", type=_POSITIVE, help="simulated time [s] (default 20)")
    sim.add_argument("--out", default="out/simulate", help="output directory")
    sim.add_argument(
        "--controller", choices=("paper", "qp"), default="paper",
        help="paper: the decoupled law with the passive arm; qp: the whole-body QP",
    )  # fmt: skip
    sim.add_argument("--solver", help="QP solver of the qp controller (default daqp)")
    sim.add_argument(
        "--no-manipulability", dest="manipulability", action="store_false",
        help="switch the QP's manipulability task off",
    )  # fmt: skip
    _add_run_options(sim)
    _add_table_options(sim, ("speed", *WEIGHT_OPTIONS))
    sim.set_defaults(func=cli_runs.simulate)

    add_push_parser(sub)

    sweep = sub.add_parser("sweep", help="many runs from a TOML SPEC, on a Dask cluster")
    sweep.add_argument("spec", help="TOML file: [base], [grid], [random], [repeats]")
    sweep.add_argument("--out", required=True, help="output directory (resumed if a sweep's)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    sweep.add_argument("--batch-size", type=int, help="runs per task (default: ~4 per worker)")
    sweep.add_argument("--force", action="store_true", help="replace another sweep's results")
    sweep.set_defaults(func=_cmd_sweep)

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
    splot.set_defaults(func=_cmd_sweep_plot)

    bench = sub.add_parser("bench", help="time the control step and a whole scenario")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--repeats", type=_COUNT, default=2000, help="timed control steps")
    bench.set_defaults(func=_cmd_bench)

    from locoman.cli_carry import add_carry_parser

    add_carry_parser(sub)
    return parser


_OPTIONS = (
    ("ee=FRAME", "--ee FRAME"),
    ("wheel_radius=R", "--wheel-radius R"),
    ("force=True", "--force"),
    ("another out_dir", "another --out"),
    ("package_dirs['", "--package-dir "),
    ("'] = DIR", "=DIR"),
    ("lock=", "--lock "),
    ("load_robot_urdf(PATH, wheels=(RIGHT, LEFT))", "--robot PATH --wheels RIGHT LEFT"),
)
"""How the library's parameter names read as this command's options."""


def _message(exc: LocomanError) -> str:
    """Return what the CLI says of ``exc``, in the words of its options."""
    message = " ".join(str(exc).split())
    for library, option in _OPTIONS:
        message = message.replace(library, option)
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
    with signals_as_interrupts():
        try:
            args = build_parser().parse_args(argv)
            _start_up(args)
            status = args.func(args)
            sys.stdout.flush()
            return status
        except LocomanError as exc:
            say(f"error: {_message(exc)}")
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
