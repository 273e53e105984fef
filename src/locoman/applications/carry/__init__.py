"""The paper's third application: two robots carry one object, master and slave
(``locoman carry``)."""

from locoman.sim.kinds import ApplicationKind

from .choices import RUN_OPTIONS
from .command import add_carry_arguments, cmd_carry


def _run_options(options):
    """Return the metrics of the run ``options`` describe (a sweep's row)."""
    from .sweep import run_carry_options

    return run_carry_options(options)


APPLICATION = ApplicationKind(
    name="carry",
    help="two robots carry one object, master and slave",
    add_arguments=add_carry_arguments,
    command=cmd_carry,
    options=("arm", "ee", "speed", "duration", "delay", "controller", *RUN_OPTIONS),
    run_options=_run_options,
    sweep="locoman.applications.carry.sweep:CARRY_SWEEP",
    settings="locoman.applications.carry.scenario:CarryScenario",
)
"""The registration of ``carry`` (entry point ``locoman.applications``)."""
