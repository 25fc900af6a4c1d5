"""The progress display: fits an 80-column terminal, leaves no stale characters, plain lines in a log."""

from __future__ import annotations

import fcntl
import io
import os
import re
import struct
import termios
import time

import pytest

from sphlab.progress import ProgressBar

TEXTS = [f"t={12.5 * k:.4g}" for k in range(1, 15)] + ["t=1"] * 6  # the text gets shorter


def _drive(stream, sleep=0.0):
    bar = ProgressBar("study paper", stream=stream)
    for k, text in enumerate(TEXTS, 1):
        bar.update(k / len(TEXTS), text + ": 12/40 runs: 10 ok, 0 failed, 2 unstable, 0 decoupled")
        time.sleep(sleep)
    bar.close("40 ok")


@pytest.fixture
def terminal():
    """A real terminal (a pty) 80 columns wide, and a reader of what was written to it."""
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    os.set_blocking(master, False)
    stream = open(slave, "w", buffering=1, closefd=True)

    def read():
        stream.flush()
        out = b""
        while True:
            try:
                out += os.read(master, 65536)
            except BlockingIOError:
                return out.decode()

    yield stream, read
    stream.close()
    os.close(master)


def test_terminal_updates_fit_80_columns_without_stale_characters(terminal):
    stream, read = terminal
    _drive(stream, sleep=0.11)  # tqdm redraws at most every 0.1 s
    out = read().replace("\r\n", "\n").replace("\x1b[A", "")
    lines = out.split("\n")
    assert lines[0] == "study paper: starting..."
    frames = [f for f in re.split(r"\r", "\n".join(lines[1:-2])) if f]
    assert len(frames) >= 10  # redrawn in place, not a new line per update
    assert max(len(f) for f in frames) <= 80
    # every redraw covers the one before it: no characters of a longer line are left over
    for before, after in zip(frames, frames[1:]):
        assert len(after.rstrip("\n")) >= len(before.rstrip("\n").rstrip()), (before, after)
    assert lines[-2].startswith("study paper: 40 ok in ")


def test_log_gets_a_few_plain_lines_and_a_phase_line():
    log = io.StringIO()  # not a terminal
    _drive(log)
    lines = log.getvalue().splitlines()
    assert lines[0] == "study paper: starting..."
    assert "\r" not in log.getvalue()
    assert 8 <= len(lines) - 2 <= 11  # about one per tenth, not one per update (20)
    assert lines[1].endswith("2 unstable, 0 decoupled")  # a log keeps the whole line
    assert re.match(r"study paper: 100% \d\d:\d\d<00:00", lines[-2])
