"""Result directories and files written whole or not at all, and only where they may be.

Every result directory carries the marker file :data:`MARKER`; an HTML
animation starts with :data:`HTML_MARKER`.  Replacing (``force``) is allowed
only for a path that holds such a previous locoman result, never for a
symbolic link, a device, or a folder that holds a run's input.  The checks
(:func:`check_output_dir`, :func:`check_output_file`) create nothing, so they
can run before any work.

A result is written into a temporary sibling (``.locoman-tmp-<pid>-...``) and
renamed into place with signals held back, so an interrupted, killed or
failed run leaves the previous result or nothing, never half of one; what a
killed run left is cleaned up (or an old result restored) by the next write in
the same folder (:func:`~locoman.outputs.locks.remove_stale_temporaries`).
:func:`write_scenarios` writes several scenarios as one such unit.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import stat
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

import numpy as np

from locoman import __version__
from locoman.errors import OutputError, OutputExistsError
from locoman.outputs import figures as _figures
from locoman.outputs.locks import OutputLock, remove_stale_temporaries, temp_prefix
from locoman.outputs.report import metrics, timeseries, timeseries_columns
from locoman.sim.simulation import SimulationResult

MARKER = ".locoman-result"
"""File in every result directory: what ``force`` recognises as replaceable."""

HTML_MARKER = b"<!-- written by locoman -->\n"
"""First bytes of every HTML animation: what ``force`` recognises as replaceable."""

_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _reason(error: OSError) -> str:
    return error.strerror or str(error)


def _nearest_existing(path: Path) -> Path:
    for folder in (path, *path.parents):
        if folder.exists():
            return folder
    return Path("/")


def check_path_length(path: str | Path) -> None:
    """Return None if every component of ``path`` fits the file system's name limit.

    :raises OutputError: a component is longer than the limit (bytes), named.
    """
    path = Path(os.path.abspath(path))
    folder = _nearest_existing(path.parent)
    try:
        limit = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    for part in path.parts:
        if len(os.fsencode(part)) > limit:
            raise OutputError(
                f"path component '{part[:40]}...' is {len(os.fsencode(part))} bytes long; "
                f"the file system allows at most {limit}: choose a shorter name"
            )


def _check_folder(path: Path, what: str) -> None:
    """Raise OutputError unless ``path``'s folder exists or can be created, and is writable."""
    folder = _nearest_existing(path.absolute().parent)
    if not folder.is_dir():
        raise OutputError(f"cannot write {what} '{path}': '{folder}' is a file, not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write in '{folder}': permission denied; choose another place")


def _holds_input(folder: Path, inputs: Iterable[str | Path]) -> Path | None:
    root = Path(os.path.realpath(folder))
    for item in inputs:
        if Path(os.path.realpath(item)).is_relative_to(root):
            return Path(item)
    return None


def is_result(folder: str | Path) -> bool:
    """Return True if ``folder`` is a directory written by locoman (it carries :data:`MARKER`)."""
    return (Path(folder) / MARKER).is_file()


def check_output_dir(out_dir: str | Path, force: bool, inputs: Iterable[str | Path] = ()) -> None:
    """Return None if a result can be written to ``out_dir``; nothing is created.

    ``out_dir`` may be missing or an empty directory; with ``force`` it may also
    be a previous locoman result (:data:`MARKER`) that holds none of ``inputs``.

    :raises OutputExistsError: ``out_dir`` is not empty and ``force`` is off.
    :raises OutputError: ``out_dir`` is a symbolic link or not a directory, is not
        a locoman result, holds an input, or its folder cannot be written.
    """
    out_dir = Path(out_dir)
    check_path_length(out_dir)
    if out_dir.is_symlink():
        raise OutputError(
            f"output directory '{out_dir}' is a symbolic link; it is never replaced: give the "
            "directory it points to or another path"
        )
    if out_dir.exists():
        if not out_dir.is_dir():
            raise OutputError(
                f"output path '{out_dir}' exists and is not a directory; choose another path"
            )
        if any(out_dir.iterdir()):
            if not force:
                raise OutputExistsError(
                    f"output directory '{out_dir}' already exists and is not empty"
                )
            if not is_result(out_dir):
                raise OutputError(
                    f"output directory '{out_dir}' is not a locoman result (no {MARKER} file), "
                    "so it is never replaced; remove it yourself or choose another path"
                )
        held = _holds_input(out_dir, inputs)
        if held is not None:
            raise OutputError(
                f"output directory '{out_dir}' holds the run's input '{held}'; choose another path"
            )
    _check_folder(out_dir, "the results")


def check_output_file(path: str | Path, force: bool, marker: bytes = HTML_MARKER) -> None:
    """Return None if a file can be written to ``path``; nothing is created.

    An existing ``path`` is replaced only with ``force`` and only if it is a
    regular file that starts with ``marker`` (written by locoman).

    :raises OutputExistsError: ``path`` exists and ``force`` is off.
    :raises OutputError: ``path`` is a symbolic link, a directory, a device or
        another special file, a file locoman did not write, or not writable.
    """
    path = Path(path)
    check_path_length(path)
    if path.is_symlink():
        raise OutputError(f"'{path}' is a symbolic link; it is never replaced: choose another")
    if path.exists():
        mode = path.stat().st_mode
        if stat.S_ISDIR(mode):
            raise OutputError(f"'{path}' is a directory; give a file name")
        if not stat.S_ISREG(mode):
            raise OutputError(f"'{path}' is a device or special file, not a regular file")
        if not force:
            raise OutputExistsError(f"'{path}' already exists")
        with contextlib.suppress(OSError), path.open("rb") as file:
            if file.read(len(marker)) == marker:
                return _check_folder(path, "the file")
        raise OutputError(
            f"'{path}' was not written by locoman, so it is never replaced; choose another name"
        )
    _check_folder(path, "the file")


def check_distinct(out_dir: str | Path, files: Iterable[str | Path]) -> None:
    """Return None if none of ``files`` is ``out_dir`` or lies inside it.

    :raises OutputError: naming the file that would land in (or be) the result directory.
    """
    root = Path(os.path.realpath(out_dir))
    for file in files:
        if Path(os.path.realpath(file)).is_relative_to(root):
            raise OutputError(
                f"'{file}' is inside or equal to the result directory '{out_dir}', which is "
                "replaced as a whole; write it elsewhere"
            )


@contextlib.contextmanager
def signals_held():
    """Hold SIGINT, SIGTERM and SIGHUP back for the block; one that came is delivered after it."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _swap_into_place(staging: Path, target: Path) -> None:
    """Rename ``staging`` to ``target``; an existing ``target`` is moved away, then deleted."""
    with signals_held():
        if not (target.exists() or target.is_symlink()):
            staging.rename(target)
            return
        holder = Path(tempfile.mkdtemp(dir=staging.parent, prefix=temp_prefix("old")))
        target.rename(holder / target.name)
        try:
            staging.rename(target)
        except BaseException:
            (holder / target.name).rename(target)
            holder.rmdir()
            raise
    shutil.rmtree(holder, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _write_marker(folder: Path, contents: str) -> None:
    record = {"written_by": "locoman", "version": __version__, "contents": contents}
    (folder / MARKER).write_text(json.dumps(record, sort_keys=True) + "\n")


def _staged_write(
    out_dir: Path, force: bool, inputs: Iterable[str | Path], fill: Callable[[Path], None]
) -> Path:
    """Return ``out_dir`` after ``fill`` wrote the result into a staging directory renamed there."""
    check_output_dir(out_dir, force, inputs)
    with OutputLock(out_dir):
        parent = out_dir.absolute().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            remove_stale_temporaries(parent)
            staging = Path(tempfile.mkdtemp(dir=parent, prefix=temp_prefix("tmp")))
        except OSError as error:
            raise OutputError(f"cannot write in '{parent}': {_reason(error)}") from error
        try:
            staging.chmod(0o777 & ~_umask())  # mkdtemp makes it private; a result is not
            fill(staging)
            _swap_into_place(staging, out_dir)
        except OSError as error:
            shutil.rmtree(staging, ignore_errors=True)
            raise OutputError(f"cannot write '{out_dir}': {_reason(error)}") from error
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
    return out_dir


def _fill_result(
    folder: Path, result: SimulationResult, name: str, options: dict, extra: Mapping | None
) -> None:
    values = metrics(result, options["settle_time"])
    values["scenario"] = name
    values.update(extra or {})
    (folder / "metrics.json").write_text(json.dumps(values, indent=2, sort_keys=True) + "\n")
    np.savetxt(
        folder / "timeseries.csv",
        timeseries(result),
        delimiter=",",
        fmt="%.10g",
        header=",".join(timeseries_columns(result.arm.shape[1])),
        comments="",
    )
    if options["figures"]:
        _figures.paper_figures(
            result, name or None, folder, options["figure_format"], options["dpi"]
        )
    _write_marker(folder, "result")


def write_outputs(
    result: SimulationResult,
    out_dir: str | Path,
    *,
    figures: bool = True,
    force: bool = False,
    figure_format: str = "png",
    dpi: int = 150,
    name: str = "",
    settle_time: float = 5.0,
    inputs: Iterable[str | Path] = (),
    extra: Mapping | None = None,
) -> Path:
    """Return ``out_dir`` after writing ``metrics.json``, ``timeseries.csv``, the figures and
    the marker into it, all or nothing.

    :param name: scenario name; ``line``, ``slant`` and ``curve`` number the
        figures as the paper does.  Stored in ``metrics.json`` as ``scenario``.
    :param inputs: files the run read, which ``out_dir`` must not hold.
    :param extra: more entries for ``metrics.json`` (e.g. the run's flags).
    :raises OutputError: see :func:`check_output_dir`.
    """
    if figures:
        _figures.check_figure_settings(figure_format, dpi)
    options = {"figures": figures, "figure_format": figure_format, "dpi": dpi}
    options["settle_time"] = settle_time
    fill = lambda folder: _fill_result(folder, result, name, options, extra)  # noqa: E731
    return _staged_write(Path(out_dir), force, inputs, fill)


def write_scenarios(
    results: Mapping[str, SimulationResult],
    out_dir: str | Path,
    *,
    force: bool = False,
    figure_format: str = "png",
    dpi: int = 150,
    settle_time: float = 5.0,
    extras: Mapping[str, Mapping] | None = None,
) -> Path:
    """Return ``out_dir`` after writing one result folder per scenario in it, as one unit.

    Either every scenario of ``results`` is in place, or ``out_dir`` is as it was.
    """
    _figures.check_figure_settings(figure_format, dpi)
    options = {"figures": True, "figure_format": figure_format, "dpi": dpi}
    options["settle_time"] = settle_time

    def fill(folder: Path) -> None:
        for name, result in results.items():
            (folder / name).mkdir()
            _fill_result(folder / name, result, name, options, (extras or {}).get(name))
        _write_marker(folder, "scenarios: " + ", ".join(results))

    return _staged_write(Path(out_dir), force, (), fill)


def write_file(path: str | Path, data: bytes, force: bool = False) -> Path:
    """Return ``path`` after writing ``data`` to it whole (a temporary file renamed over it).

    :raises OutputError: see :func:`check_output_file`; also if ``data`` does
        not start with :data:`HTML_MARKER` and would replace a file.
    """
    path = Path(path)
    check_output_file(path, force)
    with OutputLock(path):
        try:
            remove_stale_temporaries(path.absolute().parent)
            fd, name = tempfile.mkstemp(dir=path.absolute().parent, prefix=temp_prefix("tmp"))
        except OSError as error:
            raise OutputError(
                f"cannot write '{path}': {_reason(error)}; check that its folder exists and "
                "is writable"
            ) from error
        try:
            with os.fdopen(fd, "wb") as file:
                file.write(data)
                file.flush()
                os.fsync(file.fileno())
            os.chmod(name, 0o666 & ~_umask())
            with signals_held():
                os.replace(name, path)
        except OSError as error:
            raise OutputError(f"cannot write '{path}': {_reason(error)}") from error
        finally:
            with contextlib.suppress(OSError):
                os.unlink(name)
    return path
