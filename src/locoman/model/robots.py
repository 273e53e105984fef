"""Mobile manipulators with their own base that locoman knows by name.

Each is a published description loaded unedited by
:func:`locoman.model.robot_urdf.load_robot_urdf`; the entry only says where
the file is and which joints are its driving wheels.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from locoman.errors import ModelError, ParameterError

from .robot import MobileManipulator
from .robot_urdf import load_robot_urdf
from .virtual_base import virtual_base_joints


@dataclass(frozen=True)
class RobotSpec:
    """Where a named robot's description is and what its wheels and end effector are."""

    name: str
    summary: str
    package: str
    """The pip package that ships the description."""
    path: str
    """Path of the description inside the package's robot folder."""
    wheels: tuple[str, str]
    ee_frame: str


_TIAGO = ("wheel_right_joint", "wheel_left_joint")
_VEGA = ("R_wheel_j2", "L_wheel_j2")
_STRETCH = ("joint_right_wheel", "joint_left_wheel")
_ERD, _DEXMATE, _HELLO = "example-robot-data", "dexmate-urdf", "hello-robot-stretch-urdf"

ROBOTS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            "tiago",
            "PAL TIAGo: PMB-2 differential drive, prismatic torso, 7-DOF arm, head locked "
            "(example-robot-data tiago_no_hand.urdf)",
            _ERD, "tiago_description/robots/tiago_no_hand.urdf", _TIAGO, "arm_tool_link",
        ),
        RobotSpec(
            "tiago_dual",
            "PAL TIAGo dual: two 7-DOF arms and hands, the left arm guided, the rest locked "
            "(example-robot-data tiago_dual.urdf)",
            _ERD, "tiago_description/robots/tiago_dual.urdf", _TIAGO, "arm_left_tool_link",
        ),
        RobotSpec(
            "vega_1",
            "Dexmate Vega-1: two drive wheels on locked steering joints, 3-joint torso, left "
            "7-DOF arm guided (dexmate-urdf vega_1.urdf)",
            _DEXMATE, "humanoid/vega_1/vega_1.urdf", _VEGA, "L_ee",
        ),
        RobotSpec(
            "vega_1p",
            "Dexmate Vega-1p: as Vega-1, its newer arms (dexmate-urdf vega_1p.urdf)",
            _DEXMATE, "humanoid/vega_1p/vega_1p.urdf", _VEGA, "L_ee",
        ),
        RobotSpec(
            "stretch_se3",
            "Hello Robot Stretch 3: lift, telescoping arm reaching sideways, DexWrist 3, "
            "gripper locked (hello-robot-stretch-urdf SE3 dw3 sg3)",
            _HELLO, "SE3/stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf", _STRETCH,
            "link_grasp_center",
        ),
        RobotSpec(
            "stretch_re2",
            "Hello Robot Stretch 2: lift, telescoping arm reaching sideways, wrist yaw, "
            "gripper locked (hello-robot-stretch-urdf RE2V0 stretch gripper)",
            _HELLO, "RE2V0/stretch_description_RE2V0_tool_stretch_gripper.urdf", _STRETCH,
            "link_grasp_center",
        ),
    )
}  # fmt: skip


def robot_description_path(spec: RobotSpec) -> Path:
    """Return the path of a named robot's description in its installed package.

    :raises ModelError: the package is not installed (naming the pip command).
    """
    try:
        if spec.package == _ERD:
            import example_robot_data

            folder = Path(example_robot_data.getModelPath(spec.path))
        elif spec.package == _DEXMATE:
            import dexmate_urdf

            folder = Path(dexmate_urdf.__file__).parent / "robots"
        else:
            import stretch_urdf

            folder = Path(stretch_urdf.__file__).parent
    except ImportError:
        loader = "example-robot-data-loaders" if spec.package == _ERD else spec.package
        raise ModelError(
            f"robot '{spec.name}' comes from {spec.package}, which is not installed; install "
            f"it (pip install {loader})"
        ) from None
    return (folder / spec.path).resolve()


def package_version(spec: RobotSpec) -> str:
    """Return the installed version of the package a named robot comes from."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(spec.package)
    except PackageNotFoundError:
        return "not installed"


def load_named_robot(
    name: str,
    ee: str | None = None,
    lock: Iterable[str] = (),
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
    **options,
) -> MobileManipulator:
    """Return the named robot of :data:`ROBOTS` with its own base, as shipped.

    ``options`` go to :func:`~locoman.model.robot_urdf.load_robot_urdf` (``wheel_radius``,
    ``track``, ``xacro_args``).
    """
    try:
        spec = ROBOTS[name]
    except KeyError:
        raise ModelError(
            f"unknown robot '{name}'; known robots: {', '.join(ROBOTS)}; or give a URDF path "
            "and its wheel joints"
        ) from None
    path = robot_description_path(spec)
    robot = load_robot_urdf(path, spec.wheels, ee or spec.ee_frame, lock, package_dirs, **options)
    robot.arm_name = spec.name
    return robot


def load_own_base_robot(
    name: str,
    wheels: tuple[str, str] | None = None,
    ee: str | None = None,
    lock: Iterable[str] = (),
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
    **options,
) -> MobileManipulator:
    """Return the robot with its own base that ``name`` names: one of :data:`ROBOTS`, or a
    URDF/xacro path with its ``wheels`` (right, left).

    :raises ParameterError: a path without its wheels.
    """
    from .arms import is_description_path

    if not is_description_path(name):
        if wheels is not None:
            spec = ROBOTS.get(name)
            if spec is not None and tuple(wheels) != spec.wheels:
                raise ParameterError(
                    f"robot '{name}' drives on {' '.join(spec.wheels)}; drop wheels=(RIGHT, "
                    f"LEFT), or load its file {robot_description_path(spec)} to choose others"
                )
        return load_named_robot(name, ee, lock, package_dirs, **options)
    if wheels is None:
        raise ParameterError(_without_wheels(name, package_dirs, options.get("xacro_args")))
    return load_robot_urdf(name, tuple(wheels), ee, lock, package_dirs, **options)


def _without_wheels(path: str, package_dirs, xacro_args) -> str:
    """Return why the description ``path``, given without its wheels, cannot run yet (its
    own errors first: a file that does not parse is refused for that)."""
    import pinocchio as pin

    from .urdf_source import parse_kinematics, read_description
    from .wheel_roles import describe_without_wheels

    description = read_description(Path(path), package_dirs, xacro_args)
    model = parse_kinematics(description, pin.JointModelPlanar())
    fixed = [j for j in description.root.iter("joint") if j.get("type") == "fixed"]
    turnable = [j.get("name", "") for j in fixed
                if "wheel" in j.get("name", "").lower() and j.find("axis") is not None]  # fmt: skip
    virtual = virtual_base_joints(model)
    if virtual and len(turnable) >= 2:  # a simulator's kinematic base (ManiSkill's Fetch)
        return (
            f"'{path}' needs its driving wheels: wheels=(RIGHT, LEFT); its base moves on "
            f"virtual joints ({', '.join(virtual)}) and its wheel joints {', '.join(turnable)} "
            "are fixed joints with an <axis>, which locoman turns about it once they are named"
        )
    if virtual:
        return (
            f"'{path}' has no driving wheels: its base moves on {', '.join(virtual)}, virtual "
            "revolute and prismatic joints that model a mobile base kinematically (as the "
            "Robotics Toolbox does); locoman needs a description whose two driving wheels are "
            "continuous joints"
        )
    fixed = [j.get("name", "") for j in fixed]
    return describe_without_wheels(model, f"'{path}'", fixed)
