"""The command-line checks the applications' commands share (the command layer: its
messages name the command line's options)."""

from __future__ import annotations

import argparse


def chosen_arm(args: argparse.Namespace, arms: str | None = None) -> str:
    """Return the arm on the LABMATE the robot options name (the application's default
    without ``--arm``), refusing options that would do nothing: ``--arm`` (or ``arms``, the
    option that names arms) with ``--robot``, or the options of ``--robot`` without it.

    :raises ParameterError: such a pair (named, with the fix).
    """
    from locoman.errors import ParameterError

    if args.robot is not None:
        given = arms if arms is not None else "--arm" if args.arm is not None else None
        if given is not None:
            raise ParameterError(
                f"give either {given} (mounted on the LABMATE) or --robot, not both"
            )
    else:
        given = [f"--{k.replace('_', '-')}" for k in ("wheels", "lock") if getattr(args, k)]
        if given:
            raise ParameterError(
                f"{given[0]} is set but --robot is not: it names joints of a robot with its "
                "own base; give --robot, or remove it"
            )
    return args.arm or args.default_arm
