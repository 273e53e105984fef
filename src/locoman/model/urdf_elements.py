"""The XML pieces of locoman's generated URDFs: shapes, inertials, joints, materials.

Numbers are written with 15 significant digits (exact for decimal inputs, stable against
last-bit round-off), so regeneration reproduces the shipped files byte for byte.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pinocchio as pin

Vec = tuple[float, float, float]
Shape = tuple[str, dict[str, str]]

ZERO: Vec = (0.0, 0.0, 0.0)

COLOURS: dict[str, tuple[float, float, float, float]] = {
    "labmate_body": (0.42, 0.5, 0.62, 1.0),
    "labmate_wheel": (0.08, 0.08, 0.08, 1.0),
    "labmate_caster": (0.55, 0.55, 0.55, 1.0),
    "arm_base": (0.8, 0.8, 0.82, 1.0),
    "arm_link": (1.0, 0.5, 0.05, 1.0),
}


def fmt(values: tuple[float, ...]) -> str:
    """Return the numbers as URDF text."""
    # 15 significant digits: exact for the decimal inputs, stable against last-bit
    # round-off; adding 0.0 turns -0.0 into 0.0.
    return " ".join(format(float(v) + 0.0, ".15g") for v in values)


def box(size: Vec) -> Shape:
    """Return a box shape [m]."""
    return "box", {"size": fmt(size)}


def cylinder(radius: float, length: float) -> Shape:
    """Return a cylinder shape [m]."""
    return "cylinder", {"radius": fmt((radius,)), "length": fmt((length,))}


def sphere(radius: float) -> Shape:
    """Return a sphere shape [m]."""
    return "sphere", {"radius": fmt((radius,))}


def moments(inertia: pin.Inertia) -> Vec:
    """Return the principal moments (the diagonal) of ``inertia`` [kg m^2]."""
    diagonal = inertia.inertia.diagonal()
    return (float(diagonal[0]), float(diagonal[1]), float(diagonal[2]))


def origin(element: ET.Element, xyz: Vec, rpy: Vec = ZERO) -> None:
    """Add an ``<origin>`` to ``element``."""
    ET.SubElement(element, "origin", xyz=fmt(xyz), rpy=fmt(rpy))


def materials(robot: ET.Element, *names: str) -> None:
    """Add the named materials of :data:`COLOURS` to ``robot``."""
    for name in names:
        material = ET.SubElement(robot, "material", name=name)
        ET.SubElement(material, "color", rgba=fmt(COLOURS[name]))


def link(robot: ET.Element, name: str) -> ET.Element:
    """Return a new ``<link>`` of ``robot``."""
    return ET.SubElement(robot, "link", name=name)


def inertial(link: ET.Element, mass: float, com: Vec, moments: Vec, rpy: Vec = ZERO) -> None:
    """Add a diagonal ``<inertial>`` (principal axes along ``rpy``) to ``link``."""
    inertial = ET.SubElement(link, "inertial")
    origin(inertial, com, rpy)
    ET.SubElement(inertial, "mass", value=fmt((mass,)))
    ixx, iyy, izz = fmt(moments).split()
    ET.SubElement(inertial, "inertia", ixx=ixx, ixy="0", ixz="0", iyy=iyy, iyz="0", izz=izz)


def shape(link: ET.Element, shape: Shape, xyz: Vec, material: str, rpy: Vec = ZERO) -> None:
    """Add ``shape`` to ``link`` as both its visual and its collision geometry."""
    kind, attributes = shape
    for tag in ("visual", "collision"):
        element = ET.SubElement(link, tag)
        origin(element, xyz, rpy)
        ET.SubElement(ET.SubElement(element, "geometry"), kind, attributes)
        if tag == "visual":
            ET.SubElement(element, "material", name=material)


def joint(
    robot: ET.Element,
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: Vec,
    rpy: Vec = ZERO,
    limit: tuple[float, float, float, float] | None = None,
    axis: Vec = (0.0, 0.0, 1.0),
) -> None:
    """Add a ``<joint>`` to ``robot`` (axis and limit where it moves)."""
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    origin(joint, xyz, rpy)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    if kind != "fixed":
        ET.SubElement(joint, "axis", xyz=fmt(axis))
    if limit is not None:
        lower, upper, effort, velocity = fmt(limit).split()
        ET.SubElement(joint, "limit", lower=lower, upper=upper, effort=effort, velocity=velocity)
