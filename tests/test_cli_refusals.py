"""Runs the command line refuses before any work, one class of hostile input per test: each
asserts the exit status, the one line, and that nothing was written or created."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from test_cli import assert_one_line_error, run

from locoman.outputs.output_checks import HTML_MARKER, MARKER

START = (0.6243, 0.0)
"""The planar 2-link arm's guided point at the start, (x, y) [m] (z is the arm's, 0.4 m)."""


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): (b"<dir>" if p.is_dir() else p.read_bytes())
        for p in sorted(folder.rglob("*"))
        if not p.is_symlink() and (p.is_dir() or p.is_file())
    }


def _csv(folder: Path, rows: list[tuple], name: str = "path.csv") -> Path:
    file = folder / name
    header = "t,x,y,z" if len(rows[0]) == 4 else "t,x,y"
    file.write_text("\n".join([header, *(",".join(map(str, r)) for r in rows)]) + "\n")
    return file


@pytest.fixture
def foreign(tmp_path) -> Path:
    """A folder of the user's: an input CSV and an unrelated file, no marker."""
    folder = tmp_path / "mine"
    folder.mkdir()
    _csv(folder, [(0, *START), (1, START[0], 0.1)])
    (folder / "notes.txt").write_text("keep me")
    return folder


def test_outputs_that_must_never_be_replaced(capsys, tmp_path, foreign):
    """--force replaces a previous locoman result only: not a user's folder (even one holding the
    run's own input), a symbolic link, a device, a directory given as a file, or an HTML page
    locoman did not write; --out and --html must not overlap."""
    link = tmp_path / "link"
    link.symlink_to(foreign)
    page = tmp_path / "mine.html"
    page.write_text("<html>my page</html>")
    cases = [
        (["--out", str(foreign), "--trajectory", str(foreign / "path.csv")], "not a locoman"),
        (["--out", str(link)], "symbolic link"),
        (["--out", str(tmp_path / "o"), "--html", "/dev/null"], "device or special file"),
        (["--out", str(tmp_path / "o"), "--html", str(foreign)], "is a directory"),
        (["--out", str(tmp_path / "o"), "--html", str(page)], "not written by locoman"),
        (["--out", str(tmp_path / "o"), "--html", str(tmp_path / "o" / "a.html")], "inside"),
        (["--out", str(tmp_path / "o"), "--html", str(tmp_path / "o")], "inside or equal"),
    ]
    before = _snapshot(tmp_path)
    for argv, words in cases:
        code, _, err = run(capsys, "simulate", "--duration", "1", "--force", *argv)
        assert_one_line_error(code, err, words)
    assert _snapshot(tmp_path) == before
    assert link.is_symlink() and Path("/dev/null").is_char_device()


def test_the_current_folder_is_never_replaced(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "simulate", "--duration", "1", "--out", ".", "--force")
    assert_one_line_error(code, err, "is or holds the current folder")
    assert not any(tmp_path.iterdir())


def test_a_result_carries_the_marker_and_force_replaces_it(capsys, tmp_path):
    out, html = tmp_path / "deep" / "run", tmp_path / "run.html"
    argv = ["simulate", "--duration", "1", "--out", str(out), "--html", str(html)]
    code, _, err = run(capsys, *argv)
    assert code == 0, err
    assert (out / MARKER).is_file() and html.read_bytes().startswith(HTML_MARKER)
    assert json.loads((out / "metrics.json").read_text())["flags"] == []
    code, _, err = run(capsys, *argv)
    assert_one_line_error(code, err, "already exists", "--force")
    code, _, err = run(capsys, *argv, "--force")
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep", "run.html"]


def test_output_paths_that_cannot_be_written(capsys, tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("a file")
    long = "x" * 300
    cases = [
        (["--out", str(blocker)], "exists and is not a directory"),
        (["--out", str(blocker / "sub" / "run")], "is a file, not a folder"),
        (["--out", str(tmp_path / long)], "300 bytes long"),
        (["--html", str(tmp_path / f"{long}.html"), "--out", str(tmp_path / "o")], "305 bytes"),
        (["--trajectory", str(tmp_path / f"{long}.csv"), "--out", str(tmp_path / "o")], "too long"),
    ]
    for argv, words in cases:
        code, _, err = run(capsys, "simulate", "--duration", "1", *argv)
        assert_one_line_error(code, err, words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


@pytest.mark.parametrize(
    ("rows", "extra", "words"),
    [
        ([(0, 100.0, 0.0), (1, 101.0, 0.0)], [], "99.8 m from the arm's base"),
        ([(0, *START), (1, 50.6, 0.0)], [], "faster than the platform's top speed 1 m/s"),
        ([(0, *START, 0.4), (10, *START, 3.0)], [], "height z = 3.000 m at t = 10.00 s"),
        ([(0, *START), (2, START[0], 0.1)], ["--hand-jump", "1", "1e6", "0"], "hand jump of 1e+06"),
    ],
)
def test_paths_the_arm_cannot_follow_are_refused(capsys, tmp_path, rows, extra, words):
    csv = _csv(tmp_path, rows)
    out = tmp_path / "new" / "never"  # no folder is made for a run refused on its input
    code, _, err = run(capsys, "simulate", "--trajectory", str(csv), "--out", str(out), *extra)
    assert_one_line_error(code, err, words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["path.csv"]


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--hand-jump", "30", "0.01", "0"], "--hand-jump acts at 30 s, not before the run's end"),
        (["--stale-odometry", "20", "1"], "--stale-odometry acts at 20 s"),
        (["--delay", "2001"], "--delay 2001 samples is not shorter than the run (2001 samples"),
        (["--window", "3000"], "--window 3000 samples"),
        (["--solver", "osqp"], "--solver is not supported by --controller paper (use it with"),
        (["--no-manipulability"], "--no-manipulability is not supported by --controller paper"),
        (["--seed", "3"], "--seed 3 would do nothing: it works with --noise or --drop only"),
        (["--friction", "0.5"], "--friction is not supported by --plant reduced (use it with"),
        (["--hand-jump", "-1", "0.01", "0"], "--hand-jump acts at -1 s, before the run's start"),
        (
            ["--plant", "mujoco", "--operator", "pull", "--physics-step", "0.003"],
            "--physics-step 0.003 s must divide the control period 0.01 s",
        ),
        (
            ["--plant", "mujoco", "--operator", "pull", "--physics-step", "1e-9"],
            "give --physics-step >= 1e-06 s",
        ),
        (["--omega-n", "-1"], "--omega-n must be a positive finite number, got -1.0"),
        (["--html-meshes", "collision"], "add --html FILE"),
        (["--duration", "1e12"], "give --duration <= "),
        (["--window", "100000", "--duration", "3600"], "GB of fit matrices; give --window <="),
        (["--dpi", "20000"], "integer in [10, 1200]"),
        (["--duration", "nan"], "'nan' is not a finite number > 0"),
        (["--duration", "0"], "'0' is not a finite number > 0"),
        (["--wheels", "a", "b"], "--wheels is set but --robot is not"),
        (["--arm", "puma", "--lock", "joint1"], "--lock is set but --robot is not"),
        (["--track", "0.3"], "--track is set but --robot is not"),
        (["--wheel-radius", "0.1"], "--wheel-radius is set but --robot is not"),
        (["--xacro-arg", "a:=b"], "--xacro-arg is set but --robot is not"),
        (["--robot", "tiago", "--arm", "puma"], "give either --arm (mounted on the LABMATE)"),
    ],
)
def test_options_that_would_do_nothing_or_not_fit_are_refused(capsys, tmp_path, argv, words):
    out = tmp_path / "never"
    try:
        code, _, err = run(capsys, "simulate", "--out", str(out), *argv)
    except SystemExit as exit_:  # argparse's own checks
        code, err = exit_.code, capsys.readouterr().err
    assert_one_line_error(code, err, words)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["bench", "--repeats", "0"], "--repeats: '0' is not an integer >= 1"),
        (["check-urdf", "x.urdf", "--wheels", "a", "b", "--wheel-radius", "inf"], "'inf' is not"),
        (["check-urdf", "x.urdf", "--wheels", "a", "b", "--wheel-radius", "-1"], "'-1' is not"),
    ],
)
def test_other_commands_refuse_bad_numbers(capsys, argv, words):
    with pytest.raises(SystemExit) as exit_:
        run(capsys, *argv)
    assert_one_line_error(exit_.value.code, capsys.readouterr().err, words)


def test_a_user_csv_named_like_a_scenario_is_not_titled_as_the_paper(capsys, tmp_path):
    csv = _csv(tmp_path, [(0, *START), (2, START[0], 0.1)], name="line.csv")
    out = tmp_path / "run"
    code, _, err = run(capsys, "simulate", "--trajectory", str(csv), "--out", str(out))
    assert code == 0, err
    figures = sorted(p.name for p in out.glob("*.png"))
    assert figures and not any(name.startswith("fig") for name in figures)
    assert json.loads((out / "metrics.json").read_text())["scenario"] == ""


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files without read permission")
def test_an_unreadable_csv_is_one_line(capsys, tmp_path):
    csv = _csv(tmp_path, [(0, *START), (2, START[0], 0.1)])
    csv.chmod(0)
    code, _, err = run(capsys, "simulate", "--trajectory", str(csv), "--out", str(tmp_path / "o"))
    assert_one_line_error(code, err, "cannot read", "path.csv")
