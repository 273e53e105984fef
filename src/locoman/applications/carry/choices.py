"""What the ``carry`` command offers: its paths, platforms, objects and run options.

The command and the sweep both read these; neither imports the other for them.
"""

from __future__ import annotations

CARRY_PATHS = ("line", "slant", "curve")
CONTROLLERS = ("paper", "qp")
"""The platforms' controllers: the paper's law (blind to the partner and the obstacles) or
the QP that keeps clear of both (docs/applications.md)."""
SLAVE_PLATFORMS = ("held", "fixed_velocity", "paper")
OBJECTS = ("bar", "box")
"""The master's paths, the slave's platforms and the objects (the library's
:data:`~locoman.applications.carry.scenario.CARRY_PATHS`, ``SLAVE_PLATFORMS`` and
:data:`~locoman.applications.carry.world.OBJECTS`, named in this module so that
building the parser imports no numerical library; a test keeps them equal)."""
RUN_OPTIONS = (
    "omega_n", "zeta", "odometry", "window", "degree", "noise", "drop", "seed",
    "arm_damping", "friction", "physics_step", "operator_stiffness", "operator_damping",
    "scene",
)  # fmt: skip
"""The run options a carrying run honours (both robots, their MuJoCo world)."""
