"""The results file: one JSON line per finished pair, safe against being killed at any moment.

Each row is written with a single ``write`` on a file opened for appending,
then flushed to disk, so a ``kill -9`` leaves either the whole line or none
of it. A torn last line (power loss, a full disk) is cut off when the file is
opened again; every complete line before it is kept.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from autotamp.eval.errors import is_error

KEY_FIELDS = ("method", "scenario", "case", "model")


def row_key(row: dict[str, Any]) -> tuple:
    return tuple(row.get(f) for f in KEY_FIELDS)


def settled(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per pair: its result if it has one, else its latest error.

    A pair that errored and was rerun has both rows in the file; only the
    result counts. Duplicate results (from runs that shared a directory before
    it was locked) count once: the first one.
    """
    chosen: dict[tuple, dict[str, Any]] = {}
    for row in rows:
        key = row_key(row)
        kept = chosen.get(key)
        if kept is None or is_error(kept):
            chosen[key] = row
    return list(chosen.values())


class ResultStore:
    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._repair()

    def _repair(self) -> None:
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            keep = data.rfind(b"\n") + 1
            with open(self.path, "r+b") as handle:
                handle.truncate(keep)

    def rows(self) -> Iterator[dict[str, Any]]:
        if not self.path.exists():
            return
        with open(self.path, encoding="utf-8") as handle:
            for number, line in enumerate(handle, start=1):
                if not line.strip():
                    continue
                try:
                    yield json.loads(line)
                except json.JSONDecodeError as error:
                    raise ValueError(f"{self.path}:{number}: not a JSON line ({error})") from None

    def done(self) -> set[tuple]:
        """Keys of the pairs with a result; pairs with only errors are to be run again."""
        return {row_key(row) for row in self.rows() if not is_error(row)}

    def append(self, row: dict[str, Any]) -> None:
        line = (json.dumps(row, sort_keys=True, default=plain) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            written = os.write(fd, line)
            if written != len(line):  # only on a full disk; cut the torn line at next open
                raise OSError(f"short write to {self.path}: {written} of {len(line)} bytes")
            os.fsync(fd)
        finally:
            os.close(fd)


def plain(value: Any, *, lenient: bool = False) -> Any:
    """numpy scalars and arrays as plain JSON (``json.dumps``'s ``default``).

    Anything else is a ``TypeError`` (a results row must be plain data), or
    its text where ``lenient`` (an episode file keeps whatever a trace holds).
    """
    if hasattr(value, "tolist"):
        return value.tolist()
    if lenient:
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to the results file")
