"""Shared fixtures: robots are loaded once per test session (loading meshes takes seconds)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from locoman.model.robot import MobileManipulator, load_robot

ALL_ARMS = ("puma", "planar2", "ur5", "panda", "kinova", "z1")


@functools.cache
def cached_robot(arm: str) -> MobileManipulator:
    """Return the LABMATE with ``arm``, loaded once."""
    return load_robot(arm)


@pytest.fixture(params=ALL_ARMS)
def any_robot(request) -> MobileManipulator:
    return cached_robot(request.param)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


def random_coordinates(robot: MobileManipulator, rng: np.random.Generator) -> np.ndarray:
    """Return random unwrapped coordinates: planar pose, wheel turns, arm within limits."""
    theta = rng.uniform(-3.0, 3.0, robot.model.nv)
    theta[2] = rng.uniform(-10.0, 10.0)
    lo, hi = robot.arm_limits()
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    theta[robot.arm_v] = rng.uniform(lo, hi)
    return theta


def assert_close(actual, expected, atol: float, what: str = "") -> None:
    """Assert |actual - expected| <= atol, printing both values and the tolerance on failure."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    err = float(np.max(np.abs(actual - expected))) if actual.size else 0.0
    assert err <= atol, (
        f"{what}: max error {err:.3e} > tol {atol:.1e}\nactual={actual}\nexpected={expected}"
    )


def fd_gradient(f, model, q: np.ndarray, indices, h: float = 1e-6) -> np.ndarray:
    """Return central differences of scalar f(q) along the velocity directions ``indices``,
    taken through ``pin.integrate`` (the Lie-group way, valid for any joint type)."""
    import pinocchio as pin

    out = []
    for iv in indices:
        e = np.zeros(model.nv)
        e[iv] = h
        out.append((f(pin.integrate(model, q, e)) - f(pin.integrate(model, q, -e))) / (2 * h))
    return np.array(out)
