#!/usr/bin/env python
"""Regenerate the robot descriptions in the repository's urdf/ folder from locoman's parameters.

Run after changing :mod:`locoman.model.parameters`, :mod:`locoman.model.puma` or
:mod:`locoman.model.urdf_generation`; the tests check that the shipped files match.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from locoman.model.urdf_generation import generate_all

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


def main() -> None:
    """Return None after writing the five URDF files (default: the repository's urdf/)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=URDF_DIR, help="output folder")
    for path in generate_all(parser.parse_args().out):
        print(path)


if __name__ == "__main__":
    main()
