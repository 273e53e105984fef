"""The paper's figures: files, formats, titles with the paper's numbers, outline geometry."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from conftest import assert_close
from test_report import synthetic_result

from locoman.errors import ParameterError
from locoman.outputs import figures

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

EXPECTED_STEMS = {
    "line": ["fig03_trajectory_Po", "fig04_reference_point", "fig05_manipulability",
             "fig06_joint_angles", "fig07_heading", "fig08_velocity_Po"],
    "slant": ["fig09_trajectory_Po", "fig10_reference_point", "fig11_manipulability",
              "fig12_joint_angles", "fig13_heading", "fig14_velocity_Po"],
    "curve": ["fig15_trajectory_Po", "fig16_reference_point", "fig17_manipulability",
              "fig18_joint_angles", "heading", "fig19_velocity_Po"],
    None: list(figures.FIGURES),
    "my_path": list(figures.FIGURES),
}  # fmt: skip


@pytest.mark.parametrize("scenario", list(EXPECTED_STEMS))
def test_figures_are_named_by_paper_figure(scenario):
    assert list(figures.build_figures(synthetic_result(), scenario)) == EXPECTED_STEMS[scenario]


def test_png_files_are_valid(tmp_path):
    paths = figures.paper_figures(synthetic_result(), "curve", tmp_path / "new")
    assert [p.name for p in paths] == [f"{s}.png" for s in EXPECTED_STEMS["curve"]]
    for path in paths:
        data = path.read_bytes()
        assert data[:8] == PNG_MAGIC, path.name
        assert len(data) > 10_000, f"{path.name} is only {len(data)} bytes"
    assert sorted((tmp_path / "new").iterdir()) == sorted(paths)
    assert plt.get_fignums() == []


def test_pdf_format(tmp_path):
    paths = figures.paper_figures(synthetic_result(), "slant", tmp_path, fmt="pdf")
    assert [p.suffix for p in paths] == [".pdf"] * 6
    assert all(p.read_bytes().startswith(b"%PDF") for p in paths)


def test_svg_format_is_reproducible(tmp_path):
    first = figures.paper_figures(synthetic_result(), "line", tmp_path / "a", fmt="svg")
    second = figures.paper_figures(synthetic_result(), "line", tmp_path / "b", fmt="svg")
    assert [p.name for p in first] == [f"{s}.svg" for s in EXPECTED_STEMS["line"]]
    assert all(p.read_bytes().startswith(b"<?xml") for p in first)
    assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]


@pytest.mark.parametrize("fmt, dpi", [("jpg", 150), ("png", 0), ("png", 72.5)])
def test_bad_format_or_dpi_is_refused(tmp_path, fmt, dpi):
    with pytest.raises(ParameterError, match="format|dpi"):
        figures.paper_figures(synthetic_result(), "line", tmp_path, fmt=fmt, dpi=dpi)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("scenario", ["line", "slant", "curve"])
def test_titles_carry_the_paper_figure_numbers(scenario):
    built = figures.build_figures(synthetic_result(), scenario)
    for stem, fig in built.items():
        (ax,) = fig.axes
        title = ax.get_title()
        if stem.startswith("fig"):
            assert title.startswith(f"Fig. {int(stem[3:5])}: "), title
            assert f"({scenario})" in title
        else:
            assert "not in the paper" in title
        assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel(), stem


def test_custom_scenario_titles_have_no_numbers():
    built = figures.build_figures(synthetic_result(), "my_path")
    assert all("Fig." not in fig.axes[0].get_title() for fig in built.values())
    assert all("(my_path)" in fig.axes[0].get_title() for fig in built.values())


def test_map_figures_have_equal_aspect():
    built = figures.build_figures(synthetic_result(), "line")
    for stem in ("fig03_trajectory_Po", "fig04_reference_point"):
        assert built[stem].axes[0].get_aspect() == 1.0


def test_trajectory_draws_the_requested_outlines():
    built = figures.build_figures(synthetic_result(), "line", outlines=5)
    assert len(built["fig03_trajectory_Po"].axes[0].patches) == 5


def test_reference_point_figure_draws_hand_smoothed_and_actual():
    result = synthetic_result()
    (ax,) = figures.build_figures(result, "line")["fig04_reference_point"].axes
    hand, smoothed, actual = ax.get_lines()
    assert smoothed.get_linestyle() == "--"
    assert_close(hand.get_xydata(), result.hand[:, :2], 0.0, "hand path")
    assert_close(actual.get_xydata(), result.reference_actual, 0.0, "actual P_r")


def test_manipulability_figure_shows_w_max_dotted():
    result = synthetic_result()
    (ax,) = figures.build_figures(result)["manipulability"].axes
    w_max = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    assert len(w_max) == 1 and np.all(np.asarray(w_max[0].get_ydata()) == result.w_max)


def test_outline_is_centred_on_p_c_with_the_notch_in_front():
    """The body box is centred on (x_c, y_c), its notch on the heading side."""
    x_c, y_c, phi = 1.0, -2.0, math.radians(30.0)
    corners = figures.platform_outline(x_c, y_c, phi, (0.8, 0.6))
    box = corners[[0, 1, 5, 6]]
    assert_close(box.mean(axis=0), [x_c, y_c], 1e-12, "box centre")
    heading = np.array([math.cos(phi), math.sin(phi)])
    along = (box - [x_c, y_c]) @ heading
    assert_close(np.sort(np.abs(along)), [0.4] * 4, 1e-12, "half length along the heading")
    notch = corners[3] - [x_c, y_c]
    assert_close(notch @ heading, 0.4 - 0.075, 1e-12, "notch tip inside the front edge")
    assert_close(notch @ [-heading[1], heading[0]], 0.0, 1e-12, "notch on the centre line")


@pytest.mark.parametrize("size", [(0.0, 0.76), (0.76,), (math.inf, 0.5)])
def test_bad_body_size_is_refused(size):
    with pytest.raises(ParameterError, match="body_size"):
        figures.build_figures(synthetic_result(), "line", body_size=size)
