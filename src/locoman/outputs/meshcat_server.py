"""A private meshcat server process that cannot outlive the run that started it.

meshcat's own start-up (``meshcat.Visualizer()`` without a URL) leaves its
server running when the Python process is terminated by a signal or killed.
:func:`start_server` starts the same server (``python -m
meshcat.servers.zmqserver``) with the kernel's parent-death signal set
(``PR_SET_PDEATHSIG``, Linux), so the server gets SIGTERM when its parent ends,
however it ends; :func:`stop_server` ends it on the ordinary paths.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import signal
import subprocess
import sys

from locoman.errors import OutputError

_PR_SET_PDEATHSIG = 1
_ZMQ_URL = re.compile(r"^zmq_url=(\S+)$")


def _end_with(parent: int) -> None:
    """In the child, before exec: ask for SIGTERM when the parent ends (or end now if it has)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM))
    if os.getppid() != parent:
        os._exit(1)


def start_server() -> tuple[subprocess.Popen, str]:
    """Return a started meshcat server process and its ZMQ address (``tcp://...``).

    :raises OutputError: the server ended before it announced its address.
    """
    parent = os.getpid()
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        preexec_fn=lambda: _end_with(parent),
    )
    try:
        for line in process.stdout:
            match = _ZMQ_URL.match(line.decode("utf-8", "replace").strip())
            if match:
                return process, match[1]
        raise OutputError(
            f"the meshcat server ended with status {process.wait()} before it started; "
            "check that meshcat is installed (pip install meshcat)"
        )
    except BaseException:
        stop_server(process)
        raise


def stop_server(process: subprocess.Popen | None) -> None:
    """Return None once ``process`` (a server from :func:`start_server`) has ended."""
    if process is None:
        return
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    if process.stdout is not None:
        process.stdout.close()
