"""The run commands, ``reproduce`` and ``simulate``: lock, build, simulate, write, report.

Every output path is locked and checked first
(:func:`locoman.outputs.output_checks.claim_outputs`); everything else a run could be
refused for (the options and the kinds that take them, the faults, the memory, the robot,
the path's reach and speed) is checked by the library's ``build()`` before the simulation
starts.  Results are written all or nothing (:mod:`locoman.outputs.run_dir`); a run that
completed but is flagged (:mod:`locoman.outputs.flags`) exits with status 3.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from locoman.terminal import EXIT_FLAGGED, EXIT_OK, Progress, say

SCENARIOS = ("line", "slant", "curve")


def load_robot_of(args: argparse.Namespace, name: str):
    """Return the robot with its own base named ``name`` (a named robot or a path) with the
    command line's --wheels, --ee, --lock, --package-dir, --wheel-radius, --track and
    --xacro-arg."""
    from locoman.model.packages import parse_package_dirs, parse_xacro_args
    from locoman.model.robots import load_own_base_robot

    return load_own_base_robot(
        name, args.wheels, args.ee, args.lock, parse_package_dirs(args.package_dir),
        wheel_radius=args.wheel_radius, track=args.track,
        xacro_args=parse_xacro_args(args.xacro_arg),
    )  # fmt: skip


_OWN_BASE_OPTIONS = ("wheels", "lock", "wheel_radius", "track", "xacro_arg")
"""The options that only a robot with its own base (``--robot``) reads."""


def _check_robot_options(args: argparse.Namespace) -> None:
    """Refuse options that would do nothing: ``--arm`` with ``--robot``, or an option of
    ``--robot`` without it.

    :raises ParameterError: the first such option, named, with the fix.
    """
    from locoman.errors import ParameterError

    if getattr(args, "robot", None) is not None:
        if getattr(args, "arm", None) is not None:
            raise ParameterError("give either --arm (mounted on the LABMATE) or --robot, not both")
        return
    given = [k for k in _OWN_BASE_OPTIONS if getattr(args, k, None) not in (None, [], ())]
    if given:
        raise ParameterError(
            f"--{given[0].replace('_', '-')} is set but --robot is not: it applies to a robot "
            "with its own base (--robot NAME or FILE); give --robot, or remove it"
        )


def _load_robot(args: argparse.Namespace, arm: str):
    """Return the robot the command line names (own base with --robot, else ``arm``); print
    what loading noticed."""
    from locoman.model.packages import parse_package_dirs
    from locoman.model.robot import load_robot

    name = getattr(args, "robot", None)
    if name is None:
        dirs = parse_package_dirs(getattr(args, "package_dir", None))
        robot = load_robot(arm, ee=getattr(args, "ee", None), package_dirs=dirs)
    else:
        robot = load_robot_of(args, name)
    if name is not None and args.wheel_torque_limit is None and robot.wheel_effort_limit:
        args.wheel_torque_limit = robot.wheel_effort_limit
        print(f"note: wheel torques saturate at the description's effort limit "
              f"{args.wheel_torque_limit:g} N m (--wheel-torque-limit to change)")  # fmt: skip
    for note in robot.notes:
        print(note)
    return robot


def scenario_from_args(args: argparse.Namespace, arm: str, trajectory: str):
    """Return the :class:`~locoman.sim.scenario.Scenario` the command line asks for (validated).

    Options the command line leaves unset (None) take the defaults of
    :data:`locoman.sim.option_table.OPTIONS`, as a sweep SPEC's do; every option given
    must be taken by the run's kinds.
    """
    from locoman.sim.option_table import BY_NAME, check_options
    from locoman.sim.scenario_options import scenario_from_options

    given = {k: v for k, v in vars(args).items() if k in BY_NAME and v is not None}
    given.update(arm=arm, trajectory=trajectory)
    values = check_options(given)
    values["obstacles"] = tuple(getattr(args, "obstacle", None) or ())  # not a table option
    return scenario_from_options(values, given=given)


def _check_outputs_options(args: argparse.Namespace) -> None:
    from locoman.errors import ParameterError
    from locoman.outputs.figures import check_figure_settings

    if args.html_meshes is not None and args.html is None:
        raise ParameterError("--html-meshes chooses the meshes of --html; add --html FILE")
    check_figure_settings(args.format, args.dpi)


def _simulate(scenario, robot, label: str):
    """Return (result, flags) of one run: built (every check), simulated, its metrics checked."""
    from locoman.outputs.flags import run_flags
    from locoman.outputs.report import metrics
    from locoman.sim.scenario import build, run

    result = run(build(scenario, robot=robot), progress=Progress(label))
    return result, run_flags(metrics(result))


def _html_pages(args: argparse.Namespace, results: dict, robot, htmls: dict) -> dict:
    """Return {HTML path: page} of the runs that have one: rendered before anything is
    written, so that the pages and the result directory are written together."""
    if not any(htmls.values()):
        return {}
    from locoman.outputs.output_checks import HTML_MARKER
    from locoman.outputs.visualize import animation_html

    meshes = args.html_meshes or "visual"
    return {htmls[name]: HTML_MARKER + animation_html(result, robot, meshes=meshes).encode()
            for name, result in results.items() if htmls[name]}  # fmt: skip


def _page_writer(args: argparse.Namespace, pages: dict):
    """Return what writes ``pages`` once the result is complete, before it is put in place."""
    from locoman.outputs.run_dir import write_files

    return (lambda: write_files(pages, args.force)) if pages else None


def _write_bag(args: argparse.Namespace, result, robot, bag: Path | None, scenario) -> None:
    if bag is not None:
        from locoman.outputs.bag import write_bag

        write_bag(result, robot, bag, force=args.force, obstacles=scenario.obstacles)


def _bag_path(args: argparse.Namespace) -> Path | None:
    """Return the ``--bag`` path, refused before any work unless it ends in .mcap."""
    if not getattr(args, "bag", None):
        return None
    from locoman.outputs.bag import check_bag_path

    return check_bag_path(args.bag)


def _physical(scenario) -> bool:
    """Return whether the run's physics is worth its own table: contact, a pulling
    operator or dead-reckoned odometry."""
    from locoman.sim import kinds

    return (
        kinds.plant_kind(scenario.plant.kind).contact
        or kinds.operator_kind(scenario.plant.operator).pulls
        or scenario.estimator.odometry == "encoders"
    )


def _report(scenario, rows: dict, flags: dict[str, list[str]], where: str) -> int:
    """Print the summary tables and the flags; return the exit status (3 if any flag)."""
    from locoman.outputs.physics_report import PHYSICS_TABLE
    from locoman.outputs.report import summary_table

    print(summary_table(rows))
    if _physical(scenario):
        print(summary_table(rows, PHYSICS_TABLE))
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


def _per_scenario(html: Path | None, name: str, several: bool) -> Path | None:
    if html is None or not several:
        return html
    return html.with_name(f"{html.stem}_{name}{html.suffix or '.html'}")


def reproduce(args: argparse.Namespace) -> int:
    """Run ``locoman reproduce``: all scenarios written as one unit; return the exit status."""
    from locoman.outputs.output_checks import claim_outputs
    from locoman.outputs.report import metrics
    from locoman.outputs.run_dir import write_scenarios

    names = SCENARIOS if args.scenario == "all" else (args.scenario,)
    out = Path(args.out)
    _check_robot_options(args)
    _check_outputs_options(args)
    html = Path(args.html) if args.html else None
    htmls = {name: _per_scenario(html, name, len(names) > 1) for name in names}
    bag = _bag_path(args)
    bags = {name: _per_scenario(bag, name, len(names) > 1) for name in names}
    files = [f for f in (*htmls.values(), *bags.values()) if f]
    inputs = [p for p in [args.robot] if p and os.path.exists(p)]
    with claim_outputs(out, files, args.force, inputs):
        robot = _load_robot(args, "planar2")  # it may set the wheels' torque limit
        scenarios = {name: scenario_from_args(args, "planar2", name) for name in names}
        runs = {name: _simulate(scenarios[name], robot, name) for name in names}
        results = {name: result for name, (result, _) in runs.items()}
        pages = _html_pages(args, results, robot, htmls)
        write_scenarios(
            results,
            out,
            force=args.force,
            figure_format=args.format,
            dpi=args.dpi,
            extras={name: {"flags": flags} for name, (_, flags) in runs.items()},
            before_commit=_page_writer(args, pages),
        )
        for name, result in results.items():
            _write_bag(args, result, robot, bags[name], scenarios[name])
    rows = {name: metrics(result) for name, (result, _) in runs.items()}
    flags = {name: flags for name, (_, flags) in runs.items()}
    where = f"{out}/<scenario>/ (metrics.json, timeseries.csv, figures)"
    return _report(scenarios[names[0]], rows, flags, where)


def simulate(args: argparse.Namespace) -> int:
    """Run ``locoman simulate``; return the exit status (0, or 3 if the run is flagged)."""
    from locoman.outputs.output_checks import claim_outputs
    from locoman.outputs.report import metrics
    from locoman.outputs.run_dir import write_outputs
    from locoman.sim.paths import path_file

    csv = args.trajectory is not None and args.trajectory not in SCENARIOS
    trajectory = args.trajectory or SCENARIOS[0]
    name = Path(path_file(trajectory)).name if csv else trajectory
    _check_robot_options(args)
    arm = args.arm or "planar2"
    _check_outputs_options(args)
    out, html = Path(args.out), Path(args.html) if args.html else None
    bag = _bag_path(args)
    candidates = ([path_file(trajectory)] if csv else []) + [arm, args.robot]
    inputs = [p for p in candidates if p and os.path.exists(p)]
    with claim_outputs(out, [f for f in (html, bag) if f], args.force, inputs):
        robot = _load_robot(args, arm)  # it may set the wheels' torque limit
        scenario = scenario_from_args(args, arm, trajectory)
        result, flags = _simulate(scenario, robot, name)
        pages = _html_pages(args, {name: result}, robot, {name: html})
        write_outputs(
            result,
            out,
            force=args.force,
            name="" if csv else name,
            figure_format=args.format,
            dpi=args.dpi,
            inputs=inputs,
            extra={"flags": flags},
            before_commit=_page_writer(args, pages),
        )
        _write_bag(args, result, robot, bag, scenario)
    return _report(scenario, {name: metrics(result)}, {name: flags}, f"{args.out}/")
