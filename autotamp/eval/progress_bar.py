"""A one-line progress bar: done/total, success so far, errors, ETA and cost so far."""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"


class Progress:
    """Redraws in place on a terminal; elsewhere (logs, CI) prints a line every ``every`` seconds.

    :meth:`begin` prints an opening line (how many pairs, how many done
    already) and :meth:`close` a summary line, even when nothing was left to run.
    """

    def __init__(
        self, total: int, *, done: int = 0, stream: TextIO | None = None, every: float = 30.0
    ):
        self.total = total
        self.done = done
        self.skipped = done
        self.successes = 0
        self.finished = 0
        self.cost = 0.0
        self.errors = 0
        self.stream = stream or sys.stderr
        self.every = every
        self.start = time.monotonic()
        self.last_drawn = self.start
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def begin(self, total: int, done: int) -> None:
        """The opening line: ``N pairs, K done already, M to run``."""
        self.total, self.done, self.skipped = total, done, done
        self.start = self.last_drawn = time.monotonic()
        left = total - done
        self.stream.write(
            f"{total} pair{'s' if total != 1 else ''}, {done} done already, {left} to run\n"
        )
        self.stream.flush()

    def update(self, success: bool, cost: float | None, *, error: bool = False) -> None:
        """One more pair finished; an ``error`` pair does not count in the success rate."""
        self.done += 1
        if error:
            self.errors += 1
        else:
            self.finished += 1
            self.successes += bool(success)
        self.cost += cost or 0.0
        now = time.monotonic()
        if self.tty or now - self.last_drawn >= self.every or self.done == self.total:
            self.last_drawn = now
            self.draw()

    def line(self) -> str:
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "-" * (width - filled)
        rate = 100.0 * self.successes / self.finished if self.finished else 0.0
        elapsed = time.monotonic() - self.start
        remaining = self.total - self.done
        ran = self.finished + self.errors
        eta = elapsed / ran * remaining if ran else 0.0
        errors = f"  errors {self.errors}" if self.errors else ""
        return (
            f"[{bar}] {self.done}/{self.total}  success {rate:.1f}%{errors}  "
            f"ETA {_duration(eta)}  cost ${self.cost:.2f}"
        )

    def draw(self) -> None:
        end = "" if self.tty and self.done < self.total else "\n"
        prefix = "\r" if self.tty else ""
        self.stream.write(prefix + self.line() + end)
        self.stream.flush()

    def summary(self) -> str:
        """``ran 12 of 40 pairs in 1m02s: 10 succeeded, 1 failed, 1 could not run; 28 ...``."""
        ran = self.finished + self.errors
        if not ran:
            return f"nothing left to run: all {self.total} pairs were done already"
        failed = self.finished - self.successes
        errors = f", {self.errors} could not run" if self.errors else ""
        before = f"; {self.skipped} were done already" if self.skipped else ""
        return (
            f"ran {ran} of {self.total} pairs in "
            f"{_duration(time.monotonic() - self.start)}: {self.successes} succeeded, "
            f"{failed} failed{errors}{before}"
        )

    def close(self) -> None:
        end = "\n" if self.tty and self.done < self.total else ""
        self.stream.write(f"{end}{self.summary()}\n")
        self.stream.flush()
