"""Small mobile-manipulator URDFs, one per quirk found in published robot descriptions.

:func:`quirkbot` writes the base robot, a TIAGo in miniature: a massless
``base_footprint`` root on the ground, a box body, two driving wheels of radius
R on a horizontal axle whose collision cylinders sit W outward of the joint
origins (so the track from geometry, 2 (B + W), differs from the joint origins'
2 B), two caster spheres, a prismatic torso lift, a three-joint arm ending in a
massless ``arm_tool_link`` and a head joint off the arm chain.  Its keyword
arguments switch one quirk on each; :data:`QUIRKS` pairs each with the outcome
locoman must give.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

R, B, W = 0.1, 0.2, 0.01
"""Wheel radius, half distance of the wheel joints, cylinder offset outward [m]."""

HALF_PI = repr(math.pi / 2)
BOX = 'ixx="0.4" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.6"'
ROD = 'ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.001"'
DISK = 'ixx="0.002575" ixy="0" ixz="0" iyy="0.002575" iyz="0" izz="0.005"'


def link(name: str, mass: float | None = 1.0, inertia: str = ROD, extra: str = "") -> str:
    inertial = (
        "" if mass is None else f'<inertial><mass value="{mass}"/><inertia {inertia}/></inertial>'
    )
    return f'<link name="{name}">{inertial}{extra}</link>\n'


def joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0", rpy: str = "0 0 0",
          axis: str = "0 0 1", limits: tuple[float, float] | None = None) -> str:  # fmt: skip
    limit = (
        f'<limit lower="{limits[0]}" upper="{limits[1]}" effort="500" velocity="2"/>'
        if limits
        else '<limit effort="10" velocity="10"/>'
    )
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}</joint>\n'
    )


def wheel(side: str, sign: float, geometry: str, rpy: str, axis: str, kind: str,
          limits: tuple[float, float] | None, parent: str = "base_link") -> str:  # fmt: skip
    shapes = {
        "cylinder": f'<collision><origin xyz="0 0 {sign * W}"/><geometry><cylinder '
        f'radius="{R}" length="0.03"/></geometry></collision>',
        "none": "",
        "mesh": f'<visual><origin xyz="0 0 {sign * W}"/><geometry><mesh '
        'filename="package://quirkbot_meshes/meshes/wheel.stl"/></geometry></visual>',
    }
    block = (
        f'<collision><origin xyz="0 0 {sign * W}"/><geometry><mesh '
        'filename="package://quirkbot_meshes/meshes/block.stl"/></geometry></collision>'
    )
    shapes["block"] = block + shapes["mesh"]  # a block to collide, a round wheel to look at
    shapes["block only"] = block
    name = f"wheel_{side}"
    return link(f"{name}_link", 1.0, DISK, shapes[geometry]) + joint(
        f"{name}_joint", kind, parent, f"{name}_link", f"0 {sign * B} 0", rpy, axis, limits
    )


def quirkbot(
    wheel_geometry: str = "cylinder",
    wheel_rpy: str = f"-{HALF_PI} 0 0",
    right_axis: str = "0 0 1",
    left_axis: str = "0 0 1",
    right_kind: str = "continuous",
    right_limits: tuple[float, float] | None = None,
    left_x: float = 0.0,
    extra_wheels: int = 0,
    rollers: bool = False,
    suspension: bool = False,
    elbow_limits: tuple[float, float] = (-2.5, 2.5),
    elbow_inertia: str = ROD,
    head_inertia: str = ROD,
    antenna: bool = False,
    head_x: float = 0.1,
) -> str:
    """Return the URDF text of the base robot with the quirks asked for."""
    parts = [
        '<?xml version="1.0"?>\n<robot name="quirkbot">\n',
        link("base_footprint", 0.0, 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'),
        link(
            "base_link",
            20.0,
            BOX,
            '<collision><origin xyz="0 0 0.1"/><geometry><box '
            'size="0.5 0.4 0.2"/></geometry></collision>',
        ),  # fmt: skip
        joint("base_footprint_joint", "fixed", "base_footprint", "base_link", f"0 0 {R}"),
    ]
    wheel_parent = "base_link"
    if suspension:
        parts += [link("suspension_link", 0.5),
                  joint("suspension_joint", "prismatic", "base_link", "suspension_link",
                        axis="0 0 1", limits=(-0.01, 0.01))]  # fmt: skip
        wheel_parent = "suspension_link"
    parts.append(wheel("right", -1.0, wheel_geometry, wheel_rpy, right_axis, right_kind,
                       right_limits, wheel_parent))  # fmt: skip
    parts.append(wheel("left", 1.0, wheel_geometry, wheel_rpy, left_axis, "continuous", None))
    parts[-1] = parts[-1].replace(f'xyz="0 {B} 0"', f'xyz="{left_x} {B} 0"')
    for i in range(extra_wheels):
        parts += [link(f"extra_wheel_{i}_link", 1.0, DISK),
                  joint(f"extra_wheel_{i}_joint", "continuous", "base_link",
                        f"extra_wheel_{i}_link", f"0.3 {B * (-1) ** i} 0", wheel_rpy)]  # fmt: skip
    if rollers:
        parts += [link("roller_link", 0.05, 'ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" '
                       'izz="1e-5"'),
                  joint("roller_joint", "continuous", "wheel_right_link", "roller_link",
                        f"{R} 0 0", axis="1 1 0")]  # fmt: skip
    for name, x in (("caster_front", 0.2), ("caster_back", -0.2)):
        parts += [link(f"{name}_link", 0.5, 'ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" '
                       'izz="1e-4"', '<collision><geometry><sphere radius="0.05"/></geometry>'
                       '</collision>'),
                  joint(f"{name}_joint", "fixed", "base_link", f"{name}_link",
                        f"{x} 0 {0.05 - R}")]  # fmt: skip
    if antenna:
        parts += [link("antenna_link", 1e-6, 'ixx="-3.5e-8" ixy="0" ixz="0" iyy="3.5e-8" '
                       'iyz="0" izz="9e-8"'),
                  joint("antenna_joint", "fixed", "base_link", "antenna_link",
                        "-0.2 0.1 0.2")]  # fmt: skip
    parts += [
        link("torso_link", 5.0),
        joint("torso_lift_joint", "prismatic", "base_link", "torso_link", "-0.05 0 0.3",
              limits=(0.0, 0.3)),
        link("head_link", 1.0, head_inertia),
        joint("head_joint", "revolute", "torso_link", "head_link", f"{head_x} 0 0.3",
              limits=(-1.2, 1.2)),
        link("arm_1_link", 2.0),
        joint("arm_1_joint", "revolute", "torso_link", "arm_1_link", "0.1 0 0.2",
              limits=(-2.5, 2.5)),
        link("arm_2_link", 2.0),
        joint("arm_2_joint", "revolute", "arm_1_link", "arm_2_link", "0 0 0.1", axis="0 1 0",
              limits=(-2.0, 2.0)),
        link("arm_3_link", 1.0, elbow_inertia),
        joint("arm_3_joint", "revolute", "arm_2_link", "arm_3_link", "0.3 0 0", axis="0 1 0",
              limits=elbow_limits),
        link("arm_tool_link", 0.0, 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'),
        joint("arm_tool_joint", "fixed", "arm_3_link", "arm_tool_link", "0.3 0 0"),
        "</robot>\n",
    ]  # fmt: skip
    return "".join(parts)


def write(folder: Path, name: str = "quirkbot.urdf", **quirks) -> Path:
    """Write :func:`quirkbot` with ``quirks`` to ``folder/name``; return the path."""
    path = folder / name
    path.write_text(quirkbot(**quirks))
    return path


def write_wheel_stl(path: Path, radius: float = R, width: float = 0.03, sides: int = 48,
                    turn: float = 0.0, shift: float = 0.0) -> None:  # fmt: skip
    """Write a binary STL prism of ``sides`` faces approximating a wheel along z, centred at
    z = ``shift`` (``sides`` 4 and ``turn`` pi/4: a block of half-side ``radius`` / sqrt(2))."""
    ring = [(radius * math.cos(2 * math.pi * k / sides + turn),
             radius * math.sin(2 * math.pi * k / sides + turn))
            for k in range(sides)]  # fmt: skip
    top, bottom = shift + width / 2, shift - width / 2
    triangles = []
    for k in range(sides):
        (x0, y0), (x1, y1) = ring[k], ring[(k + 1) % sides]
        triangles += [((0, 0, top), (x0, y0, top), (x1, y1, top)),
                      ((0, 0, bottom), (x1, y1, bottom), (x0, y0, bottom)),
                      ((x0, y0, bottom), (x1, y1, bottom), (x1, y1, top)),
                      ((x0, y0, bottom), (x1, y1, top), (x0, y0, top))]  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as out:
        out.write(b"\0" * 80 + struct.pack("<I", len(triangles)))
        for tri in triangles:
            out.write(struct.pack("<3f", 0.0, 0.0, 0.0))
            for vertex in tri:
                out.write(struct.pack("<3f", *vertex))
            out.write(b"\0\0")
