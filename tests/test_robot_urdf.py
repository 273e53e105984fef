"""Robots with their own base, one small URDF per quirk of published descriptions.

Each case states the outcome: loads (with the note it must print), refuses (with the
line it must give), or corrects (with a note).  Numbers are checked against the
fixture's own construction (tests/robot_quirks.py): radius R, track 2 (B + W).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import assert_close
from robot_quirks import B, R, W, write, write_wheel_stl

from locoman.errors import FrameError, InertiaError, JointError, ModelError, PackageError
from locoman.model.inertia import check_model_inertias
from locoman.model.reference import LIMIT_MARGIN, preferred_configuration
from locoman.model.robot import load_robot
from locoman.model.robot_urdf import load_robot_urdf
from locoman.model.wheels import AXIS_TOLERANCE

WHEELS = ("wheel_right_joint", "wheel_left_joint")
ARM = ("torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_3_joint")


def load(folder, wheels=WHEELS, name="quirkbot.urdf", load_options=None, **quirks):
    return load_robot_urdf(write(folder, name, **quirks), wheels, **(load_options or {}))


def note(robot, *needles) -> str:
    hits = [n for n in robot.notes if all(x in n for x in needles)]
    assert len(hits) == 1, robot.notes
    return hits[0]


def test_the_base_robot_loads_with_its_frames_merged_and_its_head_locked(tmp_path):
    robot = load(tmp_path)
    assert robot.arm_joints == ARM
    assert robot.prismatic.tolist() == [True, False, False, False]
    assert robot.wheel_radius == pytest.approx(R, abs=1e-15)
    assert_close(2 * robot.constraints.half_track, 2 * (B + W), 1e-12, "track from cylinders")
    assert robot.axle.sources == ("collision cylinder", "collision cylinder")
    note(robot, "taken as frames", "base_footprint", "arm_tool_link")
    note(robot, "end effector 'arm_tool_link'", "tool-named")
    note(robot, "locked at neutral", "head_joint")
    assert not robot.model.existJointName("head_joint")
    c = R / (2 * (B + W))
    assert_close(robot.constraints.heading_rates, [c, -c], 1e-12, "phi = c (theta_r - theta_l)")


def test_a_prismatic_torso_is_an_arm_joint_in_metres(tmp_path):
    robot = load(tmp_path)
    arm, w = preferred_configuration(robot)
    lo, hi = robot.arm_limits()
    assert (lo[0], hi[0]) == (0.0, 0.3)  # metres, as in the file
    assert np.all(arm >= lo + LIMIT_MARGIN - 1e-12) and np.all(arm <= hi - LIMIT_MARGIN + 1e-12)
    assert w > 0.01


def test_a_negligible_link_with_rounded_moments_is_a_frame(tmp_path):
    note(load(tmp_path, antenna=True), "taken as frames", "antenna_link")


BAD_INERTIA = 'ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.0125"'


def test_a_real_body_with_an_invalid_inertia_is_refused_by_name(tmp_path):
    with pytest.raises(InertiaError, match="link 'arm_3_link'.*triangle.*'arm_3_joint' drives"):
        load(tmp_path, elbow_inertia=BAD_INERTIA)


def test_an_invalid_inertia_off_the_task_is_balanced_with_a_note(tmp_path):
    """The head is locked: its inertia is balanced (same mass), the robot loads, and
    the platform body that absorbs it stays physical for MuJoCo too."""
    robot = load(tmp_path, head_inertia=BAD_INERTIA)
    text = note(robot, "link 'head_link'", "not physical", "balanced to")
    assert "(0.0125, 0.066, 0.086)" in text and "(0.015, 0.0685, 0.0835)" in text
    check_model_inertias(robot.model, "quirkbot")


def test_a_start_on_a_joint_limit_moves_inside_by_the_margin(tmp_path):
    free, _ = preferred_configuration(load(tmp_path))
    bound = 0.5 * abs(free[3])  # w peaks at |elbow| = |free[3]|, so it is largest at a limit
    robot = load(tmp_path, elbow_limits=(-bound, bound))
    arm, _ = preferred_configuration(robot)
    assert abs(abs(arm[3]) - (bound - LIMIT_MARGIN)) < 1e-6, arm


def test_wheel_track_from_a_package_mesh_next_to_the_file(tmp_path):
    write_wheel_stl(tmp_path / "quirkbot_meshes" / "meshes" / "wheel.stl")
    robot = load(tmp_path, wheel_geometry="mesh")
    assert robot.axle.sources == ("visual mesh tread", "visual mesh tread")
    assert_close(robot.wheel_radius, R, 1e-7, "radius from the mesh (float32 vertices)")
    assert_close(2 * robot.constraints.half_track, 2 * (B + W), 1e-7, "track from the mesh")


def test_a_mesh_changed_on_disk_is_read_again(tmp_path):
    """Meshes are read once per process; a file written again (a user's edited wheel) is
    read again, not served from the first reading."""
    import os

    mesh = tmp_path / "quirkbot_meshes" / "meshes" / "wheel.stl"
    write_wheel_stl(mesh)
    assert_close(load(tmp_path, wheel_geometry="mesh").wheel_radius, R, 1e-7, "first")
    write_wheel_stl(mesh, radius=1.5 * R)
    later = mesh.stat().st_mtime + 2.0  # past the file system's clock resolution
    os.utime(mesh, (later, later))
    assert_close(load(tmp_path, wheel_geometry="mesh").wheel_radius, 1.5 * R, 1e-7, "edited")


def _wheel_meshes(folder):
    write_wheel_stl(folder / "quirkbot_meshes" / "meshes" / "wheel.stl")
    # a block whose corners lie at sqrt(2) R: the largest radius, but not a tread
    block = folder / "quirkbot_meshes" / "meshes" / "block.stl"
    write_wheel_stl(block, radius=R * math.sqrt(2.0), width=0.08, sides=4, turn=math.pi / 4)


def test_a_block_shaped_collision_mesh_is_passed_over_for_the_round_tread(tmp_path):
    _wheel_meshes(tmp_path)
    robot = load(tmp_path, wheel_geometry="block")
    assert robot.axle.sources == ("visual mesh tread", "visual mesh tread")
    assert_close(robot.wheel_radius, R, 1e-7, "radius at the tread, not at the block's corner")
    assert_close(2 * robot.constraints.half_track, 2 * (B + W), 1e-7, "track at the tread")
    assert any("4 of 12 directions" in n and "collision mesh" in n for n in robot.notes)


def test_a_visual_tread_beyond_the_collision_block_needs_the_track(tmp_path):
    """The round visual wheel 50 mm along the axle from a block 80 mm wide about the joint
    (its 30 mm tread reaches 25 mm beyond the block, as Stretch RE1's reaches 11.7 mm): the
    two geometries disagree where the wheel is, so the track is asked for; given, it loads
    with the tread's radius."""
    _wheel_meshes(tmp_path)
    write_wheel_stl(tmp_path / "quirkbot_meshes" / "meshes" / "wheel.stl", shift=0.05)
    with pytest.raises(ModelError, match=r"25\.0 mm beyond its collision geometry.*track=T"):
        load(tmp_path, wheel_geometry="block")
    robot = load(tmp_path, wheel_geometry="block", load_options={"track": 0.5})
    assert_close(robot.wheel_radius, R, 1e-7, "radius at the tread")
    assert_close(2 * robot.constraints.half_track, 0.5, 1e-12, "the given track")


def test_a_wheel_without_a_round_tread_needs_its_radius_and_track(tmp_path):
    _wheel_meshes(tmp_path)
    with pytest.raises(ModelError, match="at their tread.*wheel_radius=R track=T"):
        load(tmp_path, wheel_geometry="block only")
    with pytest.raises(ModelError, match="wheel_radius=R track=T"):
        load(tmp_path, wheel_geometry="block only", load_options={"wheel_radius": 0.09})
    robot = load(tmp_path, wheel_geometry="block only",
                 load_options={"wheel_radius": 0.09, "track": 0.5})  # fmt: skip
    assert robot.wheel_radius == 0.09
    assert_close(2 * robot.constraints.half_track, 0.5, 1e-12, "the given track")


def test_a_missing_package_names_the_mesh_and_the_way_to_give_it(tmp_path):
    with pytest.raises(PackageError, match="package://quirkbot_meshes/meshes/wheel.stl") as err:
        load(tmp_path, wheel_geometry="mesh")
    assert "package 'quirkbot_meshes' not found" in str(err.value)
    assert "package_dirs['quirkbot_meshes'] = DIR" in str(err.value)
    assert err.value.parameter == "package_dirs"


def test_package_folders_from_the_caller_and_from_ros_package_path(tmp_path, monkeypatch):
    meshes = tmp_path / "elsewhere" / "quirkbot_meshes"
    write_wheel_stl(meshes / "meshes" / "wheel.stl")
    robot_dir = tmp_path / "robot"
    robot_dir.mkdir()
    path = write(robot_dir, wheel_geometry="mesh")
    given = load_robot_urdf(path, WHEELS, package_dirs={"quirkbot_meshes": meshes})
    assert given.axle.sources[0] == "visual mesh tread"
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(meshes.parent))
    assert load_robot_urdf(path, WHEELS).axle.sources[0] == "visual mesh tread"
    (meshes / "meshes" / "wheel.stl").unlink()
    with pytest.raises(PackageError, match="wheel.stl.*does not exist"):
        load_robot_urdf(path, WHEELS)


def test_a_xacro_file_is_expanded_and_a_broken_one_refused(tmp_path):
    text = (
        write(tmp_path)
        .read_text()
        .replace(
            '<robot name="quirkbot">',
            '<robot name="quirkbot" xmlns:xacro="http://www.ros.org/wiki/xacro">'
            '<xacro:property name="radius" value="0.1"/>',
        )
    )
    text = text.replace(f'radius="{R}" length', 'radius="${radius}" length')
    (tmp_path / "bot.urdf.xacro").write_text(text)
    robot = load_robot_urdf(tmp_path / "bot.urdf.xacro", WHEELS)
    assert robot.wheel_radius == pytest.approx(R)
    note(robot, "expanded the xacro file")
    (tmp_path / "broken.xacro").write_text(text.replace("${radius}", "${undefined_radius}"))
    with pytest.raises(ModelError, match="xacro file that could not be expanded.*undefined"):
        load_robot_urdf(tmp_path / "broken.xacro", WHEELS)


def _split_xacro(folder):
    """Write the base robot as a xacro that includes its body from package 'quirk_parts'
    with $(find) and takes the wheel radius as a xacro argument."""
    body = write(folder).read_text().split("\n", 2)[2].replace("</robot>\n", "")
    body = body.replace(f'radius="{R}" length', 'radius="$(arg wheel_radius)" length')
    parts = folder / "elsewhere" / "quirk_parts"
    parts.mkdir(parents=True)
    (parts / "body.xacro").write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro">' + body + "</robot>"
    )
    main = folder / "robot" / "bot.urdf.xacro"
    main.parent.mkdir()
    main.write_text(
        '<robot name="quirkbot" xmlns:xacro="http://www.ros.org/wiki/xacro">'
        f'<xacro:arg name="wheel_radius" default="{R}"/>'
        '<xacro:include filename="$(find quirk_parts)/body.xacro"/></robot>'
    )
    return main, parts


def test_xacro_finds_packages_and_takes_arguments(tmp_path, monkeypatch):
    main, parts = _split_xacro(tmp_path)
    with pytest.raises(PackageError, match=r"\$\(find quirk_parts\).*package_dirs") as err:
        load_robot_urdf(main, WHEELS)
    assert err.value.parameter == "package_dirs"
    robot = load_robot_urdf(main, WHEELS, package_dirs={"quirk_parts": parts})
    assert robot.wheel_radius == pytest.approx(R)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(parts.parent))
    robot = load_robot_urdf(main, WHEELS, xacro_args={"wheel_radius": "0.12"})
    assert robot.wheel_radius == pytest.approx(0.12)
    note(robot, "expanded the xacro file", "wheel_radius:=0.12")
    with pytest.raises(ModelError, match="not a .xacro file"):
        load_robot_urdf(write(tmp_path), WHEELS, xacro_args={"wheel_radius": "0.12"})


def test_wheels_without_geometry_warn_and_need_a_radius(tmp_path):
    with pytest.raises(ModelError, match="wheel_right_joint, wheel_left_joint have no") as err:
        load(tmp_path, wheel_geometry="none")
    assert err.value.parameter == "wheel_radius" and "wheel_radius=R" in str(err.value)
    robot = load(tmp_path, wheel_geometry="none", load_options={"wheel_radius": R})
    assert_close(2 * robot.constraints.half_track, 2 * B, 1e-12, "track from joint origins")
    note(robot, "warning: wheel 'wheel_right_joint'", "joint origin")


@pytest.mark.parametrize(
    "quirks",
    [
        {"right_axis": "0 0 -1"},
        {"wheel_rpy": "0 0 0", "right_axis": "0 -1 0", "left_axis": "0 1 0",
         "wheel_geometry": "none"},
    ],
    ids=["flipped-in-wheel-frame", "unaligned-axis"],
)  # fmt: skip
def test_any_axis_direction_loads_and_keeps_the_rolling_sign(tmp_path, quirks):
    options = {"wheel_radius": R} if quirks.get("wheel_geometry") == "none" else {}
    robot = load(tmp_path, load_options=options, **quirks)
    note(robot, "'wheel_right_joint' turns about -y")
    track = 2 * robot.constraints.half_track
    c = R / track  # the right wheel rolls backwards at a positive rate: phi = -c th_r - c th_l
    assert_close(robot.constraints.heading_rates, [-c, -c], 1e-12, "heading rates")


def test_a_rounded_rotation_is_accepted_and_measured(tmp_path):
    robot = load(tmp_path, wheel_rpy="-1.5708 0 0")
    assert_close(robot.axle.misalignment, abs(1.5708 - math.pi / 2), 1e-9, "misalignment")
    with pytest.raises(JointError, match=r"not coaxial.*misalignment 0\.000796"):
        load(tmp_path, wheel_rpy="-1.5700 0 0")
    assert abs(1.57 - math.pi / 2) > AXIS_TOLERANCE


def test_wheels_off_one_axle_are_refused_with_the_offset(tmp_path):
    with pytest.raises(JointError, match="not coaxial.*centre offset 0.025 m"):
        load(tmp_path, left_x=0.05)


def test_swapped_wheels_are_corrected_with_a_note(tmp_path):
    robot = load(tmp_path, wheels=WHEELS[::-1])
    assert (robot.right_wheel, robot.left_wheel) == WHEELS
    note(robot, "'wheel_left_joint' is on the left", "right wheel first")
    assert robot.constraints.heading_rates[0] > 0.0


def test_a_wheel_with_position_limits_is_refused(tmp_path):
    with pytest.raises(JointError, match="'wheel_right_joint' has position limits.*continuous"):
        load(tmp_path, right_kind="revolute", right_limits=(-0.1, 0.1))


@pytest.mark.parametrize(
    "quirks, extra",
    [
        ({"extra_wheels": 2}, ["extra_wheel_0_joint", "extra_wheel_1_joint"]),
        ({"rollers": True}, ["roller_joint"]),
    ],
    ids=["four-wheels", "mecanum-roller"],
)
def test_further_wheels_are_refused_naming_the_base(tmp_path, quirks, extra):
    with pytest.raises(JointError, match="not a differential drive") as err:
        load(tmp_path, **quirks)
    assert all(name in str(err.value) for name in extra) and "lock" not in str(err.value)
    if "rollers" in quirks:  # locking the rollers does not make a mecanum wheel a disk
        with pytest.raises(JointError, match="mecanum or omni-wheel base"):
            load(tmp_path, load_options={"lock": extra}, **quirks)
    else:  # a passive wheel the user locks only rests on the floor
        note(load(tmp_path, load_options={"lock": extra}, **quirks), "locked as asked", *extra)


def test_a_wheel_on_a_suspension_joint_rides_on_it_locked(tmp_path):
    robot = load(tmp_path, suspension=True)
    note(robot, "locked at neutral", "suspension_joint")
    assert_close(2 * robot.constraints.half_track, 2 * (B + W), 1e-12, "track")


def test_a_fixed_wheel_is_named_as_fixed(tmp_path):
    with pytest.raises(JointError, match="'caster_front_joint' is a fixed joint"):
        load(tmp_path, wheels=("caster_front_joint", "wheel_left_joint"))


def test_end_effector_must_be_moved_by_the_arm(tmp_path):
    with pytest.raises(FrameError, match="'base_link' of .*quirkbot.urdf' is not moved by any"):
        load(tmp_path, load_options={"ee": "base_link"})
    with pytest.raises(FrameError, match="no frame 'nope'"):
        load(tmp_path, load_options={"ee": "nope"})


def test_a_whole_robot_given_as_an_arm_is_refused(tmp_path):
    with pytest.raises(ModelError, match="looks like a whole mobile robot") as err:
        load_robot(write(tmp_path), ee="arm_tool_link")
    assert "load_robot_urdf(PATH, wheels=(RIGHT, LEFT))" in str(err.value)


@pytest.mark.parametrize("name", ["arm.xml", "arm.xacro", "sub/arm.urdf"])
def test_a_path_given_as_an_arm_is_never_an_unknown_arm(tmp_path, name):
    with pytest.raises(ModelError, match="does not exist"):
        load_robot(str(tmp_path / name), ee="tool")


BROKEN = {
    "no robot element": ("<robot_x/>", "root element is <robot_x>"),
    "mjcf": ("<mujoco model='m'/>", "an MJCF (MuJoCo) file, not a URDF"),
    "duplicate joint": (
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>'
        '<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>',
        "joint 'j' is not unique",
    ),
    "two roots": ('<robot name="r"><link name="a"/><link name="b"/></robot>', "Two root links"),
    "missing child": (
        '<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/>'
        '<child link="zz"/></joint></robot>',
        "child link [zz] of joint [j] not found",
    ),
    "bad number": (
        '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed">'
        '<origin xyz="0 abc 0"/><parent link="a"/><child link="b"/></joint></robot>',
        "Unable to parse component [abc] to a double",
    ),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_the_parser_reason_is_in_the_one_line(tmp_path, capfd, case):
    text, gist = BROKEN[case]
    path = tmp_path / ("m.xml" if case == "mjcf" else "broken.urdf")
    path.write_text(text)
    with pytest.raises(ModelError) as err:
        load_robot_urdf(path, WHEELS)
    assert str(path) in str(err.value) and gist in str(err.value), str(err.value)
    assert "at line" not in str(err.value)
    assert capfd.readouterr().err == ""  # the parser's own lines were captured


def test_a_prismatic_start_outside_the_qp_margin_is_named_in_metres(tmp_path):
    from locoman.control.qp import QpSettings
    from locoman.control.qp_controller import check_start
    from locoman.errors import ParameterError
    from locoman.model.reference import reference_point

    robot = load(tmp_path)
    ref = reference_point(robot)
    on_limit = dataclasses.replace(ref, arm_configuration=np.r_[0.0, ref.arm_configuration[1:]])
    expected = (
        r"'torso_lift_joint' starts at 0\.0000 m, outside its limits \[0\.0000 m, 0\.3000 m\] "
        r"less the QP's margin 0\.0100 m"
    )
    with pytest.raises(ParameterError, match=expected):
        check_start(robot, on_limit, QpSettings(), 0.01)
    check_start(robot, ref, QpSettings(), 0.01)  # locoman's own start passes


def test_a_reference_point_near_the_axle_is_refused_before_any_run(tmp_path):
    from locoman.errors import SingularityError
    from locoman.model.reference import reference_point

    robot = load(tmp_path, head_x=0.055, load_options={"ee": "head_link"})  # 5 mm ahead
    with pytest.raises(SingularityError, match=r"lies 0\.005 m from the wheel axis"):
        reference_point(robot)


def test_the_paper_law_refuses_a_reference_point_it_moves_sideways_by_spinning(tmp_path):
    """P_r at distance g from the axle line moves sideways at v only with heading rate v / g."""
    from locoman.errors import SingularityError
    from locoman.model.reference import MAX_TURN_RATE, check_turn_rate

    robot = load(tmp_path)
    axle_x = robot.constraints.axle_midpoint[0]
    gap = 0.1 / MAX_TURN_RATE
    check_turn_rate(robot, np.array([axle_x + 1.01 * gap, -0.6]), 0.1)
    with pytest.raises(SingularityError, match=r"0.02 m from the wheel axle line.*5 rad/s"):
        check_turn_rate(robot, np.array([axle_x - 0.02, -0.6]), 0.1)
