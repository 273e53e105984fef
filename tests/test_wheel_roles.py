"""Joints named as driving wheels that are something else are refused for what they are,
first: a steering joint, a wheel on a leg, a wheel the description's simulator makes
frictionless (a mecanum wheel without rollers); a file given without wheels lists the
joints that could be them, or says why it has none."""

from __future__ import annotations

import pytest
from robot_quirks import HALF_PI, B, write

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


def _hang_right_wheel(tmp_path, *mounts: tuple[str, str, str]):
    """Write the quirkbot with its right wheel hung from the platform on ``mounts``, each
    (joint name, type, axis), the first on the platform."""
    parts, parent = [], "base_link"
    for name, kind, axis in mounts:
        limit = (
            '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind != "continuous" else ""
        )
        parts.append(
            f'<link name="{name}_link"><inertial><mass value="0.5"/><inertia ixx="1e-3" ixy="0" '
            'ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>'
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child '
            f'link="{name}_link"/><axis xyz="{axis}"/>{limit}</joint>'
        )
        parent = f"{name}_link"
    path = _edited(tmp_path, "</robot>", "".join(parts) + "</robot>")
    path.write_text(path.read_text().replace(
        '<parent link="base_link"/><child link="wheel_right_link"/>',
        f'<parent link="{parent}"/><child link="wheel_right_link"/>',
    ))  # fmt: skip
    return path


def test_the_steering_joint_s_refusal_names_the_wheel_below_it(tmp_path):
    path = _hang_right_wheel(tmp_path, ("steer_joint", "revolute", "0 0 1"))
    with pytest.raises(JointError, match="'steer_joint' .* steering joint, not a wheel; the wheel "
                       "it steers is 'wheel_right_joint'"):  # fmt: skip
        load_robot_urdf(path, ("steer_joint", "wheel_left_joint"))
    robot = load_robot_urdf(path, WHEELS)  # the wheel itself, its steering locked straight
    assert any("steer_joint" in n for n in robot.notes)


def test_a_caster_s_wheel_named_as_a_driving_wheel_is_named_a_caster_s(tmp_path):
    # PR2's base: each wheel turns below a swivel that turns without end
    path = _hang_right_wheel(tmp_path, ("swivel_joint", "continuous", "0 0 1"))
    with pytest.raises(JointError, match="'wheel_right_joint' .* turns on 'swivel_joint', a swivel "
                       "without end about the vertical: it is a caster's wheel"):  # fmt: skip
        load_robot_urdf(path, WHEELS)


def test_a_wheel_at_the_end_of_a_leg_is_refused_naming_the_leg_joints(tmp_path):
    path = _hang_right_wheel(
        tmp_path, ("hip_joint", "revolute", "0 0 1"), ("knee_joint", "revolute", "0 1 0")
    )
    words = r"hangs on 2 joints \(hip_joint, knee_joint\): a leg, an arm or a swinging"
    with pytest.raises(JointError, match=f"'wheel_right_joint' .* {words} suspension"):
        load_robot_urdf(path, WHEELS)


def test_a_wheel_on_one_horizontal_hinge_is_a_leg_s_not_a_platform_s(tmp_path):
    # a knee that turns without end (Minitaur's) below its motor: not a driving wheel
    path = _hang_right_wheel(tmp_path, ("motor_joint", "revolute", "1 0 0"))
    with pytest.raises(JointError, match=r"hangs on 1 joint \(motor_joint\): a leg, an arm"):
        load_robot_urdf(path, WHEELS)


def test_a_wheel_on_a_suspension_slide_is_taken_and_its_slide_locked(tmp_path):
    robot = load_robot_urdf(_hang_right_wheel(tmp_path, ("slide_joint", "prismatic", "0 0 1")),
                            WHEELS)  # fmt: skip
    assert any("slide_joint" in n for n in robot.notes)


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


def test_a_further_wheel_across_the_axle_is_an_omni_wheel_even_when_locked(tmp_path):
    # Stretch 4's base: three wheels on axles 120 degrees apart, no rollers in the file
    path = write(tmp_path, extra_wheels=1)
    text = path.read_text()
    old = f'<origin xyz="0.3 {B} 0" rpy="-{HALF_PI} 0 0"/>'
    assert old in text
    path.write_text(text.replace(old, f'<origin xyz="0.3 {B} 0" rpy="-{HALF_PI} 0 2.0944"/>'))
    for lock in ((), ("extra_wheel_0_joint",)):
        with pytest.raises(JointError, match="wheels extra_wheel_0_joint on axles across the "
                           "driving wheels': omni wheels"):  # fmt: skip
            load_robot_urdf(path, WHEELS, lock=lock)


def test_a_slide_named_as_a_wheel_is_refused_as_a_slide_first(tmp_path):
    with pytest.raises(JointError, match="wheel joint 'torso_lift_joint' is prismatic"):
        load_robot_urdf(write(tmp_path), ("torso_lift_joint", "wheel_left_joint"))


def test_a_body_that_swings_about_a_named_wheel_joint_is_a_leg_not_a_wheel(tmp_path):
    # Minitaur's legs on their motors: the body reaches out to one side of the axis
    path = _edited(
        tmp_path,
        '<collision><origin xyz="0 0 -0.01"/><geometry><cylinder radius="0.1"',
        '<collision><origin xyz="0.25 0 -0.01"/><geometry><cylinder radius="0.1"',
    )
    with pytest.raises(JointError, match="'wheel_right_joint' .* lies off its axis .*it swings "
                       "like a leg or an arm, it does not roll"):  # fmt: skip
        load_robot_urdf(path, WHEELS)
