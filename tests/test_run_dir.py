"""Result directories and files: written whole or not at all, replaced only when locoman wrote
them, locked against a second run, and what dead runs left cleaned up."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_close
from test_report import STEPS, W_MAX, manipulability_ratio, synthetic_result

from locoman.errors import OutputError, OutputExistsError, ParameterError
from locoman.outputs import figures, output_checks, report, run_dir
from locoman.outputs.locks import OutputLock, remove_stale_temporaries
from locoman.outputs.output_checks import HTML_MARKER, MARKER
from locoman.terminal import Interrupted, signals_as_interrupts


def _expected_files(fmt: str = "png") -> set[str]:
    numbered = zip(range(3, 9), figures.FIGURES, strict=True)
    figs = {f"fig{n:02d}_{s}.{fmt}" for n, s in numbered}
    return {"metrics.json", "timeseries.csv", MARKER} | figs


def _leftovers(parent: Path) -> list[str]:
    return [p.name for p in parent.iterdir() if p.name.startswith(".locoman-")]


def _reaped_pid() -> int:
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


@pytest.fixture
def previous_result(tmp_path) -> Path:
    """Return a directory written by locoman earlier (without figures)."""
    return run_dir.write_outputs(synthetic_result(), tmp_path / "run", figures=False)


@pytest.fixture
def foreign_dir(tmp_path) -> Path:
    """Return a non-empty directory that locoman did not write."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("unrelated")
    return out


def test_write_outputs_writes_metrics_series_figures_and_the_marker(tmp_path):
    result = synthetic_result()
    out = run_dir.write_outputs(result, tmp_path / "run", name="line", extra={"flags": []})
    assert {p.name for p in out.iterdir()} == _expected_files()
    assert output_checks.is_result(out)
    values = json.loads((out / "metrics.json").read_text())
    assert values["scenario"] == "line" and values["flags"] == []
    assert values["max_tracking_error_m"] == report.metrics(result)["max_tracking_error_m"]
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t_s", "x_c_m", "y_c_m"] and header[8:10] == ["arm1_rad", "arm2_rad"]
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert table.shape == (STEPS, len(header))
    assert_close(table[:, header.index("phi_rad")], result.platform[:, 2], 1e-9, "phi column")
    assert_close(table[:, header.index("w")] / W_MAX, manipulability_ratio(result.time), 1e-9, "w")
    assert not _leftovers(tmp_path)


def test_output_directory_gets_the_usual_permissions(tmp_path):
    out = run_dir.write_outputs(synthetic_result(), tmp_path / "run", figures=False)
    mask = os.umask(0o022)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~mask


def test_failure_mid_write_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(run_dir._figures, "paper_figures", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        run_dir.write_outputs(synthetic_result(), tmp_path / "a" / "run", name="line")
    assert not (tmp_path / "a" / "run").exists() and not _leftovers(tmp_path / "a")


def test_failure_while_replacing_keeps_the_old_result(tmp_path, previous_result, monkeypatch):
    before = (previous_result / "metrics.json").read_bytes()
    monkeypatch.setattr(run_dir._figures, "paper_figures", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        run_dir.write_outputs(synthetic_result(), previous_result, force=True)
    assert (previous_result / "metrics.json").read_bytes() == before
    assert not _leftovers(tmp_path)


def test_a_result_is_refused_without_force_and_replaced_with_it(tmp_path, previous_result):
    with pytest.raises(OutputExistsError, match="already exists and is not empty"):
        run_dir.write_outputs(synthetic_result(), previous_result)
    run_dir.write_outputs(synthetic_result(), previous_result, force=True, name="line")
    assert {p.name for p in previous_result.iterdir()} == _expected_files()
    assert not _leftovers(tmp_path)


def test_force_never_replaces_what_locoman_did_not_write(tmp_path, foreign_dir):
    with pytest.raises(OutputError, match=f"not a locoman result \\(no {MARKER} file"):
        run_dir.write_outputs(synthetic_result(), foreign_dir, force=True, figures=False)
    assert [p.name for p in foreign_dir.iterdir()] == ["notes.txt"]


def test_force_never_replaces_a_result_that_holds_an_input(tmp_path, previous_result):
    csv = previous_result / "path.csv"
    csv.write_text("t,x,y\n0,0,0\n1,1,0\n")
    with pytest.raises(OutputError, match="holds the run's input .*path.csv"):
        run_dir.write_outputs(synthetic_result(), previous_result, force=True, inputs=[csv])
    assert csv.is_file()


def test_a_symbolic_link_is_never_replaced(tmp_path, previous_result):
    link = tmp_path / "link"
    link.symlink_to(previous_result)
    with pytest.raises(OutputError, match="symbolic link"):
        run_dir.write_outputs(synthetic_result(), link, force=True, figures=False)
    assert link.is_symlink() and output_checks.is_result(previous_result)


def test_checks_create_nothing_and_writing_creates_the_parents(tmp_path):
    out = tmp_path / "a" / "b" / "run"
    output_checks.check_output_dir(out, force=False)
    assert not (tmp_path / "a").exists()
    run_dir.write_outputs(synthetic_result(), out, figures=False)
    assert (out / "timeseries.csv").is_file()


def test_bad_places_are_output_errors_naming_them(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a directory")
    with pytest.raises(OutputError, match="file.txt' is a file, not a folder"):
        output_checks.check_output_dir(blocker / "sub" / "run", force=False)
    with pytest.raises(OutputError, match="exists and is not a directory"):
        output_checks.check_output_dir(blocker, force=True)
    with pytest.raises(OutputError, match="256 bytes long; the file system allows at most 255"):
        output_checks.check_output_dir(tmp_path / ("x" * 256), force=False)
    with pytest.raises(OutputError, match="inside or equal to the result directory"):
        output_checks.check_distinct(tmp_path / "run", [tmp_path / "run" / "anim.html"])
    with pytest.raises(ParameterError, match="png, svg, pdf"):
        run_dir.write_outputs(synthetic_result(), tmp_path / "run", figure_format="jpg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write in read-only directories")
def test_read_only_parent_is_an_output_error(tmp_path):
    parent = tmp_path / "locked"
    parent.mkdir()
    parent.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="cannot write in .*locked"):
            output_checks.check_output_dir(parent / "run", force=False)
    finally:
        parent.chmod(0o700)


def test_a_file_is_replaced_only_if_locoman_wrote_it(tmp_path):
    page = tmp_path / "run.html"
    run_dir.write_file(page, HTML_MARKER + b"<html>1</html>")
    with pytest.raises(OutputExistsError, match="already exists"):
        run_dir.write_file(page, HTML_MARKER + b"<html>2</html>")
    run_dir.write_file(page, HTML_MARKER + b"<html>2</html>", force=True)
    assert page.read_bytes().endswith(b"2</html>")
    mine = tmp_path / "mine.html"
    mine.write_text("<html>my page</html>")
    for target, words in [
        (mine, "not written by locoman"),
        (Path("/dev/null"), "device or special file"),
        (tmp_path, "is a directory"),
    ]:
        with pytest.raises(OutputError, match=words):
            run_dir.write_file(target, HTML_MARKER, force=True)
    assert mine.read_text() == "<html>my page</html>"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.html", "run.html"]


def test_scenarios_are_written_as_one_unit(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    results = {"line": synthetic_result(), "slant": synthetic_result()}
    run_dir.write_scenarios(results, out)
    assert output_checks.is_result(out) and all(output_checks.is_result(out / n) for n in results)
    before = (out / "line" / "metrics.json").read_bytes()
    calls = []

    def second_fails(result, name, *args):
        calls.append(name)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(run_dir._figures, "paper_figures", second_fails)
    with pytest.raises(OutputError, match="rep.*No space left"):
        run_dir.write_scenarios(results, out, force=True)
    assert (out / "line" / "metrics.json").read_bytes() == before
    assert not _leftovers(tmp_path)


HOLD = """
import sys, time
from locoman.outputs.locks import OutputLock
with OutputLock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(30)
"""


def test_a_lock_held_by_a_live_run_refuses_and_a_killed_run_leaves_none(tmp_path):
    target = tmp_path / "run"
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(target)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputError, match=f"another locoman run \\(pid {holder.pid}, started"):
            OutputLock(target).acquire()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=10)
        holder.stdout.close()
    with OutputLock(target) as lock, OutputLock(target):  # stale lock taken over; re-entrant
        assert lock.path.is_file()
    assert not lock.path.exists()


def test_what_a_dead_run_left_is_removed_and_an_old_result_restored(tmp_path):
    dead = _reaped_pid()
    staging = tmp_path / f".locoman-tmp-{dead}-abc"
    (staging / "half").mkdir(parents=True)
    (tmp_path / f".locoman-tmp-{dead}-def.html").write_text("half a page")
    parked = tmp_path / f".locoman-old-{dead}-ghi" / "run"
    parked.mkdir(parents=True)
    (parked / MARKER).write_text("{}")
    live = tmp_path / f".locoman-tmp-{os.getpid()}-jkl"
    live.mkdir()
    removed = remove_stale_temporaries(tmp_path)
    assert len(removed) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "run"]
    assert output_checks.is_result(tmp_path / "run")


def test_a_signal_during_the_swap_comes_after_it(tmp_path, previous_result, monkeypatch):
    """SIGTERM sent while the old result is being moved aside: the new one is put in place
    whole, the old one deleted, and only then is the run interrupted."""
    real_mkdtemp = run_dir.tempfile.mkdtemp

    def mkdtemp_then_signal(*args, **kwargs):
        folder = real_mkdtemp(*args, **kwargs)
        if Path(folder).name.startswith(".locoman-old-"):
            os.kill(os.getpid(), signal.SIGTERM)
        return folder

    monkeypatch.setattr(run_dir.tempfile, "mkdtemp", mkdtemp_then_signal)
    new = synthetic_result()
    new.wall_time_s = 99.0
    with pytest.raises(Interrupted), signals_as_interrupts():
        run_dir.write_outputs(new, previous_result, force=True, figures=False)
    assert json.loads((previous_result / "metrics.json").read_text())["wall_time_s"] == 99.0
    assert output_checks.is_result(previous_result) and not _leftovers(tmp_path)
