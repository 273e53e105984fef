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
    return 0


def _cmd_check_urdf(args: argparse.Namespace) -> int:
    from locoman.model.robot import load_robot_urdf
    from locoman.outputs.analysis import check_robot

    robot = load_robot_urdf(args.path, tuple(args.wheels), args.ee, args.wheel_radius)
    for line in check_robot(robot).lines():
        print(line)
    return 0


def scenario_from_args(args: argparse.Namespace, arm: str, trajectory: str):
    """Return the :class:`~locoman.sim.scenario.Scenario` the command line asks for (validated)."""
    from locoman.control.measurement import MeasurementFaults
    from locoman.control.platform_law import Gains
    from locoman.control.qp import QpSettings, TaskWeights
    from locoman.control.settings import ControllerSettings, EstimatorSettings
    from locoman.control.smoothing import SmoothingSettings
    from locoman.sim.faults import PlatformFaults
    from locoman.sim.mujoco_model import ContactSettings
    from locoman.sim.operator_spring import OperatorSpring
    from locoman.sim.scenario import FaultSettings, PlantSettings, Scenario

    kind = getattr(args, "controller", "paper")
    qp = QpSettings(
        solver=getattr(args, "solver", "daqp"),
        weights=TaskWeights() if getattr(args, "manipulability", True) else TaskWeights(
            manipulability=0.0
        ),
        wheel_torque_limit=args.wheel_torque_limit if kind == "qp" else None,
    )  # fmt: skip
    return Scenario(
        arm=arm,
        ee=getattr(args, "ee", None),
        trajectory=trajectory,
        duration=getattr(args, "duration", None),
        estimator=EstimatorSettings(
            delay=args.delay,
            smoothing=SmoothingSettings(window=args.window, degree=args.degree),
            odometry=args.odometry,
        ),
        controller=ControllerSettings(kind=kind, gains=Gains(args.omega_n, args.zeta), qp=qp),
        plant=PlantSettings(
            kind=args.plant or ("full" if kind == "qp" or args.operator == "pull" else "reduced"),
            mass_scale=args.mass_scale,
            operator=args.operator,
            spring=OperatorSpring(args.operator_stiffness, args.operator_damping),
            arm_damping=args.arm_damping,
            contact=ContactSettings(friction=args.friction, timestep=args.physics_step),
            platform_held=args.platform_held,
        ),
        faults=FaultSettings(
            link=MeasurementFaults(
                noise_std=args.noise, drop_probability=args.drop, seed=args.seed
            ),
            platform=PlatformFaults(
                wheel_torque_limit=args.wheel_torque_limit if kind == "paper" else None,
                stale_odometry=tuple(args.stale_odometry) if args.stale_odometry else None,
            ),
            hand_jump=tuple(args.hand_jump) if args.hand_jump else None,
        ),
    )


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

    scenario = scenario_from_args(args, arm, trajectory)
    if scenario.controller.kind == "qp":
        from locoman.control.qp.solvers import check_solver

        check_solver(scenario.controller.qp.solver)
    check_figure_settings(args.format, args.dpi)
    check_output_dir(out, args.force)
    parts = build(scenario)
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
    row = _run(args, args.arm, args.trajectory, Path(args.out), name, html)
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
    faults.add_argument("--seed", type=int, default=0, help="seed of the noise and drops")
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
        "--html-meshes", choices=("visual", "collision"), default="visual",
        help="meshes drawn in the HTML animation (collision: much smaller pages for "
        "example-robot-data arms)",
    )  # fmt: skip
    parser.add_argument("--format", default="png", help="figure format: png, svg or pdf")
    parser.add_argument("--dpi", type=int, default=150, help="figure resolution [dots/inch]")
    parser.add_argument("--force", action="store_true", help="replace existing results")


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
    check.add_argument("--ee", help="end-effector frame (default: the last frame)")
    check.add_argument("--wheel-radius", type=float, help="wheel radius [m] if no cylinder")
    check.set_defaults(func=_cmd_check_urdf)

    rep = sub.add_parser("reproduce", help="run the paper's section 5 simulations")
    rep.add_argument("--out", default="out/reproduce", help="output directory")
    rep.add_argument("--scenario", choices=(*SCENARIOS, "all"), default="all")
    _add_run_options(rep)
    rep.set_defaults(func=_cmd_reproduce)

    sim = sub.add_parser("simulate", help="one scenario with any arm")
    sim.add_argument("--arm", default="planar2", help="arm name or URDF path")
    sim.add_argument("--ee", help="end-effector frame (required with a URDF path)")
    sim.add_argument("--trajectory", default="line", help="line, slant, curve or PATH.csv")
    sim.add_argument("--duration", type=float, help="simulated time [s] (default 20)")
    sim.add_argument("--out", default="out/simulate", help="output directory")
    sim.add_argument(
        "--controller", choices=("paper", "qp"), default="paper",
        help="paper: the decoupled law with the passive arm; qp: the whole-body QP",
    )  # fmt: skip
    sim.add_argument("--solver", default="daqp", help="QP solver (qp controller)")
    sim.add_argument(
        "--no-manipulability", dest="manipulability", action="store_false",
        help="switch the QP's manipulability task off",
    )  # fmt: skip
    _add_run_options(sim)
    sim.set_defaults(func=_cmd_simulate)

    bench = sub.add_parser("bench", help="time the control step and a whole scenario")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--repeats", type=int, default=2000, help="timed control steps")
    bench.set_defaults(func=_cmd_bench)

    from locoman.cli_carry import add_carry_parser

    add_carry_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``locoman`` command; return its exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except LocomanError as exc:
        message = " ".join(str(exc).split())
        print(f"locoman: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("locoman: interrupted", file=sys.stderr)
        return 130


def console_main() -> None:
    """Entry point of the console script."""
    sys.exit(main())


if __name__ == "__main__":
    console_main()
