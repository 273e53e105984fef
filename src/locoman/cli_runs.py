"""The run commands, ``reproduce`` and ``simulate``: check, lock, simulate, write, report.

Everything a run could be refused for is checked before the simulation
starts: the options (:mod:`locoman.cli_checks`), the settings, every output
path (checked while holding its lock, :mod:`locoman.outputs.locks`), the robot
and the path (reach and speed, :mod:`locoman.sim.feasibility`).  Results are
written all or nothing (:mod:`locoman.outputs.run_dir`); a run that completed
but is flagged (:mod:`locoman.outputs.flags`) exits with status 3.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from pathlib import Path

from locoman.terminal import EXIT_FLAGGED, EXIT_OK, Progress, say

SCENARIOS = ("line", "slant", "curve")


def _settings(args: argparse.Namespace):
    """Return the SimulationSettings the command line asks for (validated)."""
    from locoman.control.measurement import MeasurementFaults
    from locoman.control.smoothing import SmoothingSettings
    from locoman.sim.faults import PlatformFaults
    from locoman.sim.simulation import SimulationSettings

    return SimulationSettings(
        delay=args.delay,
        smoothing=SmoothingSettings(window=args.window, degree=args.degree),
        faults=MeasurementFaults(
            noise_std=args.noise, drop_probability=args.drop, seed=args.seed or 0
        ),
        platform_faults=PlatformFaults(
            wheel_torque_limit=args.wheel_torque_limit,
            stale_odometry=tuple(args.stale_odometry) if args.stale_odometry else None,
        ),
    )


def _qp_settings(args: argparse.Namespace):
    """Return the QpSettings the command line asks for (validated)."""
    from locoman.control.qp import QpSettings, TaskWeights
    from locoman.control.qp.solvers import check_solver
    from locoman.control.smoothing import SmoothingSettings
    from locoman.errors import ParameterError

    unsupported = [
        flag for flag, given in (
            ("--drop", args.drop), ("--noise", args.noise),
            ("--stale-odometry", args.stale_odometry), ("--hand-jump", args.hand_jump),
        ) if given
    ]  # fmt: skip
    if unsupported:
        raise ParameterError(
            f"{', '.join(unsupported)} work with --controller paper only; drop them or use "
            "the paper controller"
        )
    solver = args.solver or "daqp"
    check_solver(solver)
    weights = TaskWeights() if args.manipulability else TaskWeights(manipulability=0.0)
    return QpSettings(
        delay=args.delay,
        smoothing=SmoothingSettings(window=args.window, degree=args.degree),
        solver=solver,
        weights=weights,
        wheel_torque_limit=args.wheel_torque_limit,
    )


def _run_duration(trajectory: str, duration: float | None) -> float:
    """Return the run's length [s]: ``duration``, else the CSV path's own, else 20 s."""
    if duration is not None:
        return duration
    if trajectory in SCENARIOS:
        return 20.0
    from locoman.sim.paths import make_path

    return make_path(trajectory, (0.0, 0.0, 0.0)).duration


def _check_run(args: argparse.Namespace, trajectory: str, qp: bool):
    """Return the validated settings of a run once every option proved useful and feasible."""
    from locoman.cli_checks import check_run_options
    from locoman.outputs.figures import check_figure_settings

    settings = _qp_settings(args) if qp else _settings(args)
    duration = _run_duration(trajectory, getattr(args, "duration", None))
    check_run_options(args, duration, settings.period, qp)
    check_figure_settings(args.format, args.dpi)
    return settings


@contextlib.contextmanager
def _locked_outputs(args: argparse.Namespace, out: Path, htmls: list[Path], inputs: list[str]):
    """Hold the locks of every output path, checked under the lock, for the block."""
    from locoman.outputs.locks import OutputLock
    from locoman.outputs.output_checks import check_distinct, check_output_dir, check_output_file

    with contextlib.ExitStack() as stack:
        for target in (out, *htmls):
            stack.enter_context(OutputLock(target))
        check_output_dir(out, args.force, inputs)
        for html in htmls:
            check_output_file(html, args.force)
        check_distinct(out, htmls)
        yield


def _path(args: argparse.Namespace, robot, ref, trajectory: str, qp: bool, period: float):
    """Return the operator's path of a run, refused if the arm cannot follow it."""
    import numpy as np

    from locoman.model.reference import arm_configuration
    from locoman.model.workspace import workspace
    from locoman.sim.feasibility import check_jump, check_path
    from locoman.sim.paths import make_path

    frame = robot.ee_frame_id if qp else robot.guided_frame_id
    q = arm_configuration(robot, ref.arm_configuration)
    start = robot.frame_placement(q, frame).translation.copy()
    duration = getattr(args, "duration", None)
    path = make_path(trajectory, start, duration=duration or 20.0)
    space = workspace(robot, frame, q)
    check_path(path, space, duration or path.duration, period)
    if args.hand_jump:
        from locoman.sim.faults import HandJerk

        at, dx, dy = args.hand_jump
        check_jump(np.array([dx, dy, 0.0]), space)
        path = HandJerk(path, at, np.array([dx, dy, 0.0]))
    return path


def _simulate(args: argparse.Namespace, robot, trajectory: str, label: str, settings, qp: bool):
    """Return (result, flags) of one run: validated, simulated, its metrics checked."""
    from locoman.model.reference import reference_point
    from locoman.outputs.flags import run_flags
    from locoman.outputs.report import metrics

    ref = reference_point(robot)
    path = _path(args, robot, ref, trajectory, qp, settings.period)
    if qp:
        from locoman.sim.wholebody import simulate_qp as run
    else:
        from locoman.sim.simulation import simulate as run
    result = run(
        robot,
        path,
        duration=getattr(args, "duration", None),
        settings=settings,
        reference=ref,
        progress=Progress(label),
    )
    return result, run_flags(metrics(result))


def _write_html(args: argparse.Namespace, result, robot, html: Path | None) -> None:
    if html is not None:
        from locoman.outputs.visualize import write_html

        write_html(result, robot, html, meshes=args.html_meshes or "visual", force=args.force)


def _report(rows: dict, flags: dict[str, list[str]], where: str) -> int:
    """Print the summary table and the flags; return the exit status (3 if any flag)."""
    from locoman.outputs.report import summary_table

    print(summary_table(rows))
    print(f"results in {where}")
    sys.stdout.flush()
    for name, sentences in flags.items():
        for sentence in sentences:
            say(f"warning: {name}: {sentence}")
    if any(flags.values()):
        say("warning: the run is flagged (exit status 3); its results are written, and "
            "metrics.json lists the flags")  # fmt: skip
        return EXIT_FLAGGED
    return EXIT_OK


def _html_for(html: Path | None, name: str, several: bool) -> Path | None:
    if html is None or not several:
        return html
    return html.with_name(f"{html.stem}_{name}{html.suffix or '.html'}")


def reproduce(args: argparse.Namespace) -> int:
    """Run ``locoman reproduce``: all scenarios written as one unit; return the exit status."""
    from locoman.model.robot import load_robot
    from locoman.outputs.report import metrics
    from locoman.outputs.run_dir import write_scenarios

    names = SCENARIOS if args.scenario == "all" else (args.scenario,)
    out = Path(args.out)
    settings = _check_run(args, names[0], qp=False)
    html = Path(args.html) if args.html else None
    htmls = {name: _html_for(html, name, len(names) > 1) for name in names}
    with _locked_outputs(args, out, [h for h in htmls.values() if h], []):
        robot = load_robot("planar2")
        runs = {name: _simulate(args, robot, name, name, settings, False) for name in names}
        write_scenarios(
            {name: result for name, (result, _) in runs.items()},
            out,
            force=args.force,
            figure_format=args.format,
            dpi=args.dpi,
            extras={name: {"flags": flags} for name, (_, flags) in runs.items()},
        )
        for name, (result, _) in runs.items():
            _write_html(args, result, robot, htmls[name])
    rows = {name: metrics(result) for name, (result, _) in runs.items()}
    flags = {name: flags for name, (_, flags) in runs.items()}
    return _report(rows, flags, f"{out}/<scenario>/ (metrics.json, timeseries.csv, figures)")


def simulate(args: argparse.Namespace) -> int:
    """Run ``locoman simulate``; return the exit status (0, or 3 if the run is flagged)."""
    from locoman.model.robot import load_robot
    from locoman.outputs.report import metrics
    from locoman.outputs.run_dir import write_outputs

    csv = args.trajectory not in SCENARIOS
    name = Path(args.trajectory).name if csv else args.trajectory
    qp = args.controller == "qp"
    settings = _check_run(args, args.trajectory, qp)
    out, html = Path(args.out), Path(args.html) if args.html else None
    inputs = [p for p in ([args.trajectory] if csv else []) + [args.arm] if os.path.exists(p)]
    with _locked_outputs(args, out, [html] if html else [], inputs):
        robot = load_robot(args.arm, ee=args.ee)
        result, flags = _simulate(args, robot, args.trajectory, name, settings, qp)
        write_outputs(
            result,
            out,
            force=args.force,
            name="" if csv else name,
            figure_format=args.format,
            dpi=args.dpi,
            inputs=inputs,
            extra={"flags": flags},
        )
        _write_html(args, result, robot, html)
    return _report({name: metrics(result)}, {name: flags}, f"{args.out}/")
