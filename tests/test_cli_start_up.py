"""The command starts fast: importing it and building its parser import no numerical library."""

from __future__ import annotations

import subprocess
import sys

NUMERICAL = ("numpy", "scipy", "pinocchio", "mujoco", "numba", "matplotlib")


def test_building_the_parser_imports_no_numerical_library():
    code = (
        "import sys, locoman.cli as cli; cli.build_parser(); "
        f"print(','.join(m for m in {NUMERICAL!r} if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "", f"imported at start-up: {done.stdout.strip()}"


def test_the_carry_choices_are_the_librarys():
    from locoman.applications.carry import choices as command
    from locoman.applications.carry import scenario, world

    assert command.CARRY_PATHS == scenario.CARRY_PATHS
    assert command.SLAVE_PLATFORMS == scenario.SLAVE_PLATFORMS
    assert command.OBJECTS == tuple(world.OBJECTS)
    assert command.CONTROLLERS == scenario.CONTROLLERS
