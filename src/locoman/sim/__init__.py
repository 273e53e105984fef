"""The simulated world: plants, the operator, sensor faults, recorders and the loop.

Importing the package registers its built-in plants, controllers and operators
(:mod:`locoman.sim.registry`, which imports only :mod:`locoman.sim.kinds` until a kind is
made), so every look-up in :mod:`locoman.sim.kinds` finds them.
"""

from locoman.sim import registry as _registry  # noqa: F401  (registers the built-in kinds)
