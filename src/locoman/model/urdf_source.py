"""Read a robot description as Pinocchio will parse it, with locoman errors on bad input.

:func:`read_description` expands a ``.xacro`` file, refuses a file that is not a
URDF (an MJCF or SDF ``.xml``) and resolves every mesh to an absolute path
(:mod:`locoman.model.packages`).  :func:`parse_models` builds the Pinocchio model
and its geometry models from that text; the URDF parser prints its real reason
for refusing a file on the process's standard error, so that stream is captured
at the file-descriptor level and its gist goes into locoman's one-line message.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import coal
import pinocchio as pin

from locoman.errors import ModelError, PackageError

from .packages import PackageResolver

_OTHER_FORMATS = {"mujoco": "an MJCF (MuJoCo) file", "sdf": "an SDF file"}


@dataclass
class Description:
    """A URDF's text with meshes resolved, its parsed XML root and what was noticed."""

    path: Path
    xml: str
    root: ET.Element
    notes: list[str] = field(default_factory=list)


@contextlib.contextmanager
def _packages_for_xacro(resolver: PackageResolver) -> Iterator[list[PackageError]]:
    """Let xacro's ``$(find PKG)`` look where locoman looks for packages (package folders
    given, ROS_PACKAGE_PATH, AMENT_PREFIX_PATH, the file's ancestors), not only in an
    installed ROS 2 index; yield the packages not found (xacro wraps the error)."""
    from xacro import substitution_args

    missing: list[PackageError] = []

    def find(name: str) -> str:
        folder = resolver.package_folder(name)
        if folder is None:
            missing.append(PackageError(
                f"'{resolver.urdf}': $(find {name}): package '{name}' not found next to the "
                "file, in ROS_PACKAGE_PATH or AMENT_PREFIX_PATH; give its folder, "
                f"package_dirs['{name}'] = DIR, or set ROS_PACKAGE_PATH",
                parameter="package_dirs",
            ))  # fmt: skip
            raise missing[-1]
        return str(folder)

    original = substitution_args._eval_find
    substitution_args._eval_find = find
    try:
        yield missing
    finally:
        substitution_args._eval_find = original


def _expand_xacro(path: Path, resolver: PackageResolver, arguments: Mapping[str, str]) -> str:
    try:
        import xacro
    except ImportError:
        raise ModelError(
            f"'{path}' is a xacro file and the xacro package is not installed; install it "
            f"(pip install xacro) or expand the file yourself (xacro {path.name} > robot.urdf)"
        ) from None
    try:
        with captured_stderr() as lines, _packages_for_xacro(resolver) as missing:
            document = xacro.process_file(str(path), mappings=dict(arguments))
            return document.toprettyxml(indent="  ")
    except Exception as exc:  # xacro raises its own, ROS's and XML errors alike
        if missing:
            raise missing[0] from None
        gist = _gist(lines) or " ".join(str(exc).split()) or type(exc).__name__
        raise ModelError(
            f"'{path}' is a xacro file that could not be expanded ({gist}); give its arguments "
            f"as xacro_args={{'NAME': 'VALUE'}}{_declared_arguments(path)} and its packages as "
            f"package_dirs['NAME'] = DIR, or expand it yourself (xacro {path.name} > robot.urdf) "
            "and load the result",
            parameter="xacro_args",
        ) from None


def _declared_arguments(path: Path) -> str:
    """Return ' (its arguments: NAME, default VALUE; ...)' of the xacro file's own
    ``<xacro:arg>`` declarations, or '' if it declares none."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return ""
    declared = [(e.get("name"), e.get("default")) for e in root.iter()
                if e.tag.rsplit("}", 1)[-1] == "arg" and e.get("name")]  # fmt: skip
    if not declared:
        return ""
    shown = "; ".join(f"{n}, default {d!r}" if d is not None else n for n, d in declared)
    return f" (its arguments: {shown})"


def _parse_xml(path: Path, text: str) -> ET.Element:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(f"'{path}' is not well-formed XML ({exc}); fix the file") from None
    if root.tag != "robot":
        kind = _OTHER_FORMATS.get(root.tag, f"an XML file whose root element is <{root.tag}>")
        raise ModelError(
            f"'{path}' is {kind}, not a URDF (root element <robot>); give the robot's URDF file"
        )
    if root.find("link") is None:
        raise ModelError(
            f"'{path}' has no <link>: it describes no robot (files like it hold xacro macros or "
            "properties for a robot's description to include); give the robot's own file"
        )
    _check_tree(path, root)
    return root


def _check_tree(path: Path, root: ET.Element) -> None:
    """Refuse joints that do not make a tree of the links (Pinocchio crashed on a loop).

    :raises ModelError: a link has two parent joints, or the joints close a loop.
    """
    links = {link.get("name") for link in root.findall("link")}
    parent_of: dict[str, tuple[str, str]] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        parent, child = (
            (joint.find(tag).get("link") if joint.find(tag) is not None else None)
            for tag in ("parent", "child")
        )
        if parent not in links or child not in links:
            continue  # Pinocchio's parser names the missing link
        if child in parent_of and parent_of[child][0] != name:  # (a repeated joint: the parser's)
            raise ModelError(
                f"'{path}' has a closed kinematic loop: link '{child}' is the child of both "
                f"joint '{parent_of[child][0]}' and joint '{name}'; a URDF describes a tree: "
                "remove one of the joints"
            )
        parent_of[child] = (name, parent)
    for start in parent_of:
        seen, link = {start}, start
        while link in parent_of:
            link = parent_of[link][1]
            if link in seen:
                raise ModelError(
                    f"'{path}' has a closed kinematic loop through joint "
                    f"'{parent_of[start][0]}': following the parents from link '{start}' comes "
                    "back to it; a URDF describes a tree: remove one joint of the loop"
                )
            seen.add(link)


def read_description(
    path: str | os.PathLike[str],
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
    xacro_args: Mapping[str, str] | None = None,
) -> Description:
    """Return the description at ``path`` with xacro expanded and every mesh path resolved.

    :param xacro_args: values of the xacro file's ``<xacro:arg>`` (``NAME:=VALUE``).

    :raises ModelError: missing file, not XML, not a URDF, xacro failure.
    :raises PackageError: a mesh that cannot be found (naming it and the package).
    """
    path = Path(path)
    try:
        found = path.is_file()
    except OSError as error:  # e.g. a name longer than the file system allows
        raise ModelError(f"cannot read URDF file '{path}': {error.strerror}") from None
    if not found:
        raise ModelError(f"URDF file '{path}' does not exist; check the path")
    notes = []
    resolver = PackageResolver(path, package_dirs)
    if path.suffix == ".xacro":
        text = _expand_xacro(path, resolver, xacro_args or {})
        given = "".join(f" {k}:={v}" for k, v in (xacro_args or {}).items())
        notes.append(f"note: expanded the xacro file '{path.name}'{given}")
    elif xacro_args:
        raise ModelError(
            f"xacro arguments {', '.join(xacro_args)} were given, but '{path}' is not a .xacro "
            "file; drop them or give the xacro file",
            parameter="xacro_args",
        )
    else:
        text = path.read_text(encoding="utf-8", errors="replace")
    root = _parse_xml(path, text)
    for link in root.findall("link"):
        for mesh in link.iter("mesh"):
            filename = mesh.get("filename")
            if filename:
                mesh.set("filename", str(resolver.resolve(filename, f"link '{link.get('name')}'")))
    return Description(path, ET.tostring(root, encoding="unicode"), root, notes)


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Yield a list that holds, on exit, the lines written to file descriptor 2 meanwhile."""
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            lines += sink.read().decode("utf-8", "replace").splitlines()


def _gist(lines: list[str]) -> str:
    """Return the parser's error lines without its source locations, joined by '; '."""
    kept = []
    for line in lines:
        text = line.strip()
        if not text or text.startswith("at line"):
            continue
        text = text.removeprefix("Error:").strip()
        if text and text not in kept and text != "joint xml is not initialized correctly":
            kept.append(text)
    return "; ".join(kept)


_COLLISION_MESHES = coal.CachedMeshLoader()
"""Collision meshes, read once per process (a file read again if it changed on disk), with
the bounding volumes Coal's distances use."""
_VISUAL_MESHES = coal.CachedMeshLoader(coal.BV_OBB)
"""Visual meshes, read once per process: drawn and measured (their vertices), never given to
a distance query, so their bounding-volume tree is the cheapest one Python can still read
(2.3x faster to build than the default for Vega's 290 000 visual vertices)."""


def parse_models(
    description: Description, root_joint: pin.JointModel | None = None
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """Return (model, collision, visual) of ``description``, optionally under ``root_joint``.

    :raises ModelError: naming the file and the parser's own reason.
    """

    def build(xml: str):
        model = pin.buildModelFromXML(xml) if root_joint is None else (
            pin.buildModelFromXML(xml, root_joint)
        )  # fmt: skip
        collision = pin.buildGeomFromUrdfString(
            model, xml, pin.GeometryType.COLLISION, mesh_loader=_COLLISION_MESHES
        )
        visual = pin.buildGeomFromUrdfString(
            model, xml, pin.GeometryType.VISUAL, mesh_loader=_VISUAL_MESHES
        )
        return model, collision, visual

    return _parsed(description, build)


def parse_kinematics(description: Description, root_joint: pin.JointModel) -> pin.Model:
    """Return the model of ``description`` under ``root_joint`` without its geometry (no
    mesh is read).

    :raises ModelError: naming the file and the parser's own reason.
    """
    return _parsed(description, lambda xml: pin.buildModelFromXML(xml, root_joint))


def _parsed(description: Description, build):
    try:
        with captured_stderr() as lines:
            return build(description.xml)
    except (ValueError, RuntimeError) as exc:
        gist = _gist(lines) or " ".join(str(exc).split()) or type(exc).__name__
        raise ModelError(
            f"'{description.path}' is not a valid URDF model ({gist}); fix the file (one root "
            "link, unique joint and link names, known joint types, numbers where numbers go)"
        ) from None
