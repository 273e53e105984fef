"""What a measurement delay does to the outer loop, linearized (docs/sweeps.md derives both).

The linearizing law makes P_r a double integrator, y'' = v, and the outer loop is the PD
v = y_d'' + K_d (y_d' - y') + K_p (y_d - y) with K_p = omega_n^2, K_d = 2 zeta omega_n.

*Delay in the feedback* (y measured tau late): the characteristic equation is
s^2 + (K_d s + K_p) e^{-s tau} = 0, stable for tau below :func:`delay_margin`.

*Delay in the reference* (this scheme: y_d comes from the late hand readings, y and y'
from the undelayed odometry and wheel rates): the characteristic equation is
s^2 + K_d s + K_p = 0 whatever tau; the delay only makes y_d lag the hand, by
:func:`reference_lag` on a path at constant speed.
"""

from __future__ import annotations

import math

from locoman.errors import ParameterError


def _check(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")


def crossover_frequency(omega_n: float, zeta: float) -> float:
    """Return omega_c [rad/s], where |K_p + j K_d omega| = omega^2 (the loop gain is 1):
    omega_c^2 = (K_d^2 + sqrt(K_d^4 + 4 K_p^2)) / 2."""
    _check("omega_n", omega_n)
    _check("zeta", zeta)
    kp, kd = omega_n**2, 2.0 * zeta * omega_n
    return math.sqrt((kd**2 + math.sqrt(kd**4 + 4.0 * kp**2)) / 2.0)


def delay_margin(omega_n: float, zeta: float) -> float:
    """Return the largest feedback delay tau* [s] that keeps s^2 + (K_d s + K_p) e^{-s tau}
    stable: tau* = atan(K_d omega_c / K_p) / omega_c, the phase margin over omega_c.

    It scales as 1 / omega_n: tau* omega_n depends on zeta only (0.576 at zeta = 1.2).
    """
    wc = crossover_frequency(omega_n, zeta)
    return math.atan2(2.0 * zeta * omega_n * wc, omega_n**2) / wc


def reference_lag(speed: float, delay: float) -> float:
    """Return the steady distance [m] between P_r and the hand when the reference y_d
    lags the hand by ``delay`` [s] on a path at ``speed`` [m/s]: speed * delay (the PD
    tracks a ramp without error, so only the reference's own lag remains)."""
    _check("speed", speed)
    if not (math.isfinite(delay) and delay >= 0.0):
        raise ParameterError(f"delay must be a finite time >= 0 s, got {delay!r}")
    return speed * delay
