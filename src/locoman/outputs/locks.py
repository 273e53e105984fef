"""Exclusive locks on output paths, and the clean-up of what dead runs left behind.

A run locks every path it will write (:class:`OutputLock`) before its work
starts and keeps the lock until its last file is in place, so a second run
aimed at the same path is refused at once, naming the run that holds it.  The
lock is an ``flock`` on a small file in a per-user folder of the system's
temporary directory, keyed by the target's resolved absolute path: nothing is
created next to the target before there is something to write, and the kernel
releases the lock when its process ends, however it ends (SIGKILL too), so a
lock left by a killed run is stale by construction and simply taken over.

Temporary files and folders are named ``.locoman-tmp-<pid>-...`` (a result
being written) and ``.locoman-old-<pid>-...`` (a previous result moved aside
while the new one is renamed into place).  :func:`remove_stale_temporaries`
removes those whose process is gone, first moving an old result back where it
was if its replacement never arrived.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

from locoman.errors import OutputError

_TEMP_NAME = re.compile(r"^\.locoman-(tmp|old)-(\d+)-")
_HELD: dict[Path, OutputLock] = {}
"""Locks this process holds, by lock file: taking one again only counts."""


def temp_prefix(kind: str = "tmp") -> str:
    """Return the name prefix of this process's temporary entries (``tmp`` or ``old``)."""
    return f".locoman-{kind}-{os.getpid()}-"


def _lock_folder() -> Path:
    folder = Path(tempfile.gettempdir()) / f"locoman-locks-{os.getuid()}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        owner = folder.lstat().st_uid
    except OSError as error:
        raise OutputError(f"cannot create the lock folder '{folder}': {error.strerror}") from error
    if owner != os.getuid() or folder.is_symlink():
        raise OutputError(f"lock folder '{folder}' belongs to another user; remove it")
    return folder


def lock_file(target: str | Path) -> Path:
    """Return the file whose ``flock`` guards ``target`` (one per resolved absolute path)."""
    key = os.fsencode(os.path.realpath(os.path.abspath(target)))
    return _lock_folder() / hashlib.sha256(key).hexdigest()[:32]


def _same_file(fd: int, path: Path) -> bool:
    try:
        return os.fstat(fd).st_ino == os.stat(path).st_ino
    except FileNotFoundError:
        return False


class OutputLock:
    """An exclusive lock on one output path, from the up-front checks to the last write.

    Use it as a context manager.  Within one process the lock is re-entrant.

    :raises OutputError: another live run holds the lock (its pid, start time and
        command are named), or the lock file cannot be created.
    """

    def __init__(self, target: str | Path) -> None:
        self.target = Path(target)
        self.path = lock_file(target)
        self._fd: int | None = None
        self._depth = 0

    def acquire(self) -> OutputLock:
        """Return the lock, now held by this process (the same object if already held)."""
        held = _HELD.get(self.path)
        if held is not None:
            held._depth += 1
            return held
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip()
                os.close(fd)
                raise OutputError(
                    f"'{self.target}' is being written by another locoman run "
                    f"({holder or 'just starting'}); wait until it ends or choose another "
                    "output path"
                ) from None
            if _same_file(fd, self.path):
                break
            os.close(fd)  # its holder removed the file after we opened it: lock the new one
        command = " ".join(["locoman", *sys.argv[1:]])
        started = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}, started {started}: {command}\n".encode(), 0)
        self._fd, self._depth = fd, 1
        _HELD[self.path] = self
        return self

    def release(self) -> None:
        """Release the lock (the outermost release removes the lock file)."""
        self._depth -= 1
        if self._depth > 0 or self._fd is None:
            return
        fd, self._fd = self._fd, None
        _HELD.pop(self.path, None)
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(fd)

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        (_HELD.get(self.path) or self).release()


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _restore(holder: Path, folder: Path) -> None:
    """Move an old result parked in ``holder`` back into ``folder`` if nothing took its place."""
    for entry in holder.iterdir():
        destination = folder / entry.name
        if not (destination.exists() or destination.is_symlink()):
            entry.rename(destination)


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Return the temporary entries of dead locoman runs that were removed from ``folder``.

    An old result that an interrupted run had moved aside is put back first
    when its replacement never arrived; nothing of a live process is touched.
    """
    folder = Path(folder)
    removed: list[Path] = []
    with contextlib.suppress(OSError):
        entries = list(folder.iterdir())
        for entry in entries:
            match = _TEMP_NAME.match(entry.name)
            if match is None or _alive(int(match[2])):
                continue
            with contextlib.suppress(OSError):
                if match[1] == "old" and entry.is_dir() and not entry.is_symlink():
                    _restore(entry, folder)
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()
                removed.append(entry)
    return removed
