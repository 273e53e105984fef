"""The paper's planar 2-link arm as data: link lengths, masses, limits (some assumed)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from locoman.errors import ParameterError


@dataclass(frozen=True)
class Planar2Parameters:
    """The paper's planar 2-link arm (Fig. 1): two light links turning about vertical axes."""

    link_lengths: tuple[float, float] = (0.30, 0.30)
    """(L1, L2) [m]."""
    link_mass: float = 0.5
    """Mass of each link, a thin box along the link (assumed) [kg]."""
    link_section: tuple[float, float] = (0.04, 0.02)
    """Width and height of each link's box [m]."""
    base_height: float = 0.05
    """Height of joint 1 above the mounting face [m]."""
    base_radius: float = 0.04
    """Radius of the base cylinder [m]."""
    base_mass: float = 0.5
    """Mass of the base cylinder (assumed) [kg]."""
    joint_limit: float = math.radians(170.0)
    """Both joints move in [-limit, +limit]; contains the paper's (-45, +90) deg [rad]."""
    effort: float = 10.0
    """Joint torque limit (assumed) [N m]."""
    velocity: float = 3.0
    """Joint rate limit (assumed) [rad/s]."""

    def __post_init__(self) -> None:
        values = (*self.link_lengths, self.link_mass, *self.link_section, self.base_height)
        values += (self.base_radius, self.base_mass, self.joint_limit, self.effort, self.velocity)
        if not all(math.isfinite(v) and v > 0.0 for v in values):
            raise ParameterError(f"planar 2-link parameters must be positive, got {self}")


PLANAR2 = Planar2Parameters()
