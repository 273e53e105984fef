"""What the ``push`` command offers: its surfaces and run options.

The command and the sweep both read these; neither imports the other for them.
"""

from __future__ import annotations

SURFACES = ("away", "towards", "sideways", "curve")
"""The plate's paths (:data:`locoman.applications.push.surface_path.SURFACES`, named in this
module so that building the parser imports no numerical library; a test keeps the two equal)."""

RUN_OPTIONS = (
    "delay", "omega_n", "zeta", "odometry", "window", "degree", "noise", "drop", "seed",
    "arm_damping", "friction", "physics_step", "solver",
)  # fmt: skip
"""The run options a push run honours (on its MuJoCo plant, with either controller)."""
