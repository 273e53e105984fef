"""The carrying run's figures: both platforms' paths, the internal force, both manipulabilities.

Built as bare :class:`matplotlib.figure.Figure` objects in the style of
:mod:`locoman.outputs.figures`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from locoman.applications.carry.metrics import BOUND_FRACTION
from locoman.model.obstacles import Obstacle
from locoman.outputs.axis_clip import clip_y
from locoman.outputs.figures import _METADATA, _style, check_figure_settings, platform_outline
from locoman.outputs.obstacle_drawing import draw_footprints
from locoman.sim.world_result import WorldResult

CARRY_FIGURES = ("carry_paths", "carry_internal_force", "carry_manipulability")
"""File stems of the carrying run's figures."""

_ROLE_COLOURS = (("master", "C0"), ("slave", "C3"))


def _paths(ax, result: WorldResult, scene: PathScene, outlines: int = 6) -> None:
    hand = result.robots["master"].hand
    ax.plot(hand[:, 0], hand[:, 1], "k--", lw=1.0, label="operator's path")
    draw_footprints(ax, scene.obstacles, float(result.time[-1]))
    instants = np.linspace(0, len(result.time) - 1, outlines).astype(int)
    for role, colour in _ROLE_COLOURS:
        platform = result.robots[role].platform
        ax.plot(platform[:, 0], platform[:, 1], color=colour, label=f"{role} platform $P_c$")
        for k in instants:
            corners = platform_outline(*platform[k, :3])
            ax.add_patch(Polygon(corners, closed=True, fill=False, color=colour, alpha=0.5))
        if scene.closest is not None:  # where the two robots came closest: both, drawn bold
            k, distance, _ = scene.closest
            label = f"closest approach, {distance * 1e3:.1f} mm at {result.time[k]:.1f} s"
            ax.add_patch(Polygon(platform_outline(*platform[k, :3]), closed=True, fill=False,
                                 color=colour, lw=2.5,
                                 label=label if role == "master" else None))  # fmt: skip
    if scene.closest is not None:
        points = scene.closest[2]
        ax.plot(points[:, 0], points[:, 1], "k.-", ms=8, lw=1.5,
                label="the closest points then")  # fmt: skip
    grasps = [result.robots[role].grasp_point for role, _ in _ROLE_COLOURS]
    for k in instants:
        ends = np.array([grasps[0][k], grasps[1][k]])
        ax.plot(ends[:, 0], ends[:, 1], color="C1", lw=3.0, alpha=0.8)
    ax.plot([], [], color="C1", lw=3.0, label="object")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best")


def _internal_force(ax, result: WorldResult, weight: float) -> None:
    force = result.internal_force
    ax.plot(result.time, force, color="C0", label="internal force (+: squeeze)")
    bound = BOUND_FRACTION * weight
    for sign in (1.0, -1.0):
        ax.axhline(sign * bound, color="k", ls="--", lw=1.0)
    ax.plot([], [], "k--", lw=1.0, label=f"bound {BOUND_FRACTION:.0%} of the weight")
    for k, release in enumerate(result.info.get("releases", ())):
        ax.axvline(release.time, color="C3", lw=1.0,
                   label=f"a grasp let go ({release.force:.0f} N)" if k == 0 else None)  # fmt: skip
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force along the object [N]")
    ax.legend(loc="best")
    # a spike of a few samples (a grasp letting go) must not flatten the rest of the run
    limit = max(5.0 * bound, 1.5 * float(np.percentile(np.abs(force), 99)))
    clip_y(ax, result.time, force, -limit, limit, "N")


def _manipulability(ax, result: WorldResult) -> None:
    for role, colour in _ROLE_COLOURS:
        robot = result.robots[role]
        ax.plot(result.time, robot.manipulability / robot.w_max, color=colour, label=role)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("$w / w_{max}$")
    ax.set_ylim(bottom=0.0)
    ax.legend(loc="best")


@dataclass(frozen=True)
class PathScene:
    """What the paths figure draws beside the record: the obstacles, and the sample where
    the two robots came closest with that distance [m] and the (2, 3) witness points there
    (None: not marked)."""

    obstacles: Sequence[Obstacle] = ()
    closest: tuple[int, float, np.ndarray] | None = None


def carry_figures(
    result: WorldResult, weight: float, title: str, scene: PathScene = PathScene()
) -> dict[str, Figure]:
    """Return the three figures of the carrying run ``result``, keyed by file stem.

    :param weight: the object's weight [N] (the internal force's bound is a share of it).
    :param title: what the titles name the run by (e.g. ``"line, puma + puma, 10 kg bar"``).
    :param scene: the obstacles and the closest approach the paths figure draws.
    """
    draws = {
        "carry_paths": (lambda ax, r: _paths(ax, r, scene), "Both robots and the object"),
        "carry_internal_force": (
            lambda ax, r: _internal_force(ax, r, weight),
            "Internal force along the object",
        ),
        "carry_manipulability": (_manipulability, "Both arms' manipulability"),
    }
    figures = {}
    with _style():
        for stem in CARRY_FIGURES:
            draw, text = draws[stem]
            fig = Figure(layout="constrained")
            ax = fig.add_subplot()
            draw(ax, result)
            ax.set_title(f"{text}\n{title}")
            figures[stem] = fig
    return figures


def write_carry_figures(
    result: WorldResult, weight: float, title: str, out_dir: Path, fmt: str = "png",
    dpi: int = 150, scene: PathScene = PathScene(),
) -> list[Path]:  # fmt: skip
    """Return the paths of the carrying run's figures written into ``out_dir``."""
    check_figure_settings(fmt, dpi)
    paths = []
    for stem, fig in carry_figures(result, weight, title, scene).items():
        path = Path(out_dir) / f"{stem}.{fmt}"
        fig.savefig(path, dpi=dpi, metadata=_METADATA[fmt])
        paths.append(path)
    return paths
