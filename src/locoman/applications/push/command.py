"""The ``locoman push`` command: the paper's second application, a thin layer over the library."""

from __future__ import annotations

import argparse
from pathlib import Path

from locoman.applications.command import chosen_arm
from locoman.applications.options import (
    add_robot_options,
    add_run_options,
    load_robot_of,
    run_values,
)
from locoman.applications.push.choices import RUN_OPTIONS, SURFACES

_SHOWN = (
    "contact_time_fraction", "force_error_rms_n", "force_error_max_n", "min_manipulability_ratio",
    "mean_manipulability_ratio", "push_tracking_error_max_m", "min_joint_limit_margin_rad",
)  # fmt: skip


def settings_from_args(args: argparse.Namespace):
    """Return the :class:`~.scenario.PushSettings` the command line asks for (validated)."""
    from locoman.applications.push.sweep import settings_from_options

    return settings_from_options({
        **run_values(args, RUN_OPTIONS), "surface": args.surface, "arm": chosen_arm(args),
        "ee": args.ee, "controller": args.controller, "speed": args.speed,
        "duration": args.duration, "contact_force": args.contact_force,
        "fixed_base": args.fixed_base,
    })  # fmt: skip


def cmd_push(args: argparse.Namespace) -> int:
    from locoman.applications.push.report import push_flags, push_metrics, write_push_outputs
    from locoman.applications.push.scenario import build_push, run_push
    from locoman.outputs.flags import report_flags
    from locoman.outputs.output_checks import claim_outputs
    from locoman.outputs.physics_report import physics_metrics
    from locoman.sim.run_checks import check_record_size
    from locoman.terminal import Progress

    settings = settings_from_args(args)
    check_record_size(settings.duration, settings.scenario.loop.period, "--duration")
    out = Path(args.out)
    bag = _bag_path(args)
    with claim_outputs(out, [bag] if bag else [], force=args.force):
        parts = build_push(settings, robot=load_robot_of(args))
        result = run_push(parts, progress=Progress("push"))
        write_push_outputs(
            result, parts.robot, out, settings.force.contact_force, force=args.force,
            html=args.html,
        )  # fmt: skip
        if bag is not None:
            _write_bag(result, parts.robot, bag, args.force)
    values = push_metrics(result, settings.force.contact_force)
    values.update(physics_metrics(result))
    for key in _SHOWN:
        print(f"{key:32s} {values[key]:.4g}")
    html = ", animation.html" if args.html else ""
    print(f"results in {out}/ (metrics.json, timeseries.csv, figures{html})")
    return report_flags(push_flags(values, settings.force.contact_force))


def _bag_path(args: argparse.Namespace) -> Path | None:
    """Return the ``--bag`` path (refused unless it ends in .mcap), or None."""
    if not args.bag:
        return None
    from locoman.outputs.bag import check_bag_path

    return check_bag_path(args.bag)


def _write_bag(result, robot, bag: Path, force: bool) -> None:
    """Write the run's bag, the plate's force on the tool tip as the wrist wrench (world
    frame; a point contact: no torque about the tip)."""
    import numpy as np

    from locoman.outputs.bag import Wrench, write_bag

    wrench = Wrench(np.column_stack([result.contact_force, np.zeros((len(result.time), 3))]),
                    "world")  # fmt: skip
    write_bag(result, robot, bag, force=force, wrench=wrench)


def add_push_arguments(push: argparse.ArgumentParser) -> None:
    """Add the ``push`` command's options to its parser ``push``."""
    push.add_argument("--surface", choices=SURFACES, required=True, help="the plate's path")
    push.add_argument("--speed", type=float, default=0.1, help="the plate's speed [m/s]")
    push.add_argument(
        "--contact-force", type=float, default=10.0, help="normal force F* to hold [N]"
    )
    push.add_argument(
        "--controller", choices=("paper", "qp"), default="paper",
        help="paper: the paper's platform law + the arm's force law; qp: whole-body QP",
    )  # fmt: skip
    push.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    push.add_argument(
        "--fixed-base", action="store_true", help="bolt the platform down (the comparison)"
    )
    add_robot_options(push, "planar2")
    add_run_options(push, RUN_OPTIONS)
    push.add_argument("--out", required=True, help="output directory")
    push.add_argument("--force", action="store_true", help="replace an existing --out")
    push.add_argument("--no-html", dest="html", action="store_false", help="skip animation.html")
    push.add_argument("--bag", metavar="FILE.mcap",
                      help="also write the run as a ROS 2 bag (docs/ros.md)")  # fmt: skip
