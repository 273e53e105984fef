"""Command-line interface: a thin layer over the library.

Every command's work is a library call; errors a user can cause are
:class:`~locoman.errors.LocomanError`, printed as one line with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from locoman.errors import LocomanError

SCENARIOS = ("line", "slant", "curve")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every other bad input
        command = " ".join(self.prog.split()[1:])
        hint = f"locoman {command} -h" if command else "locoman -h"
        self.exit(2, f"locoman: error: {message} (see '{hint}')\n")


class Progress:
    """A one-line progress bar on stderr (silent when stderr is not a terminal, but at 100 %)."""

    def __init__(self, label: str, width: int = 30) -> None:
        self.label, self.width, self.shown = label, width, -1

    def __call__(self, fraction: float) -> None:
        percent = int(100 * fraction)
        if percent == self.shown or (not sys.stderr.isatty() and percent < 100):
            return
        self.shown = percent
        filled = int(self.width * fraction)
        bar = "#" * filled + "-" * (self.width - filled)
        end = "\n" if percent >= 100 else ""
        sys.stderr.write(f"\r{self.label:>8} [{bar}] {percent:3d}%{end}")
        sys.stderr.flush()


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


def _load_robot(args: argparse.Namespace, arm: str):
    """Return the robot the command line names (own base with --robot, else ``arm``); print
    what loading noticed."""
    from locoman.errors import ParameterError
    from locoman.model.arms import is_description_path
    from locoman.model.packages import parse_package_dirs
    from locoman.model.robot import load_robot

    dirs = parse_package_dirs(getattr(args, "package_dir", None))
    name = getattr(args, "robot", None)
    if name is None:
        robot = load_robot(arm, ee=getattr(args, "ee", None), package_dirs=dirs)
    elif not is_description_path(name):
        from locoman.model.robots import load_named_robot

        robot = load_named_robot(name, args.ee, args.lock, dirs)
    elif args.wheels is None:
        raise ParameterError(f"--robot {name} needs its driving wheels: --wheels RIGHT LEFT")
    else:
        from locoman.model.robot_urdf import load_robot_urdf

        robot = load_robot_urdf(name, tuple(args.wheels), args.ee, args.lock, dirs)
    if name is not None and args.wheel_torque_limit is None and robot.wheel_effort_limit:
        args.wheel_torque_limit = robot.wheel_effort_limit
        print(f"note: wheel torques saturate at the description's effort limit "
              f"{args.wheel_torque_limit:g} N m (--wheel-torque-limit to change)")  # fmt: skip
    for note in robot.notes:
        print(note)
    return robot


def scenario_from_args(args: argparse.Namespace, arm: str, trajectory: str):
    """Return the :class:`~locoman.sim.scenario.Scenario` the command line asks for (validated)."""
    from locoman.sim.options import BY_NAME, scenario_from_options

    values = {k: v for k, v in vars(args).items() if k in BY_NAME}
    return scenario_from_options({**values, "arm": arm, "trajectory": trajectory})


def _check_html(path: str | None, force: bool) -> Path | None:
    from locoman.errors import OutputError

    if path is None:
        return None
    html = Path(path)
    if html.exists() and not force:
        raise OutputError(f"'{html}' already exists; pass --force to replace it or choose another")
    if html.exists() and html.is_dir():
        raise OutputError(f"'{html}' is a directory; give a file name for --html")
    return html


def _run(
    args: argparse.Namespace, arm, trajectory: str, out: Path, label: str, html: Path | None
) -> dict:
    """Validate everything, simulate, write the outputs; return the run's metrics."""
    from locoman.outputs.figures import check_figure_settings
    from locoman.outputs.report import check_output_dir, metrics, write_outputs
    from locoman.sim.scenario import build, run

    robot = _load_robot(args, arm)  # first: it may set the wheels' torque limit
    scenario = scenario_from_args(args, arm, trajectory)
    if scenario.controller.kind == "qp":
        from locoman.control.qp.solvers import check_solver

        check_solver(scenario.controller.qp.solver)
    check_figure_settings(args.format, args.dpi)
    check_output_dir(out, args.force)
    parts = build(scenario, robot=robot)
    result = run(parts, progress=Progress(label))
    write_outputs(
        result,
        out,
        force=args.force,
        name=label if label in SCENARIOS else "",
        figure_format=args.format,
        dpi=args.dpi,
    )
    if html is not None:
        from locoman.outputs.visualize import write_html

        write_html(result, parts.robot, html, meshes=args.html_meshes)
    return metrics(result)


def _html_for(html: Path | None, name: str, several: bool) -> Path | None:
    if html is None or not several:
        return html
    return html.with_name(f"{html.stem}_{name}{html.suffix or '.html'}")


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from locoman.outputs.report import check_output_dir, summary_table

    names = SCENARIOS if args.scenario == "all" else (args.scenario,)
    out = Path(args.out)
    scenario_from_args(args, "planar2", names[0])
    html = _check_html(args.html, args.force)
    several = len(names) > 1
    for name in names:
        check_output_dir(out / name, args.force)
        _check_html(str(_html_for(html, name, several)) if html else None, args.force)
    rows = {
        name: _run(args, "planar2", name, out / name, name, _html_for(html, name, several))
        for name in names
    }
    print(summary_table(rows))
    print(f"results in {out}/<scenario>/ (metrics.json, timeseries.csv, figures)")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from locoman.outputs.report import summary_table

    name = Path(args.trajectory).stem if args.trajectory not in SCENARIOS else args.trajectory
    html = _check_html(args.html, args.force)
    if args.robot is not None and args.arm is not None:
        from locoman.errors import ParameterError

        raise ParameterError("give either --arm (mounted on the LABMATE) or --robot, not both")
    row = _run(args, args.arm or "planar2", args.trajectory, Path(args.out), name, html)
    print(summary_table({name: row}))
    print(f"results in {args.out}/")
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
    from locoman.sim.options import check_option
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


def _add_options(parser: argparse.ArgumentParser, group: str, skip: tuple = ()) -> None:
    from locoman.sim.options import FAULTS, OPTIONS

    faults = None
    chosen = (o for o in OPTIONS if o.group in (group, FAULTS) or group == "all")
    for option in (o for o in chosen if o.name not in skip):
        if option.group == FAULTS and faults is None:
            faults = parser.add_argument_group("faults (recorded in metrics.json)")
        target = faults if option.group == FAULTS else parser
        if option.kind is bool:
            target.add_argument(option.flag, action="store_true", help=option.help)
            continue
        target.add_argument(
            option.flag, type=option.kind, default=option.default, help=option.help,
            choices=option.choices, nargs=option.nargs, metavar=option.metavar,
        )  # fmt: skip


def _add_output_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--html", metavar="FILE",
        help="also write the run as one self-contained, offline-playable HTML animation",
    )  # fmt: skip
    parser.add_argument(
        "--html-meshes", choices=("visual", "collision"), default="visual",
        help="meshes drawn in the HTML animation (collision: much smaller pages for "
        "example-robot-data arms)",
    )  # fmt: skip
    parser.add_argument("--format", default="png", help="figure format: png, svg or pdf")
    parser.add_argument("--dpi", type=int, default=150, help="figure resolution [dots/inch]")
    parser.add_argument("--force", action="store_true", help="replace existing results")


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
    check.add_argument("--wheel-radius", type=float, help="wheel radius [m] if no geometry")
    _add_robot_options(check, wheels=False)
    check.set_defaults(func=_cmd_check_urdf)

    rep = sub.add_parser("reproduce", help="run the paper's section 5 simulations")
    rep.add_argument("--out", default="out/reproduce", help="output directory")
    rep.add_argument("--scenario", choices=(*SCENARIOS, "all"), default="all")
    rep.add_argument("--robot", help=_ROBOT_HELP)
    rep.add_argument("--ee", help="end-effector frame of --robot (default: printed rule)")
    _add_robot_options(rep)
    _add_options(rep, "run")
    _add_output_options(rep)
    rep.set_defaults(func=_cmd_reproduce)

    sim = sub.add_parser("simulate", help="one scenario with any arm")
    sim.add_argument("--arm", help="arm on the LABMATE: name or URDF path (default planar2)")
    sim.add_argument("--robot", help=_ROBOT_HELP)
    sim.add_argument("--ee", help="end-effector frame (required with an arm URDF path)")
    _add_robot_options(sim)
    sim.add_argument("--out", default="out/simulate", help="output directory")
    _add_options(sim, "all", skip=("arm", "ee"))  # with --robot, above
    _add_output_options(sim)
    sim.set_defaults(func=_cmd_simulate)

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
    bench.add_argument("--repeats", type=int, default=2000, help="timed control steps")
    bench.set_defaults(func=_cmd_bench)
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


def error_line(exc: LocomanError) -> str:
    """Return the one line the CLI prints for ``exc``, in the words of its options."""
    message = " ".join(str(exc).split())
    for library, option in _OPTIONS:
        message = message.replace(library, option)
    return f"locoman: error: {message}"


def main(argv: list[str] | None = None) -> int:
    """Run the ``locoman`` command; return its exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except LocomanError as exc:
        print(error_line(exc), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("locoman: interrupted", file=sys.stderr)
        return 130


def console_main() -> None:
    """Entry point of the console script."""
    sys.exit(main())


if __name__ == "__main__":
    console_main()
