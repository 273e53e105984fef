"""Platform parameters: the one source of truth for the LABMATE-like platform.

The paper gives no numbers for its LABMATE.  :data:`LABMATE` holds the assumed
set that the URDF generator, the analytic model (:mod:`locoman.paper.paper_model`)
and the tests all read.  Frames (see ``docs/model.md``):

* the *platform frame* ``X_c-Y_c`` has its origin on the ground below the
  platform's centre of mass ``P_c`` and its x axis forward; it is the URDF's
  ``base_link`` and the frame of Pinocchio's planar root joint;
* ``P_o``, the midpoint of the driving-wheel axle, is at ``(-d, 0)`` in it;
* the right wheel is at ``y = -b``, the left at ``y = +b``.

All lengths in metres, masses in kilograms, inertias in kg m^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from locoman.errors import ParameterError


def _require_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")


def _require_finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value!r}")


@dataclass(frozen=True)
class PlatformParameters:
    """Geometry and mass layout of a differential-drive platform with four casters.

    The driving wheels are solid disks; the body is a uniform box centred on
    ``P_c`` (horizontally); the four casters are solid spheres placed
    symmetrically about ``P_c`` so that ``P_c`` stays the centre of mass of the
    platform without its driving wheels, as the paper defines it.
    """

    half_track: float = 0.25
    """b: distance from each driving wheel to the axis of symmetry [m]."""
    wheel_radius: float = 0.0762
    """r: radius of each driving wheel [m]."""
    com_offset: float = 0.10
    """d: distance from P_o (axle midpoint) forward to P_c (centre of mass) [m]."""
    body_size: tuple[float, float, float] = (0.76, 0.76, 0.25)
    """Body box length (x), width (y), height (z) [m]."""
    body_mass: float = 90.0
    """Mass of the body box [kg]."""
    body_bottom_height: float = 0.08
    """Height of the body's underside above the ground [m]."""
    wheel_mass: float = 1.0
    """m_w: mass of each driving wheel (with its motor rotor) [kg]."""
    wheel_thickness: float = 0.05
    """Thickness of each driving-wheel disk [m]."""
    caster_mass: float = 0.5
    """Mass of each passive caster [kg]."""
    caster_radius: float = 0.04
    """Radius of each caster sphere [m]."""
    caster_offset: tuple[float, float] = (0.30, 0.30)
    """Casters sit at (+-x, +-y) from P_c [m]."""
    flange_xy: tuple[float, float] = (0.20, 0.0)
    """(x_b^c, y_b^c): arm flange position in the platform frame, on the top face [m]."""

    right_wheel_joint: str = field(default="right_wheel_joint")
    left_wheel_joint: str = field(default="left_wheel_joint")

    def __post_init__(self) -> None:
        _require_positive("half_track b", self.half_track)
        _require_positive("wheel_radius r", self.wheel_radius)
        _require_finite("com_offset d", self.com_offset)
        for i, s in enumerate(self.body_size):
            _require_positive(f"body_size[{i}]", s)
        _require_positive("body_mass", self.body_mass)
        _require_positive("wheel_mass", self.wheel_mass)
        _require_positive("wheel_thickness", self.wheel_thickness)
        _require_positive("caster_mass", self.caster_mass)
        _require_positive("caster_radius", self.caster_radius)
        if self.body_bottom_height < 0.0 or not math.isfinite(self.body_bottom_height):
            raise ParameterError(
                f"body_bottom_height must be >= 0, got {self.body_bottom_height!r}"
            )
        for i, s in enumerate(self.caster_offset):
            _require_finite(f"caster_offset[{i}]", s)
        fx, fy = self.flange_xy
        _require_finite("flange_xy[0]", fx)
        _require_finite("flange_xy[1]", fy)
        if abs(fx) > self.body_size[0] / 2 or abs(fy) > self.body_size[1] / 2:
            raise ParameterError(
                f"flange_xy={self.flange_xy} lies outside the body's top face "
                f"(|x| <= {self.body_size[0] / 2}, |y| <= {self.body_size[1] / 2}); "
                "move the flange onto the body"
            )
        if self.right_wheel_joint == self.left_wheel_joint:
            raise ParameterError("the two wheel joints need distinct names")

    # Derived quantities, in the paper's notation (section 3).
    @property
    def c(self) -> float:
        """c = r / (2 b), the constant of S(q) and of the holonomic constraint (25)."""
        return self.wheel_radius / (2.0 * self.half_track)

    @property
    def chassis_mass(self) -> float:
        """m_c: mass of the platform without the driving wheels (body + casters) [kg]."""
        return self.body_mass + 4.0 * self.caster_mass

    @property
    def total_mass(self) -> float:
        """m = m_c + 2 m_w [kg]."""
        return self.chassis_mass + 2.0 * self.wheel_mass

    @property
    def chassis_yaw_inertia(self) -> float:
        """Moment of inertia of body + casters about the vertical axis through P_c [kg m^2]."""
        lx, ly, _ = self.body_size
        box = self.body_mass * (lx**2 + ly**2) / 12.0
        cx, cy = self.caster_offset
        sphere = 0.4 * self.caster_mass * self.caster_radius**2
        casters = 4.0 * (sphere + self.caster_mass * (cx**2 + cy**2))
        return box + casters

    @property
    def wheel_spin_inertia(self) -> float:
        """I_w: inertia of a driving wheel about its axle (solid disk) [kg m^2]."""
        return 0.5 * self.wheel_mass * self.wheel_radius**2

    @property
    def wheel_diameter_inertia(self) -> float:
        """I_m: inertia of a driving wheel about a diameter (solid disk) [kg m^2]."""
        return self.wheel_mass * (3.0 * self.wheel_radius**2 + self.wheel_thickness**2) / 12.0

    @property
    def body_top_height(self) -> float:
        """Height of the body's top face, where the arm flange sits [m]."""
        return self.body_bottom_height + self.body_size[2]

    @property
    def body_center_height(self) -> float:
        """Height of the body box's centre [m]."""
        return self.body_bottom_height + 0.5 * self.body_size[2]

    @property
    def axle_midpoint(self) -> tuple[float, float]:
        """P_o in the platform frame: (-d, 0) [m]."""
        return (-self.com_offset, 0.0)


LABMATE = PlatformParameters()
"""The assumed LABMATE-like platform (values from the project's issue, see README)."""
