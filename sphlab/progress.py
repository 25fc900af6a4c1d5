"""A dependency-free progress bar on stderr (a line per update when stderr is not a terminal)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    def __init__(self, label: str, width: int = 30, stream=None):
        self.label, self.width = label, width
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.tty = self.stream.isatty()
        self._last = -1.0

    def update(self, fraction: float, text: str = "") -> None:
        fraction = min(max(fraction, 0.0), 1.0)
        if not self.tty and fraction - self._last < 0.1 and fraction < 1.0:
            return
        self._last = fraction
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
        fill = int(round(self.width * fraction))
        line = (f"{self.label} [{'#' * fill}{'.' * (self.width - fill)}] {100 * fraction:5.1f}% "
                f"{text} elapsed {elapsed:.0f}s left {eta:.0f}s")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        self.stream.flush()

    def close(self, text: str = "") -> None:
        elapsed = time.perf_counter() - self.t0
        self.stream.write(("\n" if self.tty else "") + f"{self.label}: {text} in {elapsed:.1f}s\n")
        self.stream.flush()
