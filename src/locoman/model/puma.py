r"""The PUMA-560-like arm as data: standard DH table, link inertials, joint limits.

Kinematics are the standard Denavit-Hartenberg parameters of Peter Corke's
Robotics Toolbox ``puma560`` model without its 0.672 m floor pedestal;
masses, centres of mass and inertias are those of Armstrong, Khatib & Burdick
(1986) as collected by Corke & Armstrong-Helouvry (1994), expressed in each
link's DH frame.  The DH transform of link i is

.. math::

    {}^{i-1}T_i = R_z(\theta_i)\, T_z(d_i)\, T_x(a_i)\, R_x(\alpha_i),

with :math:`\theta_i = q_i` (no offsets).  Where the published data are
incomplete or not physical this module departs from them, and says so next to
the value:

* link 1 has no mass in the data (it does not appear in the arm's own
  dynamics); 10 kg and Ixx = Izz = 0.25 kg m^2 are assumed, keeping Iyy = 0.35;
* link 3's tabulated diagonal (0.066, 0.086, 0.0125) breaks the triangle
  inequality (0.066 + 0.0125 < 0.086), which no rigid body can, and MuJoCo
  refuses it; Iyy (about the elbow axis) takes Armstrong et al.'s own value
  0.066 instead (their Izz, in modified-DH axes where y and z are swapped);
* effort and velocity limits are not in the data and are assumed;
* a short base column (0.25 m, 5 kg, assumed) replaces the pedestal;
* the ``tool`` frame sits 56.25 mm along z6, the flange distance d6 of several
  PUMA 560 DH tables (e.g. Fu, Gonzalez & Lee 1987; the Toolbox model has none),
  so that the tool moves with the wrist joints while ``wrist_center`` does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from locoman.errors import ParameterError

from .inertia import check_inertial


@dataclass(frozen=True)
class DHLink:
    """One revolute link of a standard-DH arm: geometry, inertial and joint limits."""

    a: float
    """a_i: common normal length along x_i [m]."""
    d: float
    """d_i: offset along z_{i-1} [m]."""
    alpha: float
    """alpha_i: twist about x_i [rad]."""
    mass: float
    """Link mass [kg]."""
    com: tuple[float, float, float]
    """Centre of mass in DH frame i [m]."""
    inertia: tuple[float, float, float]
    """(Ixx, Iyy, Izz) about the centre of mass, along DH frame i's axes [kg m^2]."""
    lower: float
    """Lower joint limit [rad]."""
    upper: float
    """Upper joint limit [rad]."""
    effort: float
    """Joint torque limit [N m]."""
    velocity: float
    """Joint rate limit [rad/s]."""

    def __post_init__(self) -> None:
        if not self.lower < self.upper:
            raise ParameterError(
                f"joint limits must satisfy lower < upper, got [{self.lower}, {self.upper}]"
            )
        if not (self.effort > 0.0 and self.velocity > 0.0):
            raise ParameterError(
                f"effort and velocity limits must be > 0, got {self.effort}, {self.velocity}"
            )


@dataclass(frozen=True)
class PumaParameters:
    """The PUMA-like arm: six DH links, a base column below DH frame 0 and a tool offset."""

    links: tuple[DHLink, ...]
    column_height: float = 0.25
    """Height of the base column from the mounting face (``puma_base``) to DH frame 0 [m]."""
    column_radius: float = 0.08
    """Radius of the base column [m]."""
    column_mass: float = 5.0
    """Mass of the base column (assumed) [kg]."""
    tool_offset: float = 0.05625
    """Distance of the ``tool`` frame from DH frame 6 along z6 [m]."""

    def __post_init__(self) -> None:
        if len(self.links) != 6:
            raise ParameterError(f"the PUMA arm has 6 links, got {len(self.links)}")
        for name in ("column_height", "column_radius", "column_mass"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
        if not (math.isfinite(self.tool_offset) and self.tool_offset >= 0.0):
            raise ParameterError(f"tool_offset must be >= 0, got {self.tool_offset!r}")
        for i, link in enumerate(self.links, start=1):
            check_inertial(link.mass, np.diag(link.inertia), f"PUMA link {i}")


_DEG = math.pi / 180.0

PUMA560 = PumaParameters(
    links=(
        # Link 1: mass and Ixx = Izz assumed (see the module docstring).
        DHLink(0.0, 0.0, 90 * _DEG, 10.0, (0.0, 0.0, 0.0), (0.25, 0.35, 0.25),
               -160 * _DEG, 160 * _DEG, 100.0, 2.5),
        DHLink(0.4318, 0.0, 0 * _DEG, 17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539),
               -45 * _DEG, 225 * _DEG, 190.0, 2.5),
        # Link 3: Iyy = 0.066 instead of the tabulated, non-physical 0.086.
        DHLink(0.0203, 0.15005, -90 * _DEG, 4.8, (-0.0203, -0.0141, 0.070), (0.066, 0.066, 0.0125),
               -225 * _DEG, 45 * _DEG, 90.0, 2.5),
        DHLink(0.0, 0.4318, 90 * _DEG, 0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3),
               -110 * _DEG, 170 * _DEG, 25.0, 5.0),
        DHLink(0.0, 0.0, -90 * _DEG, 0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3),
               -100 * _DEG, 100 * _DEG, 20.0, 5.0),
        DHLink(0.0, 0.0, 0 * _DEG, 0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3),
               -266 * _DEG, 266 * _DEG, 20.0, 5.0),
    )
)  # fmt: skip
"""The PUMA 560 as locoman models it.  Joint limits: the Robotics Toolbox's qlim
(from Wang & Chen 1991).  Effort limits [N m] (100, 190, 90, 25, 20, 20) and rate
limits [rad/s] (2.5 for joints 1-3, 5.0 for the wrist) are assumed round values:
the sources give none."""
