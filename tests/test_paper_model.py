"""Tests of locoman.paper.paper_model and locoman.paper.paper_dynamics against independent truth.

The dynamics are derived here from first principles with sympy: the kinetic energy of the chassis
and of the two wheels (3D rotations, body-frame angular velocities) for the two natural readings
of the planar coordinates, P_c (the paper's coordinates) and P_o (the axle midpoint, about which
the paper defines I_c).  The printed equations of section 3.2 are transcribed here independently
and compared term by term; ``docs/errata.md`` cites these tests.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from locoman import LABMATE, PlatformParameters
from locoman.errors import ParameterError, SingularityError
from locoman.paper.paper_dynamics import PaperDynamics
from locoman.paper.paper_model import PaperModel, lie_bracket, planar2_manipulability

OTHER = PlatformParameters(
    half_track=0.3,
    wheel_radius=0.1,
    com_offset=-0.05,
    body_mass=40.0,
    wheel_mass=2.5,
    caster_offset=(0.2, 0.25),
)
PLATFORMS = pytest.mark.parametrize("params", [LABMATE, OTHER], ids=["labmate", "other"])

# ---------------------------------------------------------------------------------------------
# Symbolic derivation
# ---------------------------------------------------------------------------------------------
t = sp.symbols("t", real=True)
m_c, m_w, I_cc, I_w, I_m, b, d, r = sp.symbols("m_c m_w I_cc I_w I_m b d r", positive=True)
I_co = I_cc + m_c * d**2  # chassis yaw inertia about P_o, by the parallel-axis theorem
x_r, y_r = sp.symbols("x_r y_r", real=True)
NAMES = ("x", "y", "phi", "theta_r", "theta_l")
Q = sp.symbols(" ".join(NAMES), real=True)
QD = sp.symbols(" ".join(f"{n}_d" for n in NAMES), real=True)
QDD = sp.symbols(" ".join(f"{n}_dd" for n in NAMES), real=True)
LAM = sp.symbols("lambda_1 lambda_2 lambda_3", real=True)
TAU = sp.symbols("tau_r tau_l", real=True)
PHYSICAL = (m_c, m_w, I_cc, I_w, I_m, b, d, r)


def _values(params: PlatformParameters) -> tuple[float, ...]:
    return (
        params.chassis_mass,
        params.wheel_mass,
        params.chassis_yaw_inertia,
        params.wheel_spin_inertia,
        params.wheel_diameter_inertia,
        params.half_track,
        params.com_offset,
        params.wheel_radius,
    )


def _rot_z(angle: sp.Expr) -> sp.Matrix:
    return sp.Matrix(
        [[sp.cos(angle), -sp.sin(angle), 0], [sp.sin(angle), sp.cos(angle), 0], [0, 0, 1]]
    )


def _rot_y(angle: sp.Expr) -> sp.Matrix:
    return sp.Matrix(
        [[sp.cos(angle), 0, sp.sin(angle)], [0, 1, 0], [-sp.sin(angle), 0, sp.cos(angle)]]
    )


def _body_angular_velocity(rotation: sp.Matrix) -> sp.Matrix:
    skew = rotation.T * rotation.diff(t)
    return sp.Matrix([skew[2, 1], skew[0, 2], skew[1, 0]])


_SIN_COS = [(sp.sin(a), sp.cos(a), *sp.symbols(f"s_{a} c_{a}", real=True)) for a in Q[2:]]


def canonical(expr: sp.Expr) -> sp.Expr:
    """Return ``expr`` reduced modulo sin^2 + cos^2 = 1 of each angle: unique, so 0 iff zero."""
    poly = sp.expand(expr).subs(
        {f: v for sin, cos, s, c in _SIN_COS for f, v in ((sin, s), (cos, c))}
    )
    for _, _, s, c in _SIN_COS:
        poly = sp.rem(sp.expand(poly), s**2 + c**2 - 1, s)
    return sp.expand(poly).subs(
        {v: f for sin, cos, s, c in _SIN_COS for f, v in ((sin, s), (cos, c))}
    )


@functools.cache
def derive(point: str) -> dict[str, sp.Matrix]:
    """Return M, V, A and the Lagrange equations for planar coordinates at ``point``."""
    funcs = [sp.Function(n)(t) for n in NAMES]
    x, y, phi, theta_r, theta_l = funcs
    tangent = sp.Matrix([sp.cos(phi), sp.sin(phi), 0])
    normal = sp.Matrix([-sp.sin(phi), sp.cos(phi), 0])
    origin = sp.Matrix([x, y, 0])
    p_c = origin if point == "P_c" else origin + d * tangent
    p_o = p_c - d * tangent
    wheels = [(p_o - b * normal, theta_r), (p_o + b * normal, theta_l)]

    chassis_w = _body_angular_velocity(_rot_z(phi))
    energy = m_c * p_c.diff(t).dot(p_c.diff(t)) / 2 + I_cc * chassis_w[2] ** 2 / 2
    for centre, spin in wheels:
        omega = _body_angular_velocity(_rot_z(phi) * _rot_y(spin))
        energy += m_w * centre.diff(t).dot(centre.diff(t)) / 2
        energy += (I_m * omega[0] ** 2 + I_w * omega[1] ** 2 + I_m * omega[2] ** 2) / 2

    rows = [normal.dot(p_o.diff(t))]
    rows += [r * spin.diff(t) - tangent.dot(centre.diff(t)) for centre, spin in wheels]

    subs = {f.diff(t, 2): s for f, s in zip(funcs, QDD, strict=True)}
    subs.update({f.diff(t): s for f, s in zip(funcs, QD, strict=True)})
    subs.update(dict(zip(funcs, Q, strict=True)))

    def symbolic(expr: sp.Expr) -> sp.Expr:
        return canonical(expr.subs(subs))

    kinetic = symbolic(energy)
    # d/dt dT/dq_dot_i - dT/dq_i, expanded by the chain rule.
    lagrange = sp.Matrix(
        [
            sum(
                kinetic.diff(vi, vj) * aj + kinetic.diff(vi, qj) * vj
                for qj, vj, aj in zip(Q, QD, QDD, strict=True)
            )
            - kinetic.diff(qi)
            for qi, vi in zip(Q, QD, strict=True)
        ]
    ).applyfunc(canonical)
    mass = sp.hessian(kinetic, QD).applyfunc(canonical)
    forces = (lagrange - mass * sp.Matrix(QDD)).applyfunc(canonical)
    constraint = sp.Matrix([symbolic(row) for row in rows]).jacobian(QD).applyfunc(canonical)
    inputs = sp.Matrix([[0, 0], [0, 0], [0, 0], [1, 0], [0, 1]])
    equations = lagrange + constraint.T * sp.Matrix(LAM) - inputs * sp.Matrix(TAU)
    return {"T": kinetic, "M": mass, "V": forces, "A": constraint, "eqs": equations}


def printed(yaw_inertia: sp.Expr) -> dict[str, sp.Matrix]:
    """Return the paper's M, V and (26)-(30) transcribed as printed, for a reading of I_c."""
    phi, phid = Q[2], QD[2]
    s, c = sp.sin(phi), sp.cos(phi)
    m = m_c + 2 * m_w
    inertia = yaw_inertia + 2 * m_w * (d**2 + b**2) + 2 * I_m
    mass = sp.Matrix(
        [
            [m, 0, -m_c * d * s, 0, 0],
            [0, m, -m_c * d * c, 0, 0],
            [-m_c * d * s, m_c * d * c, inertia, 0, 0],
            [0, 0, 0, I_w, 0],
            [0, 0, 0, 0, I_w],
        ]
    )
    forces = sp.Matrix([-m_c * d * phid**2 * c, -m_c * d * phid**2 * s, 0, 0, 0])
    xdd, ydd, phidd, thrdd, thldd = QDD
    l1, l2, l3 = LAM
    equations = sp.Matrix(
        [
            m * xdd - m_c * d * (phidd * s + phid**2 * c) - l1 * s - (l2 + l3) * c,  # (26)
            m * ydd - m_c * d * (phidd * c - phid**2 * s) + l1 * c - (l2 + l3) * s,  # (27)
            -m_c * d * (xdd * s - ydd * c) + inertia * phidd - d * l1 + b * (l3 - l2),  # (28)
            I_w * thrdd + l2 * r - TAU[0],  # (29)
            I_w * thldd + l3 * r - TAU[1],  # (30)
        ]
    )
    return {"M": mass, "V": forces, "eqs": equations}


YAW_READINGS = {"I_c about P_c": I_cc, "I_c about P_o": I_co}


def _differing_entries(name: str, printed_m: sp.Matrix, derived_m: sp.Matrix) -> set[str]:
    rows, cols = printed_m.shape
    return {
        f"{name}{i + 1}{j + 1}" if cols > 1 else f"{name}{i + 1}"
        for i in range(rows)
        for j in range(cols)
        if sp.simplify(printed_m[i, j] - derived_m[i, j]) != 0
    }


def _differing_terms(printed_eqs: sp.Matrix, derived_eqs: sp.Matrix) -> set[str]:
    """Return 'equation:term' for every coefficient of (26)-(30) that differs from the derived."""
    generators = (*QDD, *LAM, *TAU, *QD)
    wrong = set()
    for k in range(5):
        difference = sp.Poly(sp.expand(printed_eqs[k] - derived_eqs[k]), *generators)
        for monomial, coefficient in difference.as_dict().items():
            if sp.simplify(coefficient) != 0:
                term = sp.Mul(*(g**e for g, e in zip(generators, monomial, strict=True)))
                wrong.add(f"({26 + k}):{term}")
    return wrong


def _numeric(expr: sp.Matrix, params: PlatformParameters, *args: tuple[sp.Symbol, ...]):
    function = sp.lambdify((PHYSICAL, *args), expr, "numpy")
    values = _values(params)
    return lambda *vectors: np.array(function(values, *vectors), dtype=float)


def _random_states(seed: int, count: int = 20) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-3.0, 3.0, 5), rng.uniform(-2.0, 2.0, 5))
        for _ in range(count)  # (q, qdot)
    ]


# ---------------------------------------------------------------------------------------------
# Errata: which printed items hold, for which reading
# ---------------------------------------------------------------------------------------------
def test_kinetic_energy_agrees_between_the_two_coordinate_choices():
    x, y, phi = Q[:3]
    xd, yd, phid = QD[:3]
    to_pc = {
        x: x - d * sp.cos(phi),
        y: y - d * sp.sin(phi),
        xd: xd + d * sp.sin(phi) * phid,
        yd: yd - d * sp.cos(phi) * phid,
    }
    in_pc = derive("P_o")["T"].subs(to_pc, simultaneous=True)
    assert sp.simplify(in_pc - derive("P_c")["T"]) == 0


def test_hand_derivation_in_pc_coordinates():
    phi, phid = Q[2], QD[2]
    mass, forces = derive("P_c")["M"], derive("P_c")["V"]
    assert sp.simplify(mass[0, 2] - 2 * m_w * d * sp.sin(phi)) == 0
    assert sp.simplify(mass[1, 2] + 2 * m_w * d * sp.cos(phi)) == 0
    assert sp.simplify(mass[2, 2] - (I_cc + 2 * m_w * (d**2 + b**2) + 2 * I_m)) == 0
    expected = sp.Matrix([2 * m_w * d * phid**2 * sp.cos(phi), 2 * m_w * d * phid**2 * sp.sin(phi)])
    assert (forces - expected.col_join(sp.zeros(3, 1))).applyfunc(sp.simplify) == sp.zeros(5, 1)
    assert mass == mass.T


def test_hand_derivation_in_po_coordinates():
    phi = Q[2]
    mass, forces = derive("P_o")["M"], derive("P_o")["V"]
    assert sp.simplify(mass[0, 2] + m_c * d * sp.sin(phi)) == 0
    assert sp.simplify(mass[1, 2] - m_c * d * sp.cos(phi)) == 0
    assert sp.simplify(mass[2, 2] - (I_co + 2 * m_w * b**2 + 2 * I_m)) == 0
    assert (forces - printed(I_cc)["V"]).applyfunc(sp.simplify) == sp.zeros(5, 1)


@pytest.mark.parametrize(
    ("point", "yaw", "expected"),
    [
        ("P_c", "I_c about P_c", {"M13", "M31", "M23", "M32", "V1", "V2"}),
        ("P_c", "I_c about P_o", {"M13", "M31", "M23", "M32", "M33", "V1", "V2"}),
        ("P_o", "I_c about P_c", {"M23", "M33"}),
        ("P_o", "I_c about P_o", {"M23", "M33"}),
    ],
)
def test_printed_mass_matrix_and_velocity_forces_entries(point, yaw, expected):
    paper, derived = printed(YAW_READINGS[yaw]), derive(point)
    wrong = _differing_entries("M", paper["M"], derived["M"])
    wrong |= _differing_entries("V", paper["V"], derived["V"])
    assert wrong == expected


def test_printed_mass_matrix_is_not_symmetric():
    mass = printed(I_cc)["M"]
    assert sp.simplify(mass[1, 2] + mass[2, 1]) == 0  # M23 = -M32
    assert mass != mass.T


# Coefficients of (26)-(30) that differ from the derived equations in each reading.
WRONG_TERMS_PC = {"(26):phi_dd", "(26):phi_d**2", "(27):phi_dd", "(27):phi_d**2"}
WRONG_TERMS_PC |= {"(28):x_dd", "(28):y_dd"}
WRONG_TERMS_PO = {"(27):phi_dd", "(27):phi_d**2", "(28):phi_dd", "(28):lambda_1"}


@pytest.mark.parametrize(
    ("point", "yaw", "expected"),
    [
        ("P_c", "I_c about P_c", WRONG_TERMS_PC),
        ("P_c", "I_c about P_o", WRONG_TERMS_PC | {"(28):phi_dd"}),
        ("P_o", "I_c about P_c", WRONG_TERMS_PO),
        ("P_o", "I_c about P_o", WRONG_TERMS_PO),
    ],
)
def test_printed_lagrange_equations_terms(point, yaw, expected):
    assert _differing_terms(printed(YAW_READINGS[yaw])["eqs"], derive(point)["eqs"]) == expected


def corrected(point: str) -> sp.Matrix:
    """Return the equations (26)-(30) corrected for planar coordinates at ``point``."""
    phi, phid = Q[2], QD[2]
    s, c = sp.sin(phi), sp.cos(phi)
    m = m_c + 2 * m_w
    xdd, ydd, phidd, thrdd, thldd = QDD
    l1, l2, l3 = LAM
    if point == "P_c":
        lever, inertia, lateral = -2 * m_w * d, I_cc + 2 * m_w * (d**2 + b**2) + 2 * I_m, d
    else:
        lever, inertia, lateral = m_c * d, I_co + 2 * m_w * b**2 + 2 * I_m, 0
    return sp.Matrix(
        [
            m * xdd - lever * (phidd * s + phid**2 * c) - l1 * s - (l2 + l3) * c,
            m * ydd + lever * (phidd * c - phid**2 * s) + l1 * c - (l2 + l3) * s,
            -lever * (xdd * s - ydd * c) + inertia * phidd - lateral * l1 + b * (l3 - l2),
            I_w * thrdd + l2 * r - TAU[0],
            I_w * thldd + l3 * r - TAU[1],
        ]
    )


@pytest.mark.parametrize("point", ["P_c", "P_o"])
def test_corrected_lagrange_equations_hold(point):
    assert _differing_terms(corrected(point), derive(point)["eqs"]) == set()


def test_constraint_matrix_in_po_coordinates_drops_the_d_term():
    phi = Q[2]
    s, c = sp.sin(phi), sp.cos(phi)
    expected = sp.Matrix([[-s, c, 0, 0, 0], [-c, -s, -b, r, 0], [-c, -s, b, 0, r]])
    assert (derive("P_o")["A"] - expected).applyfunc(sp.simplify) == sp.zeros(3, 5)


def test_printed_constraint_matrix_eq22_holds_for_pc():
    phi = Q[2]
    s, c = sp.sin(phi), sp.cos(phi)
    paper = sp.Matrix([[-s, c, -d, 0, 0], [-c, -s, -b, r, 0], [-c, -s, b, 0, r]])
    assert (derive("P_c")["A"] - paper).applyfunc(sp.simplify) == sp.zeros(3, 5)
    assert (derive("P_o")["A"] - paper).applyfunc(sp.simplify) != sp.zeros(3, 5)


def _printed_s(phi: sp.Symbol) -> sp.Matrix:
    s, c, k = sp.sin(phi), sp.cos(phi), r / (2 * b)
    return sp.Matrix(
        [
            [k * (b * c - d * s), k * (b * c + d * s)],
            [k * (b * s + d * c), k * (b * s - d * c)],
            [k, -k],
            [1, 0],
            [0, 1],
        ]
    )


def test_printed_null_space_and_lie_brackets_hold_symbolically():
    phi = Q[2]
    s, c, k = sp.sin(phi), sp.cos(phi), r / (2 * b)
    basis, q = _printed_s(phi), sp.Matrix(Q)

    def bracket(f: sp.Matrix, g: sp.Matrix) -> sp.Matrix:
        return g.jacobian(q) * f - f.jacobian(q) * g

    s3 = bracket(basis[:, 0], basis[:, 1])
    s4 = bracket(basis[:, 0], s3)
    assert (derive("P_c")["A"] * basis).applyfunc(sp.simplify) == sp.zeros(3, 2)
    assert (s3 - sp.Matrix([-r * k * s, r * k * c, 0, 0, 0])).applyfunc(sp.simplify) == sp.zeros(
        5, 1
    )
    assert (s4 - sp.Matrix([-r * k**2 * c, -r * k**2 * s, 0, 0, 0])).applyfunc(
        sp.simplify
    ) == sp.zeros(5, 1)


def test_printed_decoupling_entries_hold_with_eq38_as_phi22():
    phi = Q[2]
    s, c, k = sp.sin(phi), sp.cos(phi), r / (2 * b)
    output = sp.Matrix([Q[0] + x_r * c - y_r * s, Q[1] + x_r * s + y_r * c])
    phi_matrix = output.jacobian(sp.Matrix(Q)) * _printed_s(phi)
    eq35 = k * ((b - y_r) * c - (d + x_r) * s)
    eq36 = k * ((b + y_r) * c + (d + x_r) * s)
    eq37 = k * ((b - y_r) * s + (d + x_r) * c)
    eq38 = k * ((b + y_r) * s - (d + x_r) * c)
    assert (phi_matrix - sp.Matrix([[eq35, eq36], [eq37, eq38]])).applyfunc(
        sp.simplify
    ) == sp.zeros(2, 2)
    assert sp.simplify(phi_matrix[1, 0] - eq38) != 0  # (38) is not Phi_21
    assert sp.simplify(phi_matrix.det() + r**2 * (d + x_r) / (2 * b)) == 0


# ---------------------------------------------------------------------------------------------
# The module against the derivation
# ---------------------------------------------------------------------------------------------
@PLATFORMS
def test_mass_matrix_and_velocity_forces_match_lagrangian(params):
    model = PaperDynamics(params)
    mass = _numeric(derive("P_c")["M"], params, Q)
    forces = _numeric(derive("P_c")["V"], params, Q, QD)
    for q, qdot in _random_states(1):
        np.testing.assert_allclose(model.mass_matrix(q), mass(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            model.velocity_forces(q, qdot), forces(q, qdot).ravel(), rtol=0, atol=1e-12
        )


@PLATFORMS
def test_printed_matrices_match_transcription(params):
    model = PaperDynamics(params)
    paper = printed(I_cc)
    mass = _numeric(paper["M"], params, Q)
    forces = _numeric(paper["V"], params, Q, QD)
    equations = _numeric(paper["eqs"], params, Q, QD, QDD, LAM, TAU)
    rng = np.random.default_rng(2)
    for q, qdot in _random_states(2):
        qddot, lam, tau = rng.normal(size=5), rng.normal(size=3), rng.normal(size=2)
        np.testing.assert_allclose(model.printed_mass_matrix(q), mass(q), atol=1e-12)
        np.testing.assert_allclose(
            model.printed_velocity_forces(q, qdot), forces(q, qdot).ravel(), atol=1e-12
        )
        np.testing.assert_allclose(
            model.printed_lagrange_residuals(q, qdot, qddot, lam, tau),
            equations(q, qdot, qddot, lam, tau).ravel(),
            atol=1e-12,
        )


def _numerically_differing(printed_value: np.ndarray, derived_value: np.ndarray) -> set:
    return {
        tuple(int(i) + 1 for i in idx)
        for idx in np.argwhere(~np.isclose(printed_value, derived_value, atol=1e-9))
    }


@PLATFORMS
def test_printed_entries_that_agree_numerically(params):
    model = PaperDynamics(params)
    mass_po = _numeric(derive("P_o")["M"], params, Q)
    forces_po = _numeric(derive("P_o")["V"], params, Q, QD)
    q, qdot = np.array([0.3, -0.2, 0.7, 1.0, -1.0]), np.array([0.1, 0.2, 0.9, 1.0, 2.0])
    paper_m, paper_v = model.printed_mass_matrix(q), model.printed_velocity_forces(q, qdot)
    assert _numerically_differing(paper_m, model.mass_matrix(q)) == {(1, 3), (3, 1), (2, 3), (3, 2)}
    assert _numerically_differing(paper_v, model.velocity_forces(q, qdot)) == {(1,), (2,)}
    assert _numerically_differing(paper_m, mass_po(q)) == {(2, 3), (3, 3)}
    assert _numerically_differing(paper_v, forces_po(q, qdot).ravel()) == set()


@PLATFORMS
def test_constraint_matrix_matches_derived(params):
    model = PaperModel(params)
    constraint = _numeric(derive("P_c")["A"], params, Q)
    for q, _ in _random_states(3):
        np.testing.assert_allclose(model.constraint_matrix(q), constraint(q), atol=1e-12)


@PLATFORMS
def test_state_derivative_matches_lagrange_multiplier_solution(params):
    """A second algorithm: solve M q_dd + V + A^T lambda = E tau with A q_dd + A_dot q_dot = 0."""
    model = PaperModel(params)
    mass = _numeric(derive("P_c")["M"], params, Q)
    forces = _numeric(derive("P_c")["V"], params, Q, QD)
    rng = np.random.default_rng(4)
    for q, _ in _random_states(4, count=10):
        nu, tau = rng.normal(size=2), rng.normal(size=2)
        qdot = model.null_space_basis(q) @ nu
        a = model.constraint_matrix(q)
        kkt = np.block([[mass(q), a.T], [a, np.zeros((3, 3))]])
        rhs = np.concatenate(
            [
                model.input_matrix() @ tau - forces(q, qdot).ravel(),
                -model.constraint_matrix_derivative_times_velocity(q, qdot),
            ]
        )
        qddot = np.linalg.solve(kkt, rhs)[:5]
        nudot = model.state_derivative(np.concatenate([q, nu]), tau)[5:]
        reduced = model.null_space_basis(q) @ nudot
        reduced += model.null_space_basis_derivative(q, qdot) @ nu
        np.testing.assert_allclose(reduced, qddot, atol=1e-12)


def test_input_matrix_gives_identity_s_transpose_e():
    model = PaperModel()
    for q, _ in _random_states(5, count=5):
        np.testing.assert_array_equal(model.null_space_basis(q).T @ model.input_matrix(), np.eye(2))


# ---------------------------------------------------------------------------------------------
# Kinematics: null space, Lie brackets, holonomic constraint
# ---------------------------------------------------------------------------------------------
def _central_difference(function, q: np.ndarray, direction: np.ndarray, h: float = 1e-6):
    return (function(q + h * direction) - function(q - h * direction)) / (2.0 * h)


@PLATFORMS
def test_null_space_annihilates_constraints(params):
    model = PaperModel(params)
    for q, _ in _random_states(6):
        basis = model.null_space_basis(q)
        np.testing.assert_allclose(model.constraint_matrix(q) @ basis, 0.0, atol=1e-12)
        assert np.linalg.matrix_rank(basis) == 2


@PLATFORMS
def test_time_derivatives_match_finite_differences(params):
    model = PaperModel(params)
    rp = np.array([0.4, -0.1])
    for q, qdot in _random_states(7):
        np.testing.assert_allclose(
            model.null_space_basis_derivative(q, qdot),
            _central_difference(model.null_space_basis, q, qdot),
            atol=1e-8,
        )
        np.testing.assert_allclose(
            model.constraint_matrix_derivative_times_velocity(q, qdot),
            _central_difference(model.constraint_matrix, q, qdot) @ qdot,
            atol=1e-8,
        )
        np.testing.assert_allclose(
            model.decoupling_matrix_derivative(q, qdot, rp),
            _central_difference(lambda p: model.decoupling_matrix(p, rp), q, qdot),
            atol=1e-8,
        )


def test_lie_bracket_convention():
    bracket = lie_bracket(lambda q: np.array([1.0, 0.0]), lambda q: np.array([0.0, q[0]]), [2, 3])
    np.testing.assert_allclose(bracket, [0.0, 1.0], atol=1e-9)  # (dg/dq) f - (df/dq) g


@PLATFORMS
def test_printed_lie_brackets_match_numerical_lie_brackets(params):
    model = PaperModel(params)

    def s1(q):
        return model.null_space_basis(q)[:, 0]

    def s2(q):
        return model.null_space_basis(q)[:, 1]

    for q, _ in _random_states(8, count=10):
        np.testing.assert_allclose(lie_bracket(s1, s2, q), model.lie_bracket_s3(q), atol=1e-8)
        np.testing.assert_allclose(
            model.lie_bracket(s1, model.lie_bracket_s3, q), model.lie_bracket_s4(q), atol=1e-8
        )


@PLATFORMS
def test_accessibility_distribution_has_rank_four_and_one_integrable_constraint(params):
    model = PaperModel(params)
    c = params.c
    expected = np.array([0.0, 0.0, 1.0, -c, c]) / math.sqrt(1.0 + 2.0 * c**2)
    for q, _ in _random_states(9, count=10):
        distribution = model.accessibility_distribution(q)
        assert np.linalg.matrix_rank(distribution, tol=1e-10) == 4
        annihilator = np.linalg.svd(distribution.T)[2][-1]
        np.testing.assert_allclose(abs(annihilator @ expected), 1.0, atol=1e-12)
        columns = [distribution[:, i] for i in range(4)]
        fields = [lambda p, i=i: model.accessibility_distribution(p)[:, i] for i in range(4)]
        for i in range(4):
            for j in range(i + 1, 4):
                bracket = lie_bracket(fields[i], fields[j], q)
                assert np.linalg.matrix_rank(np.column_stack([*columns, bracket]), tol=1e-7) == 4


@PLATFORMS
def test_holonomic_constraint_is_conserved_along_admissible_motion(params):
    model = PaperModel(params)
    rng = np.random.default_rng(10)
    amplitude, frequency, phase = rng.normal(size=(3, 2, 3))

    def nu(time):
        return np.sum(amplitude * np.sin(np.abs(frequency) * time + phase), axis=1)

    q0 = rng.uniform(-1.0, 1.0, 5)
    solution = solve_ivp(
        lambda time, q: model.null_space_basis(q) @ nu(time),
        (0.0, 5.0),
        q0,
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    assert solution.success
    start = model.holonomic_constraint(q0)
    for time in np.linspace(0.0, 5.0, 51):
        q = solution.sol(time)
        assert model.holonomic_constraint(q) == pytest.approx(start, abs=1e-9)
        qdot = model.null_space_basis(q) @ nu(time)
        np.testing.assert_allclose(model.constraint_matrix(q) @ qdot, 0.0, atol=1e-12)
    assert np.ptp(solution.y[2]) > 0.1  # the platform did turn


# ---------------------------------------------------------------------------------------------
# Output, decoupling and the linearizing law
# ---------------------------------------------------------------------------------------------
@PLATFORMS
def test_decoupling_matrix_is_output_jacobian_times_null_space(params):
    model = PaperModel(params)
    rng = np.random.default_rng(11)
    for q, _ in _random_states(11, count=10):
        rp = rng.uniform(-0.5, 0.5, 2)
        jacobian = np.column_stack(
            [
                _central_difference(lambda p, rp=rp: model.reference_output(p, rp), q, e)
                for e in np.eye(5)
            ]
        )
        np.testing.assert_allclose(model.output_jacobian(q, rp), jacobian, atol=1e-9)
        np.testing.assert_allclose(
            model.decoupling_matrix(q, rp), jacobian @ model.null_space_basis(q), atol=1e-9
        )


@PLATFORMS
def test_decoupling_determinant_closed_form_is_independent_of_heading(params):
    model = PaperModel(params)
    rp = np.array([0.35, 0.12])
    closed = -(params.wheel_radius**2) * (params.com_offset + rp[0]) / (2 * params.half_track)
    assert model.decoupling_determinant(rp) == pytest.approx(closed, rel=1e-14)
    for phi in np.linspace(-math.pi, math.pi, 13):
        q = np.array([0.5, -0.3, phi, 0.2, 0.1])
        assert np.linalg.det(model.decoupling_matrix(q, rp)) == pytest.approx(closed, rel=1e-12)


@PLATFORMS
def test_linearizing_torque_gives_output_acceleration_v(params):
    model = PaperModel(params)
    rp = model.planar2_reference_point(params.flange_xy, 0.3, 0.3, -math.pi / 4, math.pi / 2)
    gain, omega = np.array([0.4, -0.3]), 1.7

    def v(time):
        return gain * np.array([math.cos(omega * time), math.sin(omega * time)])

    def rhs(time, state):
        tau = model.linearizing_torque(state[:5], state[5:], v(time), rp)
        return model.state_derivative(state, tau)

    x0 = np.array([0.2, -0.1, 0.4, 0.0, 0.0, 1.5, -0.5])
    y0 = model.reference_output(x0[:5], rp)
    ydot0 = model.decoupling_matrix(x0[:5], rp) @ x0[5:]
    solution = solve_ivp(rhs, (0.0, 2.0), x0, rtol=1e-12, atol=1e-12, dense_output=True)
    assert solution.success
    for time in np.linspace(0.0, 2.0, 21):
        state = solution.sol(time)
        q, nu = state[:5], state[5:]
        tau = model.linearizing_torque(q, nu, v(time), rp)
        nudot = model.state_derivative(state, tau)[5:]
        qdot = model.null_space_basis(q) @ nu
        yddot = model.decoupling_matrix(q, rp) @ nudot
        yddot += model.decoupling_matrix_derivative(q, qdot, rp) @ nu
        np.testing.assert_allclose(yddot, v(time), atol=1e-8)
        double_integral = (
            gain
            * np.array([(1 - math.cos(omega * time)), time * omega - math.sin(omega * time)])
            / omega**2
        )
        np.testing.assert_allclose(
            model.reference_output(q, rp), y0 + ydot0 * time + double_integral, atol=1e-8
        )
        np.testing.assert_allclose(model.constraint_matrix(q) @ qdot, 0.0, atol=1e-12)


def test_state_derivative_satisfies_constraints():
    model = PaperModel()
    rng = np.random.default_rng(12)
    for q, _ in _random_states(12, count=10):
        state = np.concatenate([q, rng.normal(size=2)])
        qdot = model.state_derivative(state, rng.normal(size=2))[:5]
        np.testing.assert_allclose(model.constraint_matrix(q) @ qdot, 0.0, atol=1e-12)


def test_planar2_reference_point_for_labmate():
    rp = PaperModel().planar2_reference_point((0.20, 0.0), 0.3, 0.3, -math.pi / 4, math.pi / 2)
    np.testing.assert_allclose(rp, [0.2 + 0.3 * math.sqrt(2.0), 0.0], atol=1e-15)


def test_planar2_manipulability_is_jacobian_determinant():
    for theta1, theta2 in [(-0.8, 1.5707963), (0.3, 0.2), (1.0, -2.5), (0.0, 0.0)]:
        link1, link2 = 0.3, 0.25
        jacobian = np.array(
            [
                [
                    -link1 * math.sin(theta1) - link2 * math.sin(theta1 + theta2),
                    -link2 * math.sin(theta1 + theta2),
                ],
                [
                    link1 * math.cos(theta1) + link2 * math.cos(theta1 + theta2),
                    link2 * math.cos(theta1 + theta2),
                ],
            ]
        )
        assert planar2_manipulability(link1, link2, theta2) == pytest.approx(
            math.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)), abs=1e-12
        )


# ---------------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------------
def test_reference_point_on_wheel_axis_raises_singularity_error():
    model = PaperModel()
    on_axis = (-LABMATE.com_offset, 0.1)
    with pytest.raises(SingularityError, match=r"x_r\^c = -d.*move P_r off the wheel axis"):
        model.require_nonsingular_decoupling(on_axis)
    with pytest.raises(SingularityError, match="-0.1"):
        model.linearizing_torque(np.zeros(5), np.zeros(2), np.zeros(2), on_axis)
    model.require_nonsingular_decoupling((-LABMATE.com_offset + 1e-3, 0.0))


@pytest.mark.parametrize(
    "call",
    [
        lambda m: m.constraint_matrix(np.zeros(4)),
        lambda m: m.null_space_basis([0, 0, math.nan, 0, 0]),
        lambda m: m.null_space_basis_derivative(np.zeros(5), np.zeros((5, 1))),
        lambda m: m.mass_matrix("abc"),
        lambda m: m.velocity_forces(np.zeros(5), None),
        lambda m: m.printed_lagrange_residuals(
            np.zeros(5), np.zeros(5), np.zeros(5), [0, 0], [0, 0]
        ),
        lambda m: m.state_derivative(np.zeros(5), np.zeros(2)),
        lambda m: m.reference_output(np.zeros(5), [0.1, 0.2, 0.3]),
        lambda m: m.decoupling_determinant([math.inf, 0.0]),
        lambda m: m.linearizing_torque(np.zeros(5), np.zeros(2), [0.0], (0.3, 0.0)),
        lambda m: m.require_nonsingular_decoupling((0.3, 0.0), tol=-1.0),
        lambda m: m.lie_bracket(1.0, np.cos, [0.0]),
        lambda m: m.lie_bracket(np.sin, np.cos, [0.0], eps=0.0),
        lambda m: m.lie_bracket(np.sin, np.cos, "ab"),
        lambda m: m.lie_bracket(np.sin, np.cos, ["a"]),
        lambda m: m.lie_bracket(lambda q: q[:1], lambda q: q, [0.0, 1.0]),
        lambda m: m.planar2_reference_point((0.2,), 0.3, 0.3, 0.0, 1.0),
        lambda m: m.planar2_reference_point((0.2, 0.0), -0.3, 0.3, 0.0, 1.0),
        lambda m: m.planar2_manipulability(0.3, 0.3, math.nan),
        lambda m: PaperModel(params="LABMATE"),
    ],
)
def test_bad_input_raises_parameter_error(call):
    with pytest.raises(ParameterError):
        call(PaperModel())
