"""Tests of the generated robot descriptions against independent truth.

Truth here is: the DH table and link data as published (typed in below, not read
from locoman.model.puma), closed-form kinematics and rigid-body formulas, and MuJoCo's
own URDF parser as a second implementation.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import coal
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from locoman.errors import ModelError, OutputError
from locoman.model.inertia import check_model_inertias, check_urdf_inertials
from locoman.model.parameters import LABMATE
from locoman.model.puma import PUMA560
from locoman.model.urdf_generation import (
    generate_all,
    mounted_tree,
    platform_tree,
    puma_tree,
    urdf_path,
    urdf_text,
    write_urdf,
)

SHIPPED = (
    "labmate.urdf",
    "puma.urdf",
    "planar2.urdf",
    "labmate_puma.urdf",
    "labmate_planar2.urdf",
)
DEG = math.pi / 180.0

# PUMA 560, standard DH (Corke's Robotics Toolbox puma560 without its pedestal).
PUMA_A = (0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0)
PUMA_D = (0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0)
PUMA_ALPHA = tuple(x * DEG for x in (90, 0, -90, 90, -90, 0))
PUMA_COM = ((0, 0, 0), (-0.3638, 0.006, 0.2275), (-0.0203, -0.0141, 0.070), (0, 0.019, 0),
            (0, 0, 0), (0, 0, 0.032))  # fmt: skip
PUMA_MASS_2_TO_6 = (17.4, 4.8, 0.82, 0.34, 0.09)
PUMA_QLIM = ((-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266))


def dh(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Standard DH: R_z(theta) T_z(d) T_x(a) R_x(alpha)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def translation_z(z: float) -> np.ndarray:
    out = np.eye(4)
    out[2, 3] = z
    return out


def configuration(model: pin.Model, angles: dict[str, float]) -> np.ndarray:
    """Return q with the named joints at the given angles, the others at neutral."""
    q = pin.neutral(model)
    for name, angle in angles.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:
            q[joint.idx_q : joint.idx_q + 2] = (math.cos(angle), math.sin(angle))
        else:
            q[joint.idx_q] = angle
    return q


def random_angles(model: pin.Model, rng: np.random.Generator) -> dict[str, float]:
    """Return random angles within the limits of every 1-dof joint of ``model``."""
    angles = {}
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nv != 1:
            continue
        if joint.nq == 2:  # continuous: q = (cos, sin), no limits
            angles[model.names[j]] = rng.uniform(-math.pi, math.pi)
            continue
        lo = max(model.lowerPositionLimit[joint.idx_q], -math.pi)
        hi = min(model.upperPositionLimit[joint.idx_q], math.pi)
        angles[model.names[j]] = rng.uniform(lo, hi)
    return angles


def frame_placement(model: pin.Model, q: np.ndarray, name: str) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    assert model.existFrame(name), name
    return data.oMf[model.getFrameId(name)].homogeneous


def parse(name: str) -> ET.Element:
    return ET.parse(urdf_path(name)).getroot()


# Files -------------------------------------------------------------------------------------


def test_generation_reproduces_the_shipped_files(tmp_path):
    paths = generate_all(tmp_path)
    assert [p.name for p in paths] == list(SHIPPED)
    for path in paths:
        shipped = urdf_path(path.name).read_bytes()
        assert path.read_bytes() == shipped, f"{path.name} is stale: run scripts/generate_urdfs.py"
    again = generate_all(tmp_path)
    assert [p.read_bytes() for p in again] == [urdf_path(n).read_bytes() for n in SHIPPED]
    assert sorted(os.listdir(tmp_path)) == sorted(SHIPPED), "temporary files left behind"


def test_script_writes_the_same_files(tmp_path):
    script = Path(__file__).resolve().parent.parent / "scripts" / "generate_urdfs.py"
    subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], check=True)
    for name in SHIPPED:
        assert (tmp_path / name).read_bytes() == urdf_path(name).read_bytes()


def test_unwritable_destination_raises_output_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OutputError, match="cannot write"):
        write_urdf(puma_tree(), blocker / "puma.urdf")


@pytest.mark.parametrize("name", SHIPPED)
def test_file_says_it_is_generated_and_assumed(name):
    text = urdf_path(name).read_text()
    head = text.split("<robot", 1)[0]
    assert text.startswith('<?xml version="1.0"?>\n<!--')
    assert "scripts/generate_urdfs.py" in head and "assumptions" in head


def test_urdf_path_lists_the_available_files():
    assert urdf_path("labmate.urdf").is_file()
    with pytest.raises(ModelError, match=r"no robot description 'nope\.urdf'.*labmate_puma\.urdf"):
        urdf_path("nope.urdf")


@pytest.mark.parametrize("name", SHIPPED)
def test_loads_in_pinocchio_and_mujoco_with_valid_inertials(name):
    path = str(urdf_path(name))
    check_urdf_inertials(path)
    fixed = pin.buildModelFromUrdf(path)
    check_model_inertias(fixed, path)
    check_model_inertias(pin.buildModelFromUrdf(path, pin.JointModelPlanar()), path)
    engine = mujoco.MjModel.from_xml_path(path)
    assert engine.nv == fixed.nv
    # Both parsers drop the fixed root's mass; the moving mass must agree.
    assert engine.body_mass.sum() == pytest.approx(pin.computeTotalMass(fixed), rel=1e-12)


@pytest.mark.parametrize("name", SHIPPED)
def test_mass_matrix_matches_mujoco(name):
    path = str(urdf_path(name))
    model = pin.buildModelFromUrdf(path)
    engine = mujoco.MjModel.from_xml_path(path)
    rng = np.random.default_rng(7)
    for _ in range(3):
        angles = random_angles(model, rng)
        mass = pin.crba(model, model.createData(), configuration(model, angles))
        mass = np.triu(mass) + np.triu(mass, 1).T
        state = mujoco.MjData(engine)
        for joint, angle in angles.items():
            state.qpos[engine.joint(joint).qposadr[0]] = angle
        mujoco.mj_forward(engine, state)
        full = np.zeros((engine.nv, engine.nv))
        mujoco.mj_fullM(engine, state, full)
        order = [engine.joint(model.names[j]).dofadr[0] for j in range(1, model.njoints)]
        np.testing.assert_allclose(mass, full[np.ix_(order, order)], atol=1e-12)


@pytest.mark.parametrize("name", SHIPPED)
def test_structure_names_geometry_and_materials(name):
    root = parse(name)
    links = [link.get("name") for link in root.iter("link")]
    joints = [joint.get("name") for joint in root.iter("joint")]
    assert len(set(links)) == len(links) and len(set(joints)) == len(joints)
    assert not set(links) & set(joints), "a joint and a link share a name"
    assert {j.get("type") for j in root.iter("joint")} <= {"fixed", "revolute", "continuous"}
    assert not list(root.iter("mesh"))
    colours = {m.get("name"): m.find("color").get("rgba") for m in root.findall("material")}
    for link in root.iter("link"):
        visuals, collisions = link.findall("visual"), link.findall("collision")
        assert len(visuals) == len(collisions), link.get("name")
        for element in visuals + collisions:
            (shape,) = list(element.find("geometry"))
            assert shape.tag in {"box", "cylinder", "sphere"}
        for visual in visuals:
            assert visual.find("material").get("name") in colours
        if visuals:
            assert link.find("inertial") is not None, f"{link.get('name')} has shape, no mass"


def test_parts_have_distinct_colours():
    root = parse("labmate_puma.urdf")
    colours = {m.get("name"): m.find("color").get("rgba") for m in root.findall("material")}

    def colour(link: str) -> str:
        element = next(e for e in root.iter("link") if e.get("name") == link)
        return colours[element.find("visual/material").get("name")]

    parts = ("base_link", "right_wheel", "caster_front_left", "puma_base", "puma_link_2")
    assert len({colour(p) for p in parts}) == len(parts)


def test_names_shared_by_a_link_and_a_joint_are_refused():
    robot = mounted_tree(platform_tree(), puma_tree(), "clash")
    next(j for j in robot.iter("joint") if j.get("name") == "puma_joint_1").set("name", "tool")
    with pytest.raises(ModelError, match="both a link and a joint"):
        urdf_text(robot)
    with pytest.raises(ModelError, match="repeated link names"):
        urdf_text(mounted_tree(platform_tree(), platform_tree(), "twice"))


# PUMA -----------------------------------------------------------------------------------


def puma_dh_frames(q: np.ndarray) -> list[np.ndarray]:
    """Return DH frames 0..6 in the arm's root frame, by the product of DH matrices."""
    frames = [translation_z(PUMA560.column_height)]
    for a, alpha, d, theta in zip(PUMA_A, PUMA_ALPHA, PUMA_D, q, strict=True):
        frames.append(frames[-1] @ dh(a, alpha, d, theta))
    return frames


def test_puma_frames_are_the_dh_product():
    model = pin.buildModelFromUrdf(str(urdf_path("puma.urdf")))
    rng = np.random.default_rng(1)
    for _ in range(20):
        angles = random_angles(model, rng)
        q = configuration(model, angles)
        theta = [angles[f"puma_joint_{i}"] for i in range(1, 7)]
        frames = puma_dh_frames(theta)
        for i in range(1, 7):
            # URDF link i is DH frame i-1 turned by theta_i about z_{i-1}.
            expected = frames[i - 1] @ dh(0.0, 0.0, 0.0, theta[i - 1])
            got = frame_placement(model, q, f"puma_link_{i}")
            np.testing.assert_allclose(got, expected, atol=1e-12, err_msg=f"puma_link_{i}")
        np.testing.assert_allclose(frame_placement(model, q, "wrist_center"), frames[4], atol=1e-12)
        tool = frames[6] @ translation_z(PUMA560.tool_offset)
        np.testing.assert_allclose(frame_placement(model, q, "tool"), tool, atol=1e-12)


def test_puma_zero_pose_in_closed_form():
    model = pin.buildModelFromUrdf(str(urdf_path("puma.urdf")))
    wrist = frame_placement(model, pin.neutral(model), "wrist_center")[:3, 3]
    # q = 0: upper arm along x0, shoulder offset d3 along z1 = -y0, forearm up z0.
    expected = (0.4318 + 0.0203, -0.15005, PUMA560.column_height + 0.4318)
    np.testing.assert_allclose(wrist, expected, atol=1e-12)


def test_puma_link_inertials_follow_the_dh_frames():
    model = pin.buildModelFromUrdf(str(urdf_path("puma.urdf")))
    data = model.createData()
    masses = (PUMA560.links[0].mass, *PUMA_MASS_2_TO_6)
    rng = np.random.default_rng(2)
    for _ in range(10):
        angles = random_angles(model, rng)
        pin.forwardKinematics(model, data, configuration(model, angles))
        frames = puma_dh_frames([angles[f"puma_joint_{i}"] for i in range(1, 7)])
        for i in range(1, 7):
            joint = model.getJointId(f"puma_joint_{i}")
            body, placement = model.inertias[joint], data.oMi[joint]
            assert body.mass == pytest.approx(masses[i - 1], rel=1e-14)
            com = frames[i] @ np.array([*PUMA_COM[i - 1], 1.0])
            np.testing.assert_allclose(placement.act(body.lever), com[:3], atol=1e-12)
            rotation = frames[i][:3, :3]
            expected = rotation @ np.diag(PUMA560.links[i - 1].inertia) @ rotation.T
            got = placement.rotation @ body.inertia @ placement.rotation.T
            np.testing.assert_allclose(got, expected, atol=1e-12, err_msg=f"link {i}")


def test_puma_inertia_data_departs_from_the_tables_only_where_documented():
    tabulated = ((0.13, 0.524, 0.539), (0.066, 0.086, 0.0125), (1.8e-3, 1.3e-3, 1.8e-3),
                 (0.3e-3, 0.4e-3, 0.3e-3), (0.15e-3, 0.15e-3, 0.04e-3))  # fmt: skip
    used = [link.inertia for link in PUMA560.links]
    assert used[0][1] == 0.35 and PUMA560.links[0].mass > 0.0
    assert used[1:] == [tabulated[0], (0.066, 0.066, 0.0125), *tabulated[2:]]


def test_wrist_center_lies_on_the_axes_of_joints_4_5_6():
    model = pin.buildModelFromUrdf(str(urdf_path("puma.urdf")))
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = configuration(model, random_angles(model, rng))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        wrist = data.oMf[model.getFrameId("wrist_center")].translation
        for i in (4, 5, 6):
            joint = model.getJointId(f"puma_joint_{i}")
            column = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            axis = column[3:, model.joints[joint].idx_v]
            offset = wrist - data.oMi[joint].translation
            assert np.linalg.norm(axis) == pytest.approx(1.0)
            assert np.linalg.norm(np.cross(axis, offset)) < 1e-12, f"joint {i}"
        # ... and not on the axes of joints 2 and 3.
        for i in (2, 3):
            joint = model.getJointId(f"puma_joint_{i}")
            column = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            axis = column[3:, model.joints[joint].idx_v]
            assert np.linalg.norm(np.cross(axis, wrist - data.oMi[joint].translation)) > 0.1


def test_puma_joint_limits_are_the_toolbox_qlim():
    model = pin.buildModelFromUrdf(str(urdf_path("puma.urdf")))
    expected = np.array(PUMA_QLIM, dtype=float) * DEG
    np.testing.assert_allclose(model.lowerPositionLimit, expected[:, 0], atol=1e-13)
    np.testing.assert_allclose(model.upperPositionLimit, expected[:, 1], atol=1e-13)
    assert np.all(model.effortLimit > 0.0) and np.all(model.velocityLimit > 0.0)


# Planar 2-link arm ----------------------------------------------------------------------


def test_planar2_tool_in_closed_form():
    model = pin.buildModelFromUrdf(str(urdf_path("planar2.urdf")))
    height = frame_placement(model, pin.neutral(model), "tool")[2, 3]
    rng = np.random.default_rng(4)
    for _ in range(20):
        t1, t2 = rng.uniform(-math.pi, math.pi, 2)
        q = configuration(model, {"planar2_joint_1": t1, "planar2_joint_2": t2})
        tool = frame_placement(model, q, "tool")[:3, 3]
        expected = (
            0.30 * math.cos(t1) + 0.30 * math.cos(t1 + t2),
            0.30 * math.sin(t1) + 0.30 * math.sin(t1 + t2),
            height,
        )
        np.testing.assert_allclose(tool, expected, atol=1e-12)


def test_planar2_limits_contain_the_preferred_configuration():
    model = pin.buildModelFromUrdf(str(urdf_path("planar2.urdf")))
    preferred = np.array([-45.0, 90.0]) * DEG
    margin = 60.0 * DEG
    assert np.all(model.lowerPositionLimit < preferred - margin)
    assert np.all(model.upperPositionLimit > preferred + margin)


# Platform -------------------------------------------------------------------------------


def platform_model() -> pin.Model:
    return pin.buildModelFromUrdf(str(urdf_path("labmate.urdf")), pin.JointModelPlanar())


def test_wheels_are_coaxial_at_half_track_and_radius_and_drive_forward():
    p = LABMATE
    model = platform_model()
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    centres = {}
    for joint_name, y in ((p.right_wheel_joint, -p.half_track), (p.left_wheel_joint, p.half_track)):
        joint = model.getJointId(joint_name)
        centres[joint_name] = data.oMi[joint].translation
        np.testing.assert_allclose(
            centres[joint_name], (-p.com_offset, y, p.wheel_radius), atol=1e-15
        )
        column = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
        axis = column[3:, model.joints[joint].idx_v]
        np.testing.assert_allclose(axis, (0.0, 1.0, 0.0), atol=1e-15)
        # Rolling without slip about the contact point: v = w x (centre - contact).
        rolling = np.cross(axis, (0.0, 0.0, p.wheel_radius))
        np.testing.assert_allclose(rolling, (p.wheel_radius, 0.0, 0.0), atol=1e-15)
    between = centres[p.left_wheel_joint] - centres[p.right_wheel_joint]
    assert np.linalg.norm(np.cross(between, (0.0, 1.0, 0.0))) < 1e-15


def test_wheel_collision_cylinder_gives_radius_and_lies_along_the_axle():
    p = LABMATE
    model = platform_model()
    geometry = pin.buildGeomFromUrdf(model, str(urdf_path("labmate.urdf")), pin.COLLISION)
    data, geometry_data = model.createData(), geometry.createData()
    pin.updateGeometryPlacements(model, data, geometry, geometry_data, pin.neutral(model))
    for joint_name in (p.right_wheel_joint, p.left_wheel_joint):
        joint = model.getJointId(joint_name)
        (k,) = [k for k, g in enumerate(geometry.geometryObjects) if g.parentJoint == joint]
        cylinder = geometry.geometryObjects[k].geometry
        assert isinstance(cylinder, coal.Cylinder)
        assert cylinder.radius == pytest.approx(p.wheel_radius, rel=1e-15)
        assert 2.0 * cylinder.halfLength == pytest.approx(p.wheel_thickness, rel=1e-15)
        axis = geometry_data.oMg[k].rotation[:, 2]
        assert abs(axis[1]) == pytest.approx(1.0, abs=1e-14)


def test_wheel_inertial_is_a_solid_disk():
    p = LABMATE
    model = platform_model()
    r, t, m = p.wheel_radius, p.wheel_thickness, p.wheel_mass
    spin, diameter = 0.5 * m * r**2, m * (3.0 * r**2 + t**2) / 12.0
    for joint_name in (p.right_wheel_joint, p.left_wheel_joint):
        body = model.inertias[model.getJointId(joint_name)]
        assert body.mass == pytest.approx(m, rel=1e-14)
        np.testing.assert_allclose(body.lever, 0.0, atol=1e-15)
        np.testing.assert_allclose(body.inertia, np.diag([diameter, spin, diameter]), atol=1e-15)


def test_chassis_centre_of_mass_is_over_pc_and_total_mass_is_right():
    p = LABMATE
    model = platform_model()
    chassis = model.inertias[model.getJointId("root_joint")]
    assert chassis.mass == pytest.approx(p.body_mass + 4.0 * p.caster_mass, rel=1e-14)
    np.testing.assert_allclose(chassis.lever[:2], 0.0, atol=1e-15)
    total = p.body_mass + 4.0 * p.caster_mass + 2.0 * p.wheel_mass
    assert pin.computeTotalMass(model) == pytest.approx(total, rel=1e-14)
    assert p.total_mass == pytest.approx(total, rel=1e-14)


def test_yaw_inertia_about_pc():
    p = LABMATE
    model = platform_model()
    lx, ly, _ = p.body_size
    cx, cy = p.caster_offset
    body = p.body_mass * (lx**2 + ly**2) / 12.0
    casters = 4.0 * (0.4 * p.caster_mass * p.caster_radius**2 + p.caster_mass * (cx**2 + cy**2))
    wheel_diameter = p.wheel_mass * (3.0 * p.wheel_radius**2 + p.wheel_thickness**2) / 12.0
    wheels = 2.0 * (wheel_diameter + p.wheel_mass * (p.com_offset**2 + p.half_track**2))
    expected = body + casters + wheels
    paper = (
        p.chassis_yaw_inertia
        + 2.0 * p.wheel_mass * (p.com_offset**2 + p.half_track**2)
        + 2.0 * p.wheel_diameter_inertia
    )
    assert paper == pytest.approx(expected, rel=1e-14)
    rng = np.random.default_rng(5)
    for wheel_angles in ((0.0, 0.0), tuple(rng.uniform(-math.pi, math.pi, 2))):
        angles = dict(zip((p.right_wheel_joint, p.left_wheel_joint), wheel_angles, strict=True))
        mass = pin.crba(model, model.createData(), configuration(model, angles))
        assert mass[2, 2] == pytest.approx(expected, rel=1e-13)
        assert mass[0, 0] == pytest.approx(p.total_mass, rel=1e-14)


def test_casters_are_fixed_spheres_and_the_flange_is_on_the_top_face():
    p = LABMATE
    root = parse("labmate.urdf")
    casters = [j for j in root.iter("joint") if j.get("name").startswith("caster_")]
    assert len(casters) == 4 and {j.get("type") for j in casters} == {"fixed"}
    cx, cy = p.caster_offset
    placed = sorted(tuple(map(float, j.find("origin").get("xyz").split())) for j in casters)
    expected = sorted((sx * cx, sy * cy, p.caster_radius) for sx in (-1, 1) for sy in (-1, 1))
    np.testing.assert_allclose(np.array(placed), np.array(expected), atol=1e-15)
    keep_comments = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    commented = ET.parse(urdf_path("labmate.urdf"), keep_comments).getroot()
    assert any("neglected" in (c.text or "") for c in commented.iter(ET.Comment))
    model = platform_model()
    flange = frame_placement(model, pin.neutral(model), "arm_flange")[:3, 3]
    np.testing.assert_allclose(flange, (*p.flange_xy, p.body_bottom_height + p.body_size[2]))


# Composites -----------------------------------------------------------------------------


@pytest.mark.parametrize("arm", ["puma", "planar2"])
def test_composite_is_the_arm_mounted_on_the_flange(arm):
    composite = pin.buildModelFromUrdf(
        str(urdf_path(f"labmate_{arm}.urdf")), pin.JointModelPlanar()
    )
    alone = pin.buildModelFromUrdf(str(urdf_path(f"{arm}.urdf")), pin.JointModelPlanar())
    platform = platform_model()
    assert composite.nv == platform.nv + alone.nv - 3
    total = pin.computeTotalMass(platform) + pin.computeTotalMass(alone)
    assert pin.computeTotalMass(composite) == pytest.approx(total, rel=1e-14)
    mount = next(
        j for j in parse(f"labmate_{arm}.urdf").iter("joint") if j.get("name") == "arm_mount_joint"
    )
    assert mount.get("type") == "fixed" and mount.find("parent").get("link") == "arm_flange"
    rng = np.random.default_rng(6)
    flange = frame_placement(platform, pin.neutral(platform), "arm_flange")
    for _ in range(5):
        angles = random_angles(alone, rng)
        in_arm = frame_placement(alone, configuration(alone, angles), "tool")
        on_platform = frame_placement(composite, configuration(composite, angles), "tool")
        np.testing.assert_allclose(on_platform, flange @ in_arm, atol=1e-12)
