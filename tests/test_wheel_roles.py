"""Joints named as driving wheels that are something else are refused for what they are,
first: a steering joint, a wheel on a leg, a wheel the description's simulator makes
frictionless (a mecanum wheel without rollers); a file given without wheels lists the
joints that could be them, or says why it has none."""

from __future__ import annotations

import pytest
from robot_quirks import HALF_PI, write

from locoman.errors import JointError, ParameterError
from locoman.model.robot_urdf import load_robot_urdf
from locoman.model.robots import load_own_base_robot

WHEELS = ("wheel_right_joint", "wheel_left_joint")


def _edited(tmp_path, old: str, new: str, **quirks):
    path = write(tmp_path, **quirks)
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


def test_a_steering_joint_named_as_a_wheel_is_named_a_steering_joint(tmp_path):
    # the right wheel joint turns about the platform's vertical: it steers, it cannot roll
    path = write(tmp_path, right_axis="0 1 0")
    with pytest.raises(JointError, match="'wheel_right_joint' .* turns about the vertical: it is a "
                       "steering joint"):  # fmt: skip
        load_robot_urdf(path, WHEELS)


def test_the_steering_joint_s_refusal_names_the_wheel_below_it(tmp_path):
    steer = (
        '<link name="steer_link"><inertial><mass value="0.5"/><inertia ixx="1e-3" ixy="0" '
        'ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>'
        '<joint name="steer_joint" type="revolute"><parent link="base_link"/><child '
        'link="steer_link"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" '
        'velocity="1"/></joint>'
    )
    path = _edited(
        tmp_path, '<link name="wheel_right_link">', steer + '<link name="wheel_right_link">'
    )
    text = path.read_text().replace(
        '<parent link="base_link"/><child link="wheel_right_link"/>',
        '<parent link="steer_link"/><child link="wheel_right_link"/>',
    )
    path.write_text(text)
    with pytest.raises(JointError, match="'steer_joint' .* steering joint, not a wheel; the wheel "
                       "it steers is 'wheel_right_joint'"):  # fmt: skip
        load_robot_urdf(path, ("steer_joint", "wheel_left_joint"))
    robot = load_robot_urdf(path, WHEELS)  # the wheel itself, its steering locked straight
    assert any("steer_joint" in n for n in robot.notes)


def test_a_caster_s_wheel_named_as_a_driving_wheel_is_named_a_caster_s(tmp_path):
    # PR2's base: each wheel turns below a swivel that turns without end
    swivel = (
        '<link name="swivel_link"><inertial><mass value="0.5"/><inertia ixx="1e-3" ixy="0" '
        'ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>'
        '<joint name="swivel_joint" type="continuous"><parent link="base_link"/><child '
        'link="swivel_link"/><axis xyz="0 0 1"/></joint>'
    )
    path = _edited(tmp_path, "</robot>", swivel + "</robot>")
    path.write_text(path.read_text().replace(
        '<parent link="base_link"/><child link="wheel_right_link"/>',
        '<parent link="swivel_link"/><child link="wheel_right_link"/>',
    ))  # fmt: skip
    with pytest.raises(JointError, match="'wheel_right_joint' .* turns on 'swivel_joint', a swivel "
                       "without end about the vertical: it is a caster's wheel"):  # fmt: skip
        load_robot_urdf(path, WHEELS)


def test_a_wheel_at_the_end_of_a_leg_is_refused_naming_the_leg_joints(tmp_path):
    knee = (
        '<link name="knee_link"><inertial><mass value="0.5"/><inertia ixx="1e-3" ixy="0" '
        'ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>'
        '<joint name="knee_joint" type="revolute"><parent link="knee_link"/><child '
        'link="suspension_link"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" '
        'velocity="1"/></joint>'
    )
    path = _edited(
        tmp_path, '<child link="suspension_link"/>', '<child link="knee_link"/>', suspension=True
    )
    path.write_text(path.read_text().replace("</robot>", knee + "</robot>"))
    words = r"hangs on 2 joints \(suspension_joint, knee_joint\): a leg, an arm or a swinging"
    with pytest.raises(JointError, match=f"'wheel_right_joint' .* {words} suspension"):
        load_robot_urdf(path, WHEELS)


def test_wheels_without_friction_in_the_simulator_are_a_mecanum_base(tmp_path):
    # TIAGo Pro's omni base: no rollers in the file, its wheels frictionless for Gazebo
    gazebo = '<gazebo reference="wheel_right_link"><mu1>0.0</mu1><mu2>0.0</mu2></gazebo>'
    path = _edited(tmp_path, "</robot>", gazebo + "</robot>")
    words = "wheels wheel_right_joint have no friction in the description's Gazebo contact model"
    with pytest.raises(JointError, match=f"{words} .*a mecanum or omni-wheel base"):
        load_robot_urdf(path, WHEELS)


def test_a_frictionless_caster_is_no_reason_to_refuse(tmp_path):
    gazebo = '<gazebo reference="caster_front_link"><mu1>0</mu1><mu2>0</mu2></gazebo>'
    robot = load_robot_urdf(_edited(tmp_path, "</robot>", gazebo + "</robot>"), WHEELS)
    assert robot.right_wheel == "wheel_right_joint"


def test_a_file_without_wheels_named_lists_its_wheel_like_joints(tmp_path):
    with pytest.raises(ParameterError) as caught:
        load_own_base_robot(str(write(tmp_path)))
    head, listed = str(caught.value).split("; its joints that turn without end about a "
                                           "horizontal axis are ")  # fmt: skip
    assert head.endswith("needs its driving wheels: wheels=(RIGHT, LEFT)")
    assert set(listed.split(", ")) == set(WHEELS)  # not the arm's joints, not the casters


def test_an_arm_without_wheels_is_named_an_arm_on_a_fixed_base(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(
        '<robot name="arm"><link name="base"/><link name="a"><inertial><mass value="1"/>'
        '<inertia ixx="1e-2" ixy="0" ixz="0" iyy="1e-2" iyz="0" izz="1e-2"/></inertial></link>'
        '<link name="b"><inertial><mass value="1"/><inertia ixx="1e-2" ixy="0" ixz="0" '
        'iyy="1e-2" iyz="0" izz="1e-2"/></inertial></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis '
        'xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        f'<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin rpy="0 '
        f'{HALF_PI} 0" xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" '
        'effort="1" velocity="1"/></joint></robot>'
    )
    with pytest.raises(ParameterError, match="has no driving wheels: none of its 2 moving joints .*"
                       "1 chain from the root link: arms or hands, no wheeled base"):  # fmt: skip
        load_own_base_robot(str(path))
