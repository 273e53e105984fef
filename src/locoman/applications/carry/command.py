"""The ``locoman carry`` command: two robots carry one object (a thin layer over the library)."""

from __future__ import annotations

import argparse
from pathlib import Path

from locoman.applications.carry.choices import (
    CARRY_PATHS,
    CONTROLLERS,
    OBJECTS,
    RUN_OPTIONS,
    SLAVE_PLATFORMS,
)
from locoman.applications.command import chosen_arm
from locoman.applications.options import (
    add_obstacle_option,
    add_robot_options,
    add_run_options,
    load_robot_of,
    run_values,
)
from locoman.errors import ParameterError
from locoman.outputs.flags import report_flags

_KEYS = (
    "internal_force_max_n", "internal_force_rms_n", "object_pose_error_max_m",
    "slave_min_manipulability_ratio", "master_min_manipulability_ratio",
    "slave_max_tracking_error_m", "grasp_force_max_n", "dropped", "min_robot_distance_m",
    "min_obstacle_distance_m", "collision_count", "mujoco_robot_contact_steps",
    "mujoco_obstacle_contact_steps",
)  # fmt: skip


def _arms(text: str) -> tuple[str, ...]:
    return tuple(name.strip() for name in text.split(",") if name.strip())


def add_carry_arguments(carry: argparse.ArgumentParser) -> None:
    """Add the ``carry`` command's options to its parser ``carry``."""
    carry.add_argument("--path", choices=CARRY_PATHS, default="line", help="the master's path")
    carry.add_argument("--object", choices=OBJECTS, default="bar", help="object shape")
    carry.add_argument("--mass", type=float, default=10.0, help="object mass [kg]")
    carry.add_argument("--length", type=float, default=1.5, help="object length [m]")
    carry.add_argument(
        "--arms", type=_arms, help="MASTER,SLAVE arms, when they differ (default: --arm twice)"
    )
    add_robot_options(carry, "puma")
    add_run_options(carry, RUN_OPTIONS)
    add_obstacle_option(carry)
    carry.add_argument(
        "--controller", choices=CONTROLLERS, default="paper",
        help="the platforms' controller: the paper's law or the QP that avoids the partner "
        "robot and the obstacles",
    )  # fmt: skip
    carry.add_argument(
        "--slave", choices=SLAVE_PLATFORMS, default="paper",
        help="the slave's platform: held, fixed_velocity or the paper's law",
    )  # fmt: skip
    carry.add_argument("--speed", type=float, default=0.1, help="path speed [m/s]")
    carry.add_argument("--duration", type=float, default=20.0, help="simulated time [s]")
    carry.add_argument("--delay", type=int, default=5, help="measurement delay [samples]")
    carry.add_argument("--out", default="out/carry", help="output directory")
    carry.add_argument("--force", action="store_true", help="replace an existing --out")
    carry.add_argument("--no-html", dest="html", action="store_false", help="skip carry.html")
    carry.add_argument("--bag", metavar="FILE.mcap",
                       help="also write the run as a ROS 2 bag (docs/ros.md)")  # fmt: skip


def cmd_carry(args: argparse.Namespace) -> int:
    """Run one carrying scenario and write its outputs; return the exit status."""
    from locoman.applications.carry.report import write_carry_outputs
    from locoman.applications.carry.run import run_carry
    from locoman.applications.carry.scenario import build_carry
    from locoman.applications.carry.sweep import scenario_from_options
    from locoman.outputs.output_checks import claim_outputs
    from locoman.sim.run_checks import check_record_size

    if args.arms and args.arm:
        raise ParameterError("give either --arm (both robots') or --arms (each one's), not both")
    arm = chosen_arm(args, "--arms" if args.arms else None)
    arms = args.arms or (arm, arm)
    if len(arms) != 2:
        raise ParameterError(
            f"--arms needs two arms, the master's and the slave's, got {','.join(arms)!r}; "
            "e.g. --arms puma,puma"
        )
    scenario = scenario_from_options({
        **run_values(args, RUN_OPTIONS), "path": args.path, "slave": args.slave,
        "object": args.object, "mass": args.mass, "length": args.length, "arm": arms[0],
        "slave_arm": arms[1], "ee": args.ee, "speed": args.speed, "duration": args.duration,
        "delay": args.delay, "controller": args.controller, "obstacles": tuple(args.obstacle),
    })  # fmt: skip
    check_record_size(scenario.duration, scenario.scenario.loop.period, "--duration")
    robots = None
    if args.robot is not None:  # the same robot twice: two models, never shared
        robots = (load_robot_of(args), load_robot_of(args))
    out = Path(args.out)
    bag = None
    if args.bag:
        from locoman.outputs.bag import check_bag_path

        bag = check_bag_path(args.bag)
    with claim_outputs(out, [bag] if bag else [], force=args.force):
        parts = build_carry(scenario, robots)
        result = run_carry(parts)
        values = write_carry_outputs(parts, result, out, force=args.force, html=args.html)
        if bag is not None:
            from locoman.applications.carry.bag import carry_bag_bytes
            from locoman.outputs.bag import write_bag_bytes

            write_bag_bytes(carry_bag_bytes(parts, result), bag, args.force)
    for key in _KEYS:
        value = values[key]
        print(f"{key:34s} {value:.4g}" if isinstance(value, float) else f"{key:34s} {value}")
    html = ", carry.html" if args.html else ""
    print(f"results in {out}/ (metrics.json, timeseries.csv, carry_*.png{html})")
    return report_flags(values["flags"])
