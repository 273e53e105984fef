"""Property-based tests: random configurations, mounting poses and platform parameters.

Platforms are drawn within physical ranges (wheel radius, half track, centre-of-mass
offset, masses); arms are mounted at random flange positions and yaw angles.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from conftest import assert_close, fd_gradient
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from locoman import PlatformParameters
from locoman.control.platform_law import LinearizingLaw
from locoman.model.manipulability import Manipulability
from locoman.model.platform_dynamics import platform_dynamics_for
from locoman.model.robot import load_robot
from locoman.paper.paper_model import PaperModel

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def platforms(draw) -> PlatformParameters:
    half_track = draw(st.floats(0.15, 0.40))
    return PlatformParameters(
        half_track=half_track,
        wheel_radius=draw(st.floats(0.04, 0.15)),
        com_offset=draw(st.floats(-0.2, 0.3)),
        body_mass=draw(st.floats(20.0, 200.0)),
        wheel_mass=draw(st.floats(0.3, 5.0)),
        caster_mass=draw(st.floats(0.1, 2.0)),
        flange_xy=(draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3))),
    )


@st.composite
def robots(draw):
    params = draw(platforms())
    yaw = draw(st.floats(-np.pi, np.pi))
    mount = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.zeros(3))
    arm = draw(st.sampled_from(["planar2", "puma"]))
    return load_robot(arm, platform=params, mount=mount), params


def coordinates(draw, robot) -> np.ndarray:
    values = draw(st.lists(st.floats(-3.0, 3.0), min_size=robot.model.nv, max_size=robot.model.nv))
    return np.array(values)


@SETTINGS
@given(data=st.data())
def test_constraints_have_rank_three_and_s_spans_their_null_space(data):
    robot, params = data.draw(robots())
    q = robot.coordinates.to_configuration(coordinates(data.draw, robot))
    full = robot.constraints.full_constraint_matrix(q)
    assert np.linalg.matrix_rank(full, tol=1e-9) == 3
    assert_close(full @ robot.constraints.null_space_basis(q), 0.0, 1e-12, "A S")
    assert abs(robot.constraints.half_track - params.half_track) < 1e-12


@SETTINGS
@given(data=st.data())
def test_manipulability_is_nonnegative_and_its_gradient_matches_finite_differences(data):
    robot, _ = data.draw(robots())
    manip = Manipulability(robot.model, robot.ee_frame_id, robot.arm_v, robot.task)
    q = robot.coordinates.to_configuration(coordinates(data.draw, robot))
    w, grad = manip.value_and_gradient(q)
    assert w >= 0.0
    # w = prod(sigma) has a kink where a singular value vanishes (|sin theta2| for planar2)
    assume(np.min(np.linalg.svd(manip.jacobian(q), compute_uv=False)) > 1e-4)
    fd = fd_gradient(manip.value, robot.model, q, robot.arm_v)
    assert_close(grad, fd, 1e-7 * max(1.0, float(np.max(np.abs(fd)))), "grad w")


@SETTINGS
@given(data=st.data())
def test_linearizing_law_gives_output_acceleration_v(data):
    """For any platform and reference point off the axle: Phi nu_dot + Phi_dot nu = v,
    with nu_dot from the plant's dynamics under the law's torques."""
    params = data.draw(platforms())
    robot = load_robot("planar2", platform=params)
    dyn = platform_dynamics_for(robot)
    x_r = data.draw(st.floats(-1.0, 1.5).filter(lambda x: abs(x + params.com_offset) > 0.05))
    point = np.array([x_r, data.draw(st.floats(-0.5, 0.5))])
    law = LinearizingLaw(dyn, point)
    theta = np.array(data.draw(st.lists(st.floats(-3, 3), min_size=5, max_size=5)))
    nu = np.array(data.draw(st.lists(st.floats(-5, 5), min_size=2, max_size=2)))
    q = dyn.configuration(theta)
    target = np.array(data.draw(st.lists(st.floats(-2, 2), min_size=6, max_size=6)))
    out = law.evaluate(q, nu, target[:2], target[2:4], target[4:])
    nu_dot = dyn.reduced_acceleration(q, nu, out.torques)
    # Phi_dot nu from finite differences of Phi along the motion (an independent route)
    h = 1e-6
    rates = dyn.coordinates.rates_from_velocity(theta, dyn.S @ nu)
    plus = law.evaluate(dyn.configuration(theta + h * rates), nu, *target.reshape(3, 2))
    minus = law.evaluate(dyn.configuration(theta - h * rates), nu, *target.reshape(3, 2))
    phi_dot_nu = (plus.decoupling - minus.decoupling) @ nu / (2 * h)
    ydd = out.decoupling @ nu_dot + phi_dot_nu
    scale = max(1.0, float(np.max(np.abs(out.outer))))
    assert_close(ydd, out.outer, 1e-6 * scale, "y_ddot = v")
    # and the torques agree with the paper's closed form for this platform
    paper = PaperModel(params)
    x = theta[[0, 1, 2, *dyn.constraints.wheel_v]]
    tau = paper.linearizing_torque(x, nu, out.outer, point)
    assert_close(out.torques, tau, 1e-8 * max(1.0, float(np.max(np.abs(tau)))), "tau")


@SETTINGS
@given(data=st.data())
def test_paper_coordinates_round_trip(data):
    robot, _ = data.draw(robots())
    theta = coordinates(data.draw, robot)
    q = robot.coordinates.to_configuration(theta)
    back = robot.coordinates.from_configuration(q, near=theta)
    assert_close(back, theta, 1e-12, "theta -> q -> theta")
    v = np.array(
        data.draw(st.lists(st.floats(-3, 3), min_size=robot.model.nv, max_size=robot.model.nv))
    )
    rates = robot.coordinates.rates_from_velocity(theta, v)
    assert_close(robot.coordinates.velocity_from_rates(theta, rates), v, 1e-12, "v round trip")
    # The velocity map agrees with pin.integrate (central differences, O(dt^2) error).
    # Pinocchio's planar exponential loses precision for rotations far below 1e-8 rad
    # (relative error ~ 3e-17 / (omega dt)), so tiny nonzero yaw rates are skipped.
    assume(v[2] == 0.0 or abs(v[2]) > 1e-3)
    dt = 1e-4
    plus = robot.coordinates.from_configuration(pin.integrate(robot.model, q, v * dt), theta)
    minus = robot.coordinates.from_configuration(pin.integrate(robot.model, q, -v * dt), theta)
    assert_close((plus - minus) / (2 * dt), rates, 1e-6, "G(theta) v vs pin.integrate")
