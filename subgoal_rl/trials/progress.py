"""Progress reporting for long batches of trials."""

from __future__ import annotations

import sys
import time

_open: list[bool] = [False]
"""Whether a progress line is open on the terminal (written with ``\\r``, not yet ended)."""


def end_line() -> None:
    """End an open progress line, so that the next message (say, "interrupted") starts a line."""
    if _open[0]:
        print(file=sys.stderr, flush=True)
        _open[0] = False


def pace(done: int, total: int, elapsed: float) -> str:
    """The rate and the time left of a batch, as ``", 27.1 trials/s, about 243 s left"``.

    Empty before the first second or the first finished trial (no rate to speak of); without
    the time left once the batch is done. The time left assumes the rate so far holds.
    """
    if elapsed < 1.0 or done <= 0:
        return ""
    rate = done / elapsed
    shown = f"{rate:.3g}" if rate < 1000 else f"{rate:.0f}"
    left = "" if done >= total else f", about {(total - done) / rate:.0f} s left"
    return f", {shown} trials/s{left}"


class ProgressLine:
    """Progress of a batch of trials: one status line on stderr, rewritten in place (``\\r``)
    on a terminal; elsewhere (a log file, a pipe) plain lines, one at every tenth of the batch;
    each with the trials done, the seconds so far, the rate and the time left (:func:`pace`).
    Call it with (done, total)."""

    def __init__(self, label: str) -> None:
        """Start the clock; ``label`` begins every line."""
        self.label = label
        self.start = time.monotonic()
        self.tty = sys.stderr.isatty()
        self.last_decile = -1
        self.width = 0

    def __call__(self, done: int, total: int) -> None:
        """Report that ``done`` of ``total`` trials are finished."""
        elapsed = time.monotonic() - self.start
        counts = f"{self.label}: {done}/{total} trials done"
        line = f"{counts}, {elapsed:.0f} s{pace(done, total, elapsed)}"
        if self.tty:
            finished = done == total
            padded = line.ljust(self.width)  # a shorter line blanks the end of the last one
            self.width = len(line)
            print(f"\r{padded}", end="\n" if finished else "", file=sys.stderr, flush=True)
            _open[0] = not finished
        elif done * 10 // total != self.last_decile or done == total:
            self.last_decile = done * 10 // total
            print(line, file=sys.stderr, flush=True)
