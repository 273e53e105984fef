"""Descriptions made for simulators that move the base by virtual joints, read as a real base.

Some published descriptions (ManiSkill's ``fetch.urdf``) move the platform on massless
virtual joints under the root, x and y slides and a yaw hinge, and fix the driving
wheels, because their simulator drives the base kinematically.  locoman adds that planar
motion itself and needs the wheels turning, so :func:`read_as_real_base` edits the
parsed description, with one note for each change:

- the virtual joints and their massless links are removed: the platform link below them
  becomes the root;
- driving wheels named by the user that are ``fixed`` in such a file but declare an
  ``<axis>`` turn about it (``continuous``).

Virtual joints that carry mass, or wheels without an axis, are left alone (the usual
refusals then say what is wrong).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from .inertia import NEGLIGIBLE_MASS
from .joints import joint_motion

_PLANAR = {"prismatic", "revolute", "continuous"}


def _vector(element: ET.Element | None, attribute: str, default: str) -> np.ndarray:
    text = default if element is None else element.get(attribute, default)
    try:
        return np.array([float(x) for x in text.split()])
    except ValueError:
        return np.full(3, np.nan)


def _moves_in_plane(joint: ET.Element) -> bool:
    """Return True for a slide along the floor or a turn about the vertical at the origin."""
    origin = joint.find("origin")
    if not np.allclose(_vector(origin, "rpy", "0 0 0"), 0.0):
        return False
    axis = _vector(joint.find("axis"), "xyz", "1 0 0")
    axis = axis / (np.linalg.norm(axis) or 1.0)
    if joint.get("type") == "prismatic":
        return abs(axis[2]) < 1e-9
    return abs(abs(axis[2]) - 1.0) < 1e-9 and np.allclose(_vector(origin, "xyz", "0 0 0"), 0.0)


def _massless(link: ET.Element | None) -> bool:
    mass = None if link is None else link.find("inertial/mass")
    return mass is None or float(mass.get("value", "0")) <= NEGLIGIBLE_MASS


def _virtual_chain(root: ET.Element) -> tuple[list[ET.Element], str] | None:
    """Return (the virtual joints from the root link, the platform link), or None."""
    joints = [j for j in root.findall("joint") if j.find("parent") is not None
              and j.find("child") is not None]  # fmt: skip
    children = {j.find("child").get("link") for j in joints}
    links = {link.get("name"): link for link in root.findall("link")}
    tops = [name for name in links if name not in children]
    if len(tops) != 1:
        return None
    chain, current = [], tops[0]
    while True:
        below = [j for j in joints if j.find("parent").get("link") == current]
        if len(below) != 1 or below[0].get("type") not in _PLANAR or not _moves_in_plane(below[0]):
            break
        if not _massless(links.get(current)):
            return None
        chain.append(below[0])
        current = below[0].find("child").get("link")
    kinds = [j.get("type") == "prismatic" for j in chain]
    if len(chain) < 2 or sum(kinds) < 1 or len(chain) - sum(kinds) != 1:
        return None  # a base needs slides and exactly one turn: x, y, yaw
    return chain, current


def read_as_real_base(root: ET.Element, wheels: Iterable[str]) -> list[str]:
    """Edit ``root`` (a parsed URDF) in place as described above; return the notes.

    Nothing changes in a file without virtual base joints or without the named wheels.
    """
    notes, wheels = [], set(wheels)
    if not wheels <= {j.get("name") for j in root.findall("joint")}:
        return notes  # wheels it does not have: the refusal names its virtual joints
    found = _virtual_chain(root)
    if found is not None:
        chain, platform = found
        names = {j.get("name") for j in chain}
        dropped = [j.find("parent").get("link") for j in chain]
        for joint in chain:
            root.remove(joint)
        for link in root.findall("link"):
            if link.get("name") in dropped:
                root.remove(link)
        notes.append(
            f"note: {', '.join(sorted(names))} move the platform on virtual joints (massless "
            f"links {', '.join(dropped)}): removed, locoman's planar joint moves '{platform}'"
        )
    fixed = []
    for joint in root.findall("joint") if found is not None else ():
        if joint.get("name") in wheels and joint.get("type") == "fixed":
            if joint.find("axis") is not None:
                joint.set("type", "continuous")
                fixed.append(joint.get("name"))
    if fixed:
        notes.append(
            f"note: wheel joints {', '.join(fixed)} are fixed in the file (a simulator's "
            "kinematic base): made continuous about their <axis>"
        )
    return notes


def virtual_base_joints(model: pin.Model) -> list[str]:
    """Return the joints right under the platform that move it in the plane: a revolute
    about the vertical and prismatic joints along the floor, chained (a base modelled
    kinematically, as the Robotics Toolbox models Frankie's), or [] if there are none."""
    found: list[str] = []
    kinds: list[str] = []
    parent = 1
    while True:
        children = [j for j in range(2, model.njoints) if model.parents[j] == parent]
        if len(children) != 1 or model.joints[children[0]].nv != 1:
            break
        j = children[0]
        kind, axis = joint_motion(model, j)
        axis = model.jointPlacements[j].rotation @ axis
        turns = kind == "revolute" and abs(axis[2]) > 1.0 - 1e-6
        slides = kind == "prismatic" and abs(axis[2]) < 1e-6
        if not (turns or slides) or (turns and any(k == "revolute" for k in kinds)):
            break  # one turn and slides along the floor: past them is the arm
        kinds.append(kind)
        found.append(model.names[j])
        parent = j
    return found if len(found) >= 2 else []
