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
    """Redraws in place on a terminal; elsewhere (logs, CI) prints a line every ``every`` pairs."""

    def __init__(self, total: int, *, done: int = 0, stream: TextIO | None = None, every: int = 10):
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
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, success: bool, cost: float | None, *, error: bool = False) -> None:
        """One more pair finished; an ``error`` pair does not count in the success rate."""
        self.done += 1
        if error:
            self.errors += 1
        else:
            self.finished += 1
            self.successes += bool(success)
        self.cost += cost or 0.0
        if self.tty or (self.finished + self.errors) % self.every == 0 or self.done == self.total:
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

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
