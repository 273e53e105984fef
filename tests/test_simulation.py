"""The paper's section 5 claims, checked on computed runs (planar2 on the LABMATE).

Where a claim of the paper does not hold for the law as printed, the test
checks what the law provably does instead, and docs/reproduction.md explains
why (the zero dynamics of a straight-line reference).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from conftest import cached_robot, paper_scenario, start_of

from locoman.control.platform_law import Gains
from locoman.errors import ParameterError
from locoman.model.reference import reference_point
from locoman.outputs.report import metrics
from locoman.sim.paths import OperatorPath, curve_path, line_path, slant_path
from locoman.sim.scenario import LoopSettings, run

SPEED = 0.1
MAKERS = {"line": line_path, "slant": slant_path, "curve": curve_path}


@functools.cache
def paper_run(name: str):
    robot = cached_robot("planar2")
    ref = reference_point(robot)
    path = MAKERS[name](start_of(robot, ref), speed=SPEED)
    return run(paper_scenario(), robot=robot, reference=ref, path=path)


@pytest.mark.parametrize("name", list(MAKERS))
def test_constraints_and_holonomic_relation_hold_over_the_run(name):
    result = paper_run(name)
    assert np.max(result.constraint_violation) < 1e-10
    assert np.max(np.abs(result.holonomic - result.holonomic[0])) < 1e-9
    assert np.all(np.isfinite(result.platform))


@pytest.mark.parametrize("name", list(MAKERS))
def test_reference_point_tracks_the_hand_after_the_transient(name):
    """After 5 s the error is the measurement lag: speed x delay x T (0.005 m), plus margin
    for the fit on a curving path; the bound is derived, not fitted."""
    result = paper_run(name)
    m = metrics(result)
    lag = SPEED * result.info["delay"] * result.info["period"]
    assert m["tracking_error_after_transient_m"] < 1.2 * lag + 1e-3
    assert abs(m["final_tracking_error_m"] - lag) < 0.2 * lag


def test_line_heading_follows_the_tractrix_zero_dynamics():
    """With P_r held on the line x = const by the exact linearization, the heading obeys
    phi_dot = y_r_dot cos(phi) / (d + x_r^c): it rises monotonically towards 90 deg and the
    platform never backs up (the paper's Figs. 7-8 show otherwise; docs/reproduction.md)."""
    result = paper_run("line")
    heading = result.platform[:, 2]
    assert np.all(np.diff(heading) >= -1e-12)
    assert heading[-1] < math.pi / 2
    assert math.degrees(heading[-1]) > 75.0, "the platform turns towards the line's direction"
    assert np.min(result.forward_velocity) > -1e-9
    # Exact at the sample instants; between them the torques are held (zero-order hold),
    # which lets x_r wander by O(T) — tens of micrometres here, far below the 2 m travel.
    x_r = result.reference_actual[:, 0]
    assert np.ptp(x_r) < 1e-4, "the linearization keeps x_r (almost) constant"


def test_slant_never_backs_up_and_heads_towards_45_degrees():
    result = paper_run("slant")
    assert np.min(result.forward_velocity) > -1e-9
    assert 35.0 < math.degrees(result.platform[-1, 2]) < 45.0


# Measured dips 1 - min w/w_max: line 2.8e-4, slant 9.9e-4, curve 1.8e-3 (docs/reproduction.md);
# each bound is the measured dip with a 1.5x margin.
DIP_BOUNDS = {"line": 4.2e-4, "slant": 1.5e-3, "curve": 2.7e-3}


@pytest.mark.parametrize("name", list(MAKERS))
def test_manipulability_dips_a_little_and_recovers(name):
    result = paper_run(name)
    ratio = result.manipulability / result.w_max
    assert ratio.min() < 1.0 - 1e-6, f"{name}: the early manoeuvre costs some manipulability"
    assert 1.0 - ratio.min() < DIP_BOUNDS[name]
    assert 1.0 - ratio[-1] < DIP_BOUNDS[name]


def test_curve_turns_both_ways():
    heading = paper_run("curve").platform[:, 2]
    assert heading.max() > math.radians(10) and heading[-1] < heading.max() - math.radians(20)


class _Hold(OperatorPath):
    """The operator holds the hand still at one point."""

    def __init__(self, point):
        self.point = np.asarray(point, dtype=float)
        self.duration = 1e9

    def _positions(self, times):
        return np.tile(self.point, (len(times), 1))


def test_exact_linearization_gives_output_acceleration_equal_to_v():
    robot = cached_robot("planar2")
    ref = reference_point(robot)
    path = curve_path(start_of(robot, ref))
    scenario = paper_scenario(delay=0, smoothing_enabled=False, duration=10.0)
    result = run(scenario, robot=robot, reference=ref, path=path)
    assert np.max(np.abs(result.output_acceleration - result.outer)) < 1e-8


def test_error_decays_like_the_designed_second_order_system():
    """An initial offset e0 decays as e(t) = e0 (s2 e^{s1 t} - s1 e^{s2 t}) / (s2 - s1)
    (poles s1,2 of s^2 + 2 zeta wn s + wn^2, zero initial rate).  Zero-order hold at
    T = 1 ms perturbs this by O(wn T) = 0.2 %; the bound is 1 % of e0."""
    robot = cached_robot("planar2")
    ref = reference_point(robot)
    start = start_of(robot, ref)
    e0 = np.array([0.05, 0.03, 0.0])
    gains = Gains(2.0, 1.2)
    scenario = paper_scenario(
        period=0.001, delay=0, smoothing_enabled=False, gains=gains, duration=4.0
    )
    result = run(scenario, robot=robot, reference=ref, path=_Hold(start + e0))
    wn, z = gains.natural_frequency, gains.damping_ratio
    s1 = -wn * (z - math.sqrt(z * z - 1))
    s2 = -wn * (z + math.sqrt(z * z - 1))
    t = result.time
    shape = (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)
    error = (start + e0)[:2] - result.reference_actual
    expected = np.outer(shape, e0[:2])
    assert np.max(np.abs(error - expected)) < 0.01 * np.linalg.norm(e0)


def test_settings_are_validated():
    with pytest.raises(ParameterError, match="control period"):
        LoopSettings(period=0.0)
    with pytest.raises(ParameterError, match="delay"):
        paper_scenario(delay=-1)
    with pytest.raises(ParameterError, match="natural_frequency"):
        Gains(natural_frequency=-2.0)
