"""The paper's second application: a force-controlled arm pushes a moving plate and the
platform follows (``locoman push``)."""

from locoman.sim.kinds import ApplicationKind

from .choices import RUN_OPTIONS
from .command import add_push_arguments, cmd_push


def _run_options(options):
    """Return the metrics of the run ``options`` describe (a sweep's row)."""
    from .sweep import run_push_options

    return run_push_options(options)


APPLICATION = ApplicationKind(
    name="push",
    help="a force-controlled arm pushes a moving plate and the platform follows",
    add_arguments=add_push_arguments,
    command=cmd_push,
    options=("arm", "ee", "speed", "duration", "controller", *RUN_OPTIONS),
    run_options=_run_options,
    sweep="locoman.applications.push.sweep:PUSH_SWEEP",
    settings="locoman.applications.push.scenario:PushSettings",
)
"""The registration of ``push`` (entry point ``locoman.applications``)."""
