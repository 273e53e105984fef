"""Tests of the measurement delay and of the injected faults."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats
from hypothesis import given
from hypothesis import strategies as st

from locoman.control.measurement import DelayLine, MeasurementFaults, Sensor
from locoman.errors import ParameterError


@given(delay=st.integers(0, 20), n=st.integers(1, 60))
def test_delay_line_returns_the_sample_from_delay_pushes_ago(delay, n):
    line = DelayLine(delay)
    out = [line.push(k) for k in range(n)]
    # Before `delay` pushes exist, the oldest held sample is the initial one (0).
    assert out == [max(k - delay, 0) for k in range(n)]
    assert line.delay == delay


@pytest.mark.parametrize("delay", [-1, 1.5, True, "5", None])
def test_delay_line_rejects_a_bad_delay(delay):
    with pytest.raises(ParameterError, match="delay must be an integer number of samples >= 0"):
        DelayLine(delay)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"drop_probability": -0.1}, "drop_probability must be in \\[0, 1\\)"),
        ({"drop_probability": 1.0}, "drop every sample"),
        ({"drop_probability": float("nan")}, "got nan"),
        ({"noise_std": -1e-3}, "noise_std must be a finite number >= 0"),
        ({"noise_std": float("inf")}, "got inf"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"seed": 0.5}, "seed must be an integer >= 0"),
    ],
)
def test_faults_reject_bad_values(kwargs, words):
    with pytest.raises(ParameterError, match=words):
        MeasurementFaults(**kwargs)


def test_sensor_without_faults_is_a_pure_delay_with_time_stamps():
    sensor = Sensor(delay=5)
    assert MeasurementFaults().inactive and sensor.delay == 5
    values = np.random.default_rng(0).normal(size=(30, 3))
    for k, value in enumerate(values):
        got = sensor.sample(k * 0.01, value)
        np.testing.assert_array_equal(got, values[max(k - 5, 0)])
        assert sensor.measured_at == pytest.approx(max(k - 5, 0) * 0.01)
    assert (sensor.delivered, sensor.dropped) == (30, 0)


def test_sensor_returns_a_copy():
    sensor = Sensor(delay=3)
    value = np.ones(3)
    first = sensor.sample(0.0, value)
    first[:] = 7.0
    value[:] = 5.0
    np.testing.assert_array_equal(sensor.sample(0.01, value), np.ones(3))


def test_drop_fraction_is_within_a_binomial_bound():
    p, n = 0.2, 20000
    sensor = Sensor(delay=2, faults=MeasurementFaults(drop_probability=p, seed=3))
    out = [sensor.sample(0.01 * k, np.array([float(k)])) for k in range(n)]
    assert out[0] is not None, "the first sample is always delivered"
    assert sensor.dropped + sensor.delivered == n
    assert sensor.dropped == sum(o is None for o in out)
    # The n - 1 drop decisions are independent Bernoulli(p): the count is Binomial(n - 1, p),
    # std sqrt((n-1) p (1-p)) ~ 57; a 5 std band is missed with probability < 1e-6.
    std = math.sqrt((n - 1) * p * (1 - p))
    assert abs(sensor.dropped - (n - 1) * p) < 5 * std
    # What is delivered is still exactly the sample from `delay` calls ago.
    for k, o in enumerate(out):
        if o is not None:
            assert o[0] == max(k - 2, 0)


def test_noise_std_is_within_a_chi_square_bound():
    sigma, n = 2e-3, 5000
    sensor = Sensor(delay=0, faults=MeasurementFaults(noise_std=sigma, seed=11))
    truth = np.random.default_rng(1).uniform(-1.0, 1.0, size=(n, 3))
    noise = np.array([sensor.sample(0.0, v) for v in truth]) - truth
    k = noise.size
    # With a known zero mean, sum(noise^2) / sigma^2 is chi-square with k degrees of
    # freedom; the central 1 - 2e-6 of that law bounds the sample variance.
    statistic = float(np.sum(noise**2)) / sigma**2
    assert scipy.stats.chi2.ppf(1e-6, k) < statistic < scipy.stats.chi2.ppf(1 - 1e-6, k)
    # The mean is normal with std sigma / sqrt(k): 5 of those.
    assert abs(noise.mean()) < 5 * sigma / math.sqrt(k)


def run(faults, n=200):
    sensor = Sensor(delay=4, faults=faults)
    return [sensor.sample(0.01 * k, np.array([k, -k, 0.5 * k])) for k in range(n)]


def test_faults_are_deterministic_with_a_seed():
    faults = MeasurementFaults(drop_probability=0.3, noise_std=1e-3, seed=42)
    first, second = run(faults), run(faults)
    other = run(MeasurementFaults(drop_probability=0.3, noise_std=1e-3, seed=43))
    assert [o is None for o in first] == [o is None for o in second]
    for a, b in zip(first, second, strict=True):
        if a is not None:
            np.testing.assert_array_equal(a, b)
    assert [o is None for o in first] != [o is None for o in other]


def test_the_first_sample_is_delivered_even_when_nearly_all_are_dropped():
    out = run(MeasurementFaults(drop_probability=0.999, seed=0), n=50)
    assert out[0] is not None
    np.testing.assert_array_equal(out[0], [0.0, 0.0, 0.0])
