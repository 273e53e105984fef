r"""The controller's platform pose: an ideal pose sensor, or dead reckoning from the encoders.

Dead reckoning integrates the wheel increments over each period with the midpoint rule:

.. math::
    \Delta s = \tfrac{r}{2}(\Delta\theta_r + \Delta\theta_l), \quad
    \Delta\phi = \tfrac{r}{2b}(\Delta\theta_r - \Delta\theta_l), \quad
    P_o \mathrel{+}= \Delta s\,(\cos(\phi + \Delta\phi/2), \sin(\phi + \Delta\phi/2))

at the axle midpoint P_o, then P_c = P_o - R(phi) p_o with p_o the axle midpoint in the
platform frame.  The heading is exact on a rolling platform (eq. (25)).  The step
along the mid-heading is the arc's chord, :math:`\Delta s\,\mathrm{sinc}(\Delta\phi/2)`,
so the position is exact for wheel rates constant over the period; its error comes from
the rates' change within one.  On a plant whose wheels slip,
the estimate drifts from the true pose, as on hardware.
"""

from __future__ import annotations

import math

import numpy as np

from locoman.errors import ParameterError
from locoman.model.constraints import WheelConstraints

from .signals import SensorReading


class IdealOdometry:
    """Passes the pose sensor's reading through (the paper's setting)."""

    def reset(self, pose: np.ndarray, reading: SensorReading | None = None) -> None:
        """Nothing to initialize: the pose sensor is absolute."""

    def update(self, reading: SensorReading) -> np.ndarray:
        """Return (x_c, y_c, phi) [m, rad] from the reading's pose sensor."""
        if reading.pose is None:
            raise ParameterError(
                "ideal odometry needs the plant's pose sensor, and this plant has none; "
                "use odometry from the wheel encoders"
            )
        return reading.pose


class EncoderOdometry:
    """Dead-reckons the platform pose from the wheel encoder angles (module docstring).

    :param constraints: the controller's model of the wheels (radius, track, axle midpoint).
    """

    def __init__(self, constraints: WheelConstraints) -> None:
        # P_o's forward speed and the yaw rate per wheel rate, from S: (r/2, r/2) and
        # (r/2b, -r/2b) when both wheels roll forward at positive rates, any axis sign otherwise.
        basis = constraints.null_space_basis(None)
        self.axle = [float(v) for v in constraints.axle_midpoint[:2]]
        self.forward = [float(v) for v in basis[0, :2] - self.axle[1] * basis[2, :2]]
        self.turn = [float(v) for v in basis[2, :2]]
        self._pose: list[float] | None = None
        self._wheels: tuple[float, float] | None = None

    def reset(self, pose: np.ndarray, reading: SensorReading | None = None) -> None:
        """Start from the known ``pose`` (x_c, y_c, phi); encoders count from ``reading``."""
        x, y, phi = (float(v) for v in pose)
        ax, ay = self.axle
        c, s = math.cos(phi), math.sin(phi)
        self._pose = [x + c * ax - s * ay, y + s * ax + c * ay, phi]  # P_o and phi
        self._wheels = None if reading is None else tuple(reading.wheel_angles.tolist())

    def update(self, reading: SensorReading) -> np.ndarray:
        """Return the dead-reckoned (x_c, y_c, phi) [m, rad] after this reading."""
        if self._pose is None:
            raise ParameterError("encoder odometry must be reset with the start pose first")
        right, left = reading.wheel_angles.tolist()
        if self._wheels is not None:
            dr, dl = right - self._wheels[0], left - self._wheels[1]
            ds = self.forward[0] * dr + self.forward[1] * dl
            dphi = self.turn[0] * dr + self.turn[1] * dl
            if dphi != 0.0:  # the chord of the arc: exact for rates constant over the period
                ds *= math.sin(0.5 * dphi) / (0.5 * dphi)
            xo, yo, phi = self._pose
            mid = phi + 0.5 * dphi
            self._pose = [xo + ds * math.cos(mid), yo + ds * math.sin(mid), phi + dphi]
        self._wheels = (right, left)
        xo, yo, phi = self._pose
        ax, ay = self.axle
        c, s = math.cos(phi), math.sin(phi)
        return np.array((xo - c * ax + s * ay, yo - s * ax - c * ay, phi))


def make_odometry(kind: str, constraints: WheelConstraints) -> IdealOdometry | EncoderOdometry:
    """Return the odometry called ``kind`` (``ideal`` or ``encoders``)."""
    if kind == "ideal":
        return IdealOdometry()
    if kind == "encoders":
        return EncoderOdometry(constraints)
    raise ParameterError(f"odometry must be 'ideal' or 'encoders', got {kind!r}")
