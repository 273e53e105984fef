"""Where the meshes of a robot description are: ``package://`` URIs and relative paths.

A URDF names its meshes ``package://PKG/rest``, ``file:///abs/path`` or a path
relative to the file.  :class:`PackageResolver` finds ``PKG`` in this order:

1. the folders given explicitly (``{"PKG": "/path/to/PKG"}``);
2. ``ROS_PACKAGE_PATH`` (each entry is a package folder or holds package folders);
3. ``AMENT_PREFIX_PATH`` and ``CMAKE_PREFIX_PATH`` (``prefix/share/PKG``);
4. the URDF's own folder and its ancestors (a folder named ``PKG``, or holding one, or
   ``share/PKG`` below it): a description shipped inside its package resolves as is.

A folder counts as package ``PKG`` when its name is ``PKG`` or its ``package.xml``
says ``<name>PKG</name>``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

from locoman.errors import PackageError, ParameterError

_ENV_LISTS = ("ROS_PACKAGE_PATH",)
_ENV_PREFIXES = ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH")


def parse_package_dirs(items: list[str] | None) -> dict[str, Path]:
    """Return {package: folder} from ``NAME=DIR`` strings, each folder checked to exist."""
    out: dict[str, Path] = {}
    for item in items or ():
        name, sep, folder = item.partition("=")
        if not sep or not name.strip() or not folder.strip():
            raise ParameterError(
                f"package folder '{item}' must read NAME=DIR (e.g. tiago_description=/opt/"
                "tiago_description)"
            )
        path = Path(folder.strip()).expanduser()
        if not path.is_dir():
            raise ParameterError(f"package folder '{path}' for '{name}' is not a directory")
        out[name.strip()] = path
    return out


def parse_xacro_args(items: list[str] | None) -> dict[str, str]:
    """Return {name: value} from xacro's ``NAME:=VALUE`` strings."""
    out: dict[str, str] = {}
    for item in items or ():
        name, sep, value = item.partition(":=")
        if not sep or not name.strip():
            raise ParameterError(f"xacro argument '{item}' must read NAME:=VALUE (e.g. tool:=none)")
        out[name.strip()] = value
    return out


def _package_name(folder: Path) -> str | None:
    manifest = folder / "package.xml"
    if not manifest.is_file():
        return None
    try:
        name = ET.parse(manifest).getroot().findtext("name")
    except ET.ParseError:
        return None
    return name.strip() if name else None


def _is_package(folder: Path, name: str) -> bool:
    return folder.is_dir() and (folder.name == name or _package_name(folder) == name)


class PackageResolver:
    """Turns the mesh file names of one URDF into paths on this machine.

    :param urdf: the description's file (its folder anchors relative paths).
    :param explicit: {package: folder} given by the user; searched first.
    """

    def __init__(self, urdf: Path, explicit: Mapping[str, str | os.PathLike[str]] | None = None):
        self.urdf = Path(urdf).resolve()
        self.explicit = {k: Path(v) for k, v in (explicit or {}).items()}
        self._found: dict[str, Path | None] = {}

    def candidates(self, name: str) -> list[Path]:
        """Return the folders searched for package ``name``, in order."""
        out = [self.explicit[name]] if name in self.explicit else []
        for var in _ENV_LISTS:
            for entry in filter(None, os.environ.get(var, "").split(os.pathsep)):
                out += [Path(entry), Path(entry) / name]
        for var in _ENV_PREFIXES:
            for entry in filter(None, os.environ.get(var, "").split(os.pathsep)):
                out.append(Path(entry) / "share" / name)
        for ancestor in self.urdf.parents:
            out += [ancestor, ancestor / name, ancestor / "share" / name]
        return out

    def package_folder(self, name: str) -> Path | None:
        """Return the folder of package ``name``, or None if no candidate is that package."""
        if name not in self._found:
            explicit = self.explicit.get(name)
            hits = [c for c in self.candidates(name) if c == explicit or _is_package(c, name)]
            self._found[name] = hits[0] if hits else None
        return self._found[name]

    def resolve(self, filename: str, where: str) -> Path:
        """Return the existing file that ``filename`` (a URI or path) names.

        :param where: the element that names it (e.g. "link 'wheel'"), for the message.
        :raises PackageError: naming the mesh, the package and how to tell locoman where it is.
        """
        fix = "install the meshes or point the package to the folder that has them"
        if "$(" in filename:
            raise PackageError(
                f"'{self.urdf}': mesh '{filename}' of {where} holds an unexpanded xacro "
                "substitution: the file is a part of a xacro description; give the xacro file "
                "that includes it"
            )
        if filename.startswith("package://"):
            name, _, rest = filename[len("package://") :].partition("/")
            if not name:
                raise PackageError(
                    f"'{self.urdf}': mesh '{filename}' of {where} names no package (an empty "
                    f"name before the third '/'); write it 'package://{rest}' in the file"
                )
            folder = self.package_folder(name)
            if folder is None:
                raise PackageError(
                    f"'{self.urdf}': mesh '{filename}' of {where}: package '{name}' not found "
                    "next to the file, in ROS_PACKAGE_PATH or AMENT_PREFIX_PATH; give its folder, "
                    f"package_dirs['{name}'] = DIR, or set ROS_PACKAGE_PATH",
                    parameter="package_dirs",
                )
            path = folder / rest
        elif filename.startswith("file://"):
            path = Path(filename[len("file://") :])
            fix = "the file names a mesh on another machine: install it there or edit the path"
        else:
            path = self.urdf.parent / filename
            fix = "the mesh is missing beside the description: install it there"
        if not path.is_file():
            raise PackageError(
                f"'{self.urdf}': mesh '{filename}' of {where} resolves to '{path}', which does "
                f"not exist; {fix}"
            )
        return path
