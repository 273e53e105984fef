"""Carrying runs in a sweep: the options a SPEC of ``application = "carry"`` takes, its metrics.

The options are ``locoman carry``'s (the run options it honours, as
:data:`locoman.sim.option_table.OPTIONS` declares them, and its own); one run builds the
same :class:`~locoman.applications.carry.scenario.CarryScenario` the command does.
"""

from __future__ import annotations

from typing import Any

from locoman.applications.carry.choices import (
    CARRY_PATHS,
    CONTROLLERS,
    OBJECTS,
    RUN_OPTIONS,
    SLAVE_PLATFORMS,
)
from locoman.sim.option_table import BY_NAME, Option
from locoman.sweep.applications import SweepApplication

OPTIONS: tuple[Option, ...] = (
    Option("path", str, "line", "the master's path", choices=CARRY_PATHS),
    Option("slave", str, "paper", "the slave's platform", choices=SLAVE_PLATFORMS),
    Option("object", str, "bar", "object shape", choices=OBJECTS),
    Option("mass", float, 10.0, "object mass [kg]"),
    Option("length", float, 1.5, "object length [m]"),
    Option("arm", str, "puma", "the master's arm"),
    Option("slave_arm", str, "puma", "the slave's arm"),
    Option("ee", str, None, "both arms' end-effector frame"),
    Option("speed", float, 0.1, "path speed [m/s]"),
    Option("duration", float, 20.0, "simulated time [s]"),
    Option("delay", int, 5, "measurement delay [samples]"),
    Option("controller", str, "paper", "the platforms' controller", choices=CONTROLLERS),
    *(BY_NAME[name] for name in RUN_OPTIONS if name != "arm_damping"),
    Option("arm_damping", float, 2.0, "arm joint damping of both robots [N m s/rad]"),
)  # fmt: skip
METRICS = (
    "internal_force_max_n", "internal_force_rms_n", "object_pose_error_max_m",
    "slave_min_manipulability_ratio", "master_min_manipulability_ratio",
    "slave_max_tracking_error_m", "grasp_force_max_n", "dropped", "min_robot_distance_m",
    "collision_count", "mujoco_robot_contact_steps",
)  # fmt: skip


def scenario_from_options(options: dict[str, Any]):
    """Return the :class:`~.scenario.CarryScenario` of a carrying run's ``options``."""
    from locoman.applications.carry.scenario import CarryScenario, with_carry_barrier
    from locoman.applications.carry.world import CarriedObject
    from locoman.sim import scenario_options

    run = {name: options[name] for name in RUN_OPTIONS if options.get(name) is not None}
    run.setdefault("arm_damping", 2.0)
    values = {
        **run, "arm": options["arm"], "ee": options.get("ee"), "trajectory": options["path"],
        "speed": options["speed"], "duration": options["duration"], "delay": options["delay"],
        "plant": "mujoco", "operator": "pull", "controller": options.get("controller", "paper"),
        "obstacles": tuple(options.get("obstacles", ())),
    }  # fmt: skip
    return CarryScenario(
        scenario=with_carry_barrier(scenario_options.scenario_from_options(values)),
        slave_arm=options["slave_arm"], slave_ee=options.get("ee"), slave=options["slave"],
        obj=CarriedObject(shape=options["object"], mass=options["mass"],
                          length=options["length"]),
    )  # fmt: skip


def run_carry_options(options: dict[str, Any]) -> dict[str, Any]:
    """Return the metrics of the carrying run ``options`` describe (``dropped`` as 0/1)."""
    from locoman.applications.carry.clearance import clearance_metrics, clearance_series
    from locoman.applications.carry.metrics import carry_metrics
    from locoman.applications.carry.run import run_carry
    from locoman.applications.carry.scenario import build_carry

    scenario = scenario_from_options(options)
    parts = build_carry(scenario)
    result = run_carry(parts)
    values = carry_metrics(result, scenario.obj.weight, scenario.grip.limit)
    base = scenario.scenario
    distances = clearance_series(parts.robots, result, base.obstacles)
    values.update(clearance_metrics(distances, base.controller.qp.collision.margin,
                                    base.loop.period))  # fmt: skip
    values.update(parts.world.contacts.metrics())
    values["dropped"] = float(values["dropped"])
    return values


def check_carry_options(options: dict[str, Any]) -> None:
    """Refuse ``options`` a carrying run cannot take, before any work."""
    scenario_from_options(options)


CARRY_SWEEP = SweepApplication("carry", OPTIONS, METRICS, run_carry_options, check_carry_options)
"""The carrying application as a sweep runs it."""
