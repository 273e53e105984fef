"""Two carrying robots kept apart: the partner as a moving obstacle, its distances and rates,
MuJoCo's robot-robot contacts, the flags and the exit status."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_close
from test_cli import assert_one_line_error, run

from locoman.applications.carry.avoiding import closest_feasible
from locoman.applications.carry.clearance import PairClearance
from locoman.applications.carry.metrics import collision_flags
from locoman.applications.carry.report import carry_summary
from locoman.applications.carry.run import run_carry
from locoman.applications.carry.scenario import CarryScenario, build_carry
from locoman.applications.carry.world import CarriedObject, CarryWorld, Grip
from locoman.control.qp.limits.collision_limit import CollisionLimit
from locoman.control.qp.settings import CollisionSettings
from locoman.control.qp.state import WholeBodyState
from locoman.model.collision import OBSTACLE, PARTNER, CollisionModel
from locoman.model.obstacles import Obstacle
from locoman.model.partner_geometry import PartnerGeometry
from locoman.model.reference import reference_point
from locoman.model.robot import load_robot
from locoman.sim.plants.mujoco_model import ContactSettings

HALF = 0.38  # the LABMATE's body is 0.76 m square


@pytest.fixture(scope="module")
def robots():
    """Two PUMA robots, two models (never shared)."""
    return load_robot("puma"), load_robot("puma")


def _theta(robot, x, y, phi, arm=None):
    theta = np.zeros(robot.model.nv)
    theta[:3] = x, y, phi
    theta[robot.arm_v] = reference_point(robot).arm_configuration if arm is None else arm
    return theta


def _base_distance(robots, thetas) -> float:
    """The distance between the two base boxes (Coal, through the partner's geometry)."""
    partner = PartnerGeometry(robots[1])
    partner.update_coordinates(thetas[1], np.zeros(robots[1].model.nv))
    model = CollisionModel(robots[0], self_collision=False, partners=(partner,))
    data = robots[0].model.createData()
    pin.forwardKinematics(robots[0].model, data, robots[0].coordinates.to_configuration(thetas[0]))
    model.place(data)
    objects = model.geometry.geometryObjects
    for position, pair in enumerate(model.pairs):
        if objects[pair.first].name == "base_link_0" and objects[pair.second].name.endswith(
            "/base_link_0"
        ):
            return model.distance(position).min_distance
    raise AssertionError("no base-base pair")


@pytest.mark.parametrize("gap", [0.3, 0.02])
def test_partner_base_distance_is_the_closed_form(robots, gap):
    """Face to face: D - 2 h; the partner turned 45 deg, its corner towards the face:
    D - h - h sqrt(2)."""
    d = 2 * HALF + gap
    thetas = [_theta(robots[0], 0.0, 0.0, 0.0), _theta(robots[1], d, 0.0, math.pi)]
    assert_close(_base_distance(robots, thetas), gap, 1e-9, "faces")
    d = HALF + HALF * math.sqrt(2.0) + gap
    thetas[1] = _theta(robots[1], d, 0.0, math.pi / 4)
    assert_close(_base_distance(robots, thetas), gap, 1e-9, "corner")


def test_the_bounded_search_finds_the_minimum_of_every_pair(robots, rng):
    """PairClearance measures pairs in the order of their lower bounds and skips the rest:
    its minimum and witness points equal those of every pair measured (Coal on all pairs),
    at random poses from far apart to overlapping, with an obstacle in the world."""
    pillar = Obstacle("cylinder", (0.6, 0.0, 0.5), (0.1, 1.0))
    clearance = PairClearance(robots, (pillar,))
    for _ in range(25):
        thetas = [
            _theta(r, *rng.uniform([-0.4, -0.6, -np.pi], [0.4, 0.6, np.pi]) + (i * 1.2, 0, 0),
                   rng.uniform(-1.0, 1.0, len(r.arm_v)))
            for i, r in enumerate(robots)
        ]  # fmt: skip
        found = clearance.distances(thetas)
        points = clearance.closest_points(thetas)
        every = {PARTNER: [], OBSTACLE: []}
        for model, robot, theta in zip(clearance.models, robots, thetas, strict=True):
            data = robot.model.createData()
            pin.forwardKinematics(robot.model, data, robot.coordinates.to_configuration(theta))
            model.place(data)
            pin.computeDistances(model.geometry, model.data)
            for pair in model.pairs:
                result = model.data.distanceResults[pair.index]
                every[pair.kind].append((result.min_distance, result, model is clearance.models[0]))
        partner = min(every[PARTNER], key=lambda item: item[0])
        assert found[0] == partner[0]
        assert found[1] == min(item[0] for item in every[OBSTACLE])
        assert_close(points[0], np.array(partner[1].getNearestPoint1()), 1e-12, "on the master")
        assert_close(points[1], np.array(partner[1].getNearestPoint2()), 1e-12, "on the slave")


def test_partner_point_velocity_is_the_finite_difference(robots):
    """The velocity of a body point of the partner's forearm against the motion of that point
    over a short step of pin.integrate (platform turning and driving, arm moving)."""
    partner = PartnerGeometry(robots[1])
    model = robots[1].model
    rng = np.random.default_rng(3)
    q = robots[1].coordinates.to_configuration(_theta(robots[1], 0.4, -0.2, 0.7))
    v = rng.normal(size=model.nv)
    index = [o.name for o in partner.objects].index("puma/puma_link_3_0")
    partner.update(q, v)
    point = partner.placement(index).act(np.array([0.05, 0.02, 0.1]))
    local = partner.placement(index).actInv(point)
    h = 1e-6
    partner_later = PartnerGeometry(robots[1])
    partner_later.update(pin.integrate(model, q, v * h), v)
    moved = partner_later.placement(index).act(local)
    partner.update(q, v)
    assert_close(partner.point_velocity(index, point), (moved - point) / h, 1e-5, "p dot")


def test_limit_rate_follows_the_moving_partner(robots):
    """d_dot of a robot-partner row (our robot at rest, the partner driving and turning)
    against a finite difference of Coal's distance as the partner moves."""
    ours, theirs = robots
    reference = reference_point(ours)
    state = WholeBodyState(ours, reference.position_platform)
    partner = PartnerGeometry(theirs)
    collisions = CollisionModel(ours, self_collision=False, partners=(partner,))
    limit = CollisionLimit(state, collisions, CollisionSettings(influence=0.5))
    q_ours = ours.coordinates.to_configuration(_theta(ours, 0.0, 0.0, 0.0))
    theta = _theta(theirs, 2 * HALF + 0.2, 0.1, math.pi - 0.3)
    q_theirs = theirs.coordinates.to_configuration(theta)
    v = np.zeros(theirs.model.nv)
    v[0], v[2] = 0.3, 0.4  # forwards (towards us) and turning, base frame

    def closest(q):
        partner.update(q, v)
        state.update(q_ours, np.zeros(ours.model.nv))
        collisions.place(state.data)
        best = min(range(len(collisions.pairs)), key=lambda p: collisions.distance(p).min_distance)
        return best, collisions.distance(best)

    h = 1e-6
    later = closest(pin.integrate(theirs.model, q_theirs, v * h))[1].min_distance
    position, now = closest(q_theirs)  # Coal's result is overwritten by the next call
    assert collisions.pairs[position].kind == PARTNER
    rate, _, _ = limit.pair_terms(state, position, now)
    assert abs(rate) > 0.05, "the partner's motion changes the distance"
    assert_close(rate, (later - now.min_distance) / h, 1e-4 * abs(rate), "d dot")


@pytest.mark.parametrize("gap", [0.003, -0.003])
def test_mujoco_reports_robot_contact_exactly_when_coal_touches(robots, gap):
    """Two robots face to face, base boxes ``gap`` apart: MuJoCo's robot-robot contact
    appears when Coal's distance is <= 0 (tolerance 3 mm either side of 0)."""
    d = 2 * HALF + gap
    thetas = [_theta(robots[0], 0.0, 0.0, 0.0), _theta(robots[1], d, 0.0, math.pi)]
    world = CarryWorld(robots, CarriedObject(length=0.5), Grip(), ContactSettings(), 0.01)
    world.reset(thetas)
    world.contacts.reset()
    world.contacts.advance(world.model, world.data)
    coal_gap, _ = PairClearance(robots).distances(thetas)
    assert_close(coal_gap, gap, 1e-6, "Coal")
    touching = world.contacts.metrics()["mujoco_robot_contact_steps"] > 0
    assert touching == (coal_gap <= 0.0), (coal_gap, world.data.ncon)
    if touching:
        assert_close(world.contacts.robot_deepest, -gap, 1e-4, "depth")


def test_robot_geoms_touch_neither_the_floor_nor_their_own_robot(robots):
    """The collision geoms' bits: a geom of one robot collides with the other robot's and
    with obstacles only."""
    world = CarryWorld(robots, CarriedObject(), Grip(), ContactSettings(), 0.01)
    model = world.model
    names = [model.geom(g).name for g in range(model.ngeom)]
    mine = [g for g, n in enumerate(names) if n.startswith("master/robot_collision")]
    theirs = [g for g, n in enumerate(names) if n.startswith("slave/robot_collision")]
    others = [g for g in range(model.ngeom) if g not in mine + theirs]

    def collide(a, b):
        return bool(model.geom_contype[a] & model.geom_conaffinity[b]) or bool(
            model.geom_contype[b] & model.geom_conaffinity[a]
        )

    assert len(mine) == len(robots[0].collision_model.geometryObjects)
    assert all(collide(a, b) for a in mine for b in theirs)
    assert not any(collide(a, b) for a in mine for b in mine + others)


def test_collision_flags_name_both_witnesses():
    values = {
        "collision_count": 4, "min_robot_distance_m": -0.01, "min_obstacle_distance_m": None,
        "mujoco_robot_contact_steps": 12, "mujoco_robot_max_penetration_m": 0.004,
        "mujoco_obstacle_contact_steps": 0,
    }  # fmt: skip
    flags = collision_flags(values)
    assert len(flags) == 2
    assert "robot-robot -0.01 m" in flags[0] and "12 physics step" in flags[1]
    assert collision_flags({**values, "collision_count": 0, "mujoco_robot_contact_steps": 0}) == []


def test_cli_flags_a_carry_that_hits_an_obstacle(capsys, tmp_path):
    """The paper's law does not know obstacles: a box sliding into the master is hit, flagged
    by both witnesses (exit 3)."""
    out = tmp_path / "carry"
    box = "box:1.3,0,0.1,0.2,0.2,0.2@-0.8,0"
    code, _, err = run(capsys, "carry", "--path", "curve", "--duration", "1.5", "--no-html",
                       "--obstacle", box, "--out", str(out))  # fmt: skip
    assert code == 3, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["collision_count"] > 0 and metrics["min_obstacle_distance_m"] < 0.0
    assert metrics["mujoco_obstacle_contact_steps"] > 0, metrics
    assert metrics["min_robot_distance_m"] > 0.1
    assert "touched each other or an obstacle" in err


def test_qp_refuses_an_obstacle_inside_its_margin_at_the_start(capsys, tmp_path):
    out = tmp_path / "carry"
    code, _, err = run(capsys, "carry", "--controller", "qp", "--obstacle",
                       "sphere:0.43,0,0.2,0.02", "--out", str(out))  # fmt: skip
    assert_one_line_error(code, err, "inside the QP margin")
    assert not out.exists()


PASSING = {
    "touching": (1.25, {"trajectory": "curve", "speed": 0.3, "duration": 14.0}),
    "bases": (1.0, {"trajectory": "curve", "speed": 0.2, "duration": 20.0}),
}
"""On the curve the bar turns and the slave swings towards the master.  touching: with a
1.25 m bar at 0.3 m/s (the bar turns by about 90 deg) the slave's wrist runs onto the
master's platform, beside its axle (across its heading); bases: with a 1.0 m bar at
0.2 m/s the two platforms pass each other a few centimetres apart."""


def _passing(name: str, controller: str) -> dict:
    length, changes = PASSING[name]
    scenario = CarryScenario(obj=CarriedObject(length=length)).varied(**changes)
    scenario = scenario.varied(controller=replace(scenario.scenario.controller, kind=controller))
    parts = build_carry(scenario)
    return carry_summary(parts, run_carry(parts))


@pytest.mark.slow
def test_the_paper_law_lets_the_robots_touch():
    """Both witnesses see it, and the run is flagged."""
    values = _passing("touching", "paper")
    assert values["collision_count"] > 0 and values["min_robot_distance_m"] <= 0.0, values
    assert values["mujoco_robot_contact_steps"] > 0
    assert any("touched each other" in flag for flag in values["flags"])


@pytest.mark.slow
def test_the_collision_limit_keeps_passing_bases_its_margin_apart():
    """The paper's law brings the bases inside the margin; through the collision limit they
    stay at least the margin apart, less 1 mm (torques held over a period), no contact,
    no flag."""
    paper, limited = _passing("bases", "paper"), _passing("bases", "qp")
    margin = limited["obstacle_margin_m"]
    assert paper["min_robot_distance_m"] < margin and paper["time_within_margin_s"] > 0.5, paper
    assert limited["min_robot_distance_m"] >= margin - 1e-3, limited
    assert limited["mujoco_robot_contact_steps"] == 0 and limited["collision_count"] == 0
    assert limited["collision_limit_steps"] > 0 and limited["flags"] == [], limited


def test_closest_feasible_is_the_qp_solution(rng):
    """The enumerated 2-variable QP against qpsolvers' DAQP on random well-scaled problems
    (feasible by construction), and None where two rows contradict each other."""
    from qpsolvers import solve_qp

    for _ in range(50):
        half = rng.normal(size=(2, 2))
        mass = half @ half.T + 0.5 * np.eye(2)
        nominal = rng.normal(size=2)
        matrix = rng.normal(size=(4, 2))
        lower = matrix @ rng.normal(size=2) - rng.uniform(0.0, 0.5, size=4)
        ours = closest_feasible(mass, nominal, matrix, lower)
        theirs = solve_qp(mass, -mass @ nominal, -matrix, -lower, solver="daqp")
        assert_close(ours, theirs, 1e-7, "x")
    rows = np.array([[1.0, -1.0], [-1.0, 1.0]])
    assert closest_feasible(np.eye(2), np.zeros(2), rows, np.array([1.0, 1.0])) is None
