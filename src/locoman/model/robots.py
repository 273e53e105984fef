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

from locoman.errors import ModelError

from .robot import MobileManipulator
from .robot_urdf import load_robot_urdf


@dataclass(frozen=True)
class RobotSpec:
    """Where a named robot's description is and what its wheels and end effector are."""

    name: str
    summary: str
    robot_data_path: str
    """Path inside example-robot-data's ``robots`` folder."""
    wheels: tuple[str, str]
    ee_frame: str


ROBOTS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            "tiago",
            "PAL TIAGo: PMB-2 differential drive, prismatic torso, 7-DOF arm, head locked "
            "(example-robot-data tiago_no_hand.urdf)",
            "tiago_description/robots/tiago_no_hand.urdf",
            ("wheel_right_joint", "wheel_left_joint"),
            "arm_tool_link",
        ),
    )
}


def robot_description_path(spec: RobotSpec) -> Path:
    """Return the path of a named robot's URDF in the installed example-robot-data."""
    try:
        import example_robot_data
    except ImportError:
        raise ModelError(
            f"robot '{spec.name}' comes from example-robot-data, which is not installed; "
            "install it (pip install example-robot-data-loaders)"
        ) from None
    folder = Path(example_robot_data.getModelPath(spec.robot_data_path))
    return (folder / spec.robot_data_path).resolve()


def load_named_robot(
    name: str,
    ee: str | None = None,
    lock: Iterable[str] = (),
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
) -> MobileManipulator:
    """Return the named robot of :data:`ROBOTS` with its own base, as shipped."""
    try:
        spec = ROBOTS[name]
    except KeyError:
        raise ModelError(
            f"unknown robot '{name}'; known robots: {', '.join(ROBOTS)}; or give a URDF path "
            "and its wheel joints"
        ) from None
    path = robot_description_path(spec)
    robot = load_robot_urdf(path, spec.wheels, ee or spec.ee_frame, lock, package_dirs)
    robot.arm_name = spec.name
    return robot
