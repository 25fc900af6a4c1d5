"""Progress on stderr through tqdm: a bar that fits the terminal, plain lines when not a terminal.

The bar starts at the first update, not when the object is made: what comes before it
(compilation on a cold cache, building the scene, relaxation) gets a phase line instead, and
the time left is estimated from the loop alone.
"""

from __future__ import annotations

import sys
import time

from tqdm import tqdm

STEPS = 1000  # the bar counts in thousandths of the whole
# no n/total counts (thousandths mean nothing to a reader); the time left is the loop's
BAR = "{l_bar}{bar}| {elapsed}<{remaining}{postfix}"
LINE = "{desc}: {percentage:3.0f}% {elapsed}<{remaining}{postfix}"  # a log needs no bar


class ProgressBar:
    def __init__(self, label: str, stream=None, phase: str = "starting"):
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.t0 = time.perf_counter()
        self._bar = None
        self._last = -1.0  # the fraction of the last plain line (not a terminal)
        self._first = None  # (time, fraction) of the first update: where the loop's rate starts
        if phase:
            self.stream.write(f"{label}: {phase}...\n")
            self.stream.flush()

    def update(self, fraction: float, text: str = "") -> None:
        fraction = min(max(fraction, 0.0), 1.0)
        if self._first is None:
            self._first = (time.perf_counter(), int(fraction * STEPS))
        if self.tty:
            self._tty_update(fraction, text)
        elif fraction - self._last >= 0.1 or (fraction >= 1.0 > self._last):
            self._last = fraction
            t1, n1 = self._first
            line = tqdm.format_meter(int(fraction * STEPS), STEPS, time.perf_counter() - t1,
                                     prefix=self.label, postfix=text or None,
                                     initial=n1, bar_format=LINE)
            self.stream.write(line + "\n")
            self.stream.flush()

    def _tty_update(self, fraction: float, text: str) -> None:
        n = int(fraction * STEPS)
        if self._bar is None:  # from here on the rate (and the time left) is the loop's own
            self._bar = tqdm(total=STEPS, initial=n, desc=self.label, file=self.stream,
                             dynamic_ncols=True, leave=True, smoothing=0.1,
                             bar_format=BAR)
        self._bar.set_postfix_str(text, refresh=False)
        self._bar.update(n - self._bar.n)

    def _elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def close(self, text: str = "") -> None:
        if self._bar is not None:
            self._bar.close()
        self.stream.write(f"{self.label}: {text} in {self._elapsed():.1f}s\n")
        self.stream.flush()
