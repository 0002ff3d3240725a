"""The results file: one JSON line per finished pair, safe against being killed at any moment.

Each row is written with a single ``write`` on a file opened for appending,
then flushed to disk, so a ``kill -9`` leaves either the whole line or none
of it. A torn last line (power loss, a full disk) is cut off when the file is
opened again; every complete line before it is kept.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

KEY_FIELDS = ("method", "scenario", "case", "model")


def row_key(row: dict[str, Any]) -> tuple:
    return tuple(row.get(f) for f in KEY_FIELDS)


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
        return {row_key(row) for row in self.rows()}

    def append(self, row: dict[str, Any]) -> None:
        line = (json.dumps(row, sort_keys=True, default=_plain) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            written = os.write(fd, line)
            if written != len(line):  # only on a full disk; cut the torn line at next open
                raise OSError(f"short write to {self.path}: {written} of {len(line)} bytes")
            os.fsync(fd)
        finally:
            os.close(fd)


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as plain JSON."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to the results file")
