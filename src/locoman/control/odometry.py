r"""Dead-reckoned odometry: the platform's pose from its wheel encoders alone.

Between two encoder readings the wheels turn by :math:`\Delta\theta_r, \Delta\theta_l`.
If they roll without slipping the heading is exact (eq. (25)),

.. math::
    \phi = \phi_0 + c\,[(\theta_r - \theta_{r0}) - (\theta_l - \theta_{l0})], \qquad c = r / 2b,

and the axle midpoint P_o moves along the arc of length
:math:`\Delta s = r(\Delta\theta_r + \Delta\theta_l)/2`, whose chord points along the
mid-heading and has length :math:`\Delta s\,\mathrm{sinc}(\Delta\phi/2)`: exact for
wheel rates constant over the interval.  The platform frame's origin is P_o minus the
axle midpoint's offset in the platform frame.  A slipping wheel breaks the premise,
so odometry drifts from the true pose as it does on hardware.
"""

from __future__ import annotations

import math

import numpy as np

from locoman.model.constraints import WheelConstraints


class WheelOdometry:
    """Integrates encoder angles into the pose (x_c, y_c, phi) of the platform frame.

    :param constraints: the wheels' geometry (radius, half track, axle midpoint).
    :param pose: the pose [m, m, rad] at the first reading.
    :param wheel_angles: the encoders (theta_r, theta_l) [rad] at that pose.
    """

    def __init__(
        self, constraints: WheelConstraints, pose: np.ndarray, wheel_angles: np.ndarray
    ) -> None:
        self.radius = constraints.radius
        self.c = constraints.radius / (2.0 * constraints.half_track)
        self.axle = np.asarray(constraints.axle_midpoint, dtype=float)[:2]
        x, y, phi = (float(v) for v in pose)
        self._phi0 = phi
        self._wheels0 = np.asarray(wheel_angles, dtype=float).copy()
        self._wheels = self._wheels0.copy()
        self._phi = phi
        self._axle_point = np.array([x, y]) + self._rotate(phi, self.axle)

    @staticmethod
    def _rotate(phi: float, p: np.ndarray) -> np.ndarray:
        c, s = math.cos(phi), math.sin(phi)
        return np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])

    @property
    def pose(self) -> np.ndarray:
        """Return the estimated (x_c, y_c, phi) [m, m, rad]."""
        origin = self._axle_point - self._rotate(self._phi, self.axle)
        return np.array([origin[0], origin[1], self._phi])

    def update(self, wheel_angles: np.ndarray) -> np.ndarray:
        """Return the pose after the encoders moved to ``wheel_angles`` (theta_r, theta_l)."""
        wheels = np.asarray(wheel_angles, dtype=float)
        turned = wheels - self._wheels
        total = wheels - self._wheels0
        phi = self._phi0 + self.c * (total[0] - total[1])
        half = 0.5 * (phi - self._phi)
        chord = 0.5 * self.radius * (turned[0] + turned[1])
        if half != 0.0:
            chord *= math.sin(half) / half
        mid = self._phi + half
        self._axle_point += chord * np.array([math.cos(mid), math.sin(mid)])
        self._phi, self._wheels = phi, wheels.copy()
        return self.pose
