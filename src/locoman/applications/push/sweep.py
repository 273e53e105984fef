"""Push runs in a sweep: the options a SPEC of ``application = "push"`` takes, its metrics.

The options are ``locoman push``'s (the run options it honours, as
:data:`locoman.sim.option_table.OPTIONS` declares them, and its own); one run builds the
same :class:`~locoman.applications.push.scenario.PushSettings` the command does.
"""

from __future__ import annotations

from typing import Any

from locoman.applications.push.choices import RUN_OPTIONS, SURFACES
from locoman.sim.option_table import BY_NAME, Option
from locoman.sweep.applications import SweepApplication

OPTIONS: tuple[Option, ...] = (
    Option("surface", str, "away", "the plate's path", choices=SURFACES),
    Option("arm", str, "planar2", "arm on the LABMATE: name or URDF path"),
    Option("ee", str, None, "end-effector frame"),
    Option("controller", str, "paper", "paper: the paper's law + the force law; qp: the QP",
           choices=("paper", "qp")),
    Option("speed", float, 0.1, "the plate's speed [m/s]"),
    Option("duration", float, 10.0, "simulated time [s]"),
    Option("contact_force", float, 10.0, "normal force F* to hold [N]"),
    Option("fixed_base", bool, False, "bolt the platform down (the comparison)"),
    *(BY_NAME[name] for name in RUN_OPTIONS),
)  # fmt: skip
METRICS = (
    "contact_time_fraction", "force_error_rms_n", "force_error_max_n",
    "min_manipulability_ratio", "mean_manipulability_ratio", "push_tracking_error_max_m",
    "min_joint_limit_margin_rad", "max_wheel_torque_nm", "max_wheel_rate_radps",
)  # fmt: skip


def settings_from_options(options: dict[str, Any]):
    """Return the :class:`~.scenario.PushSettings` of a push run's ``options`` (validated)."""
    from locoman.applications.push.force_controller import ForceSettings
    from locoman.applications.push.scenario import PushSettings
    from locoman.sim.scenario_options import scenario_from_options

    run = {name: options[name] for name in RUN_OPTIONS if options.get(name) is not None}
    values = {
        **run, "arm": options["arm"], "ee": options.get("ee"), "plant": "mujoco",
        "controller": options["controller"], "speed": options["speed"],
        "duration": options["duration"], "platform_held": options["fixed_base"],
    }  # fmt: skip
    return PushSettings(
        surface=options["surface"],
        force=ForceSettings(contact_force=options["contact_force"]),
        scenario=scenario_from_options(values),
    )


def run_push_options(options: dict[str, Any]) -> dict[str, Any]:
    """Return the metrics of the push run ``options`` describe."""
    from locoman.applications.push.report import push_metrics
    from locoman.applications.push.scenario import build_push, run_push
    from locoman.outputs.physics_report import physics_metrics

    settings = settings_from_options(options)
    result = run_push(build_push(settings))
    values = push_metrics(result, settings.force.contact_force)
    values.update(physics_metrics(result))
    return values


def check_push_options(options: dict[str, Any]) -> None:
    """Refuse ``options`` a push run cannot take, before any work."""
    settings_from_options(options)


PUSH_SWEEP = SweepApplication("push", OPTIONS, METRICS, run_push_options, check_push_options)
"""The push application as a sweep runs it."""
