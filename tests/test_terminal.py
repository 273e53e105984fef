"""The progress bar and the messages that share stderr with it; the signals turned into
Interrupted, and the exit statuses they give."""

from __future__ import annotations

import io
import os
import signal
import time

import pytest

from locoman import terminal


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_message_after_an_unfinished_bar_starts_its_own_line(monkeypatch):
    screen = _Terminal()
    monkeypatch.setattr(terminal.sys, "stderr", screen)
    bar = terminal.Progress("line", width=10)
    bar(0.5)
    terminal.say("interrupted")
    bar = terminal.Progress("slant", width=10)
    bar(1.0)
    terminal.say("done")
    assert screen.getvalue().split("\n") == [
        "\r    line [#####-----]  50%",
        "locoman: interrupted",
        "\r   slant [##########] 100%",
        "locoman: done",
        "",
    ]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_raises_interrupted_once_and_the_handlers_come_back(sig):
    before = signal.getsignal(sig)
    with terminal.signals_as_interrupts():
        with pytest.raises(terminal.Interrupted) as caught:
            os.kill(os.getpid(), sig)
            time.sleep(0.01)  # the handler runs here
        os.kill(os.getpid(), sig)  # ignored: the clean-up is not interrupted again
        time.sleep(0.01)
    assert caught.value.exit_status == 128 + sig
    assert signal.getsignal(sig) == before
