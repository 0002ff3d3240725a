"""Choosing cases: ``--cases 0:20``, ``::10``, ``-5:``, a comma list ``3,8,13`` or case ids.

A list may mix indices and dataset case ids (``Wall/i1/t01/p01/s1``); an id
picks its case in its own scenario and nothing in the others.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TypeVar

import numpy as np

T = TypeVar("T")

_SLICE_RE = re.compile(r"\s*(-?\d+)?\s*:\s*(-?\d+)?\s*(?::\s*(-?\d+)?\s*)?")
_INDEX_RE = re.compile(r"\d+")
_ID_RE = re.compile(r"[A-Za-z][\w.-]*(?:/[\w.-]+)+")


def _entries(spec: str) -> list[str]:
    entries = [part.strip() for part in spec.split(",")]
    if entries and entries[-1] == "":
        entries.pop()  # a trailing comma is harmless
    bad = [e for e in entries if not (_INDEX_RE.fullmatch(e) or _ID_RE.fullmatch(e))]
    if not entries or bad:
        raise ValueError(
            f"malformed case selection {spec!r}"
            + (f" (at {bad[0]!r})" if bad and bad[0] else "")
            + ": use a slice such as 0:20, ::10 or -5:, a comma list of indices such as "
            "3,8,13, or case ids such as Wall/i1/t01/p01/s1"
        )
    return entries


def case_ids(spec: str | None) -> list[str]:
    """The case ids a selection names (none for a slice or a list of indices)."""
    if spec is None or _SLICE_RE.fullmatch(spec):
        return []
    return [e for e in _entries(spec) if not _INDEX_RE.fullmatch(e)]


def select(items: Sequence[T], spec: str | None, ids: Sequence[str] | None = None) -> list[T]:
    """Items picked by a Python-style slice or a comma list; all when ``spec`` is None.

    ``ids`` are the items' case ids, for the entries of a list that are ids.
    Raises ``ValueError`` naming the problem for empty or malformed text, a
    zero step, or an index out of range.
    """
    if spec is None:
        return list(items)
    if not spec.strip():
        raise ValueError(
            "empty case selection: leave --cases out for every case, or give a slice (0:20), "
            "indices (3,8,13) or case ids"
        )
    m = _SLICE_RE.fullmatch(spec)
    if m:
        start, stop, step = (None if g is None else int(g) for g in m.groups())
        if step == 0:
            raise ValueError(f"malformed case slice {spec!r}: the step must not be 0")
        return list(items[slice(start, stop, step)])
    position = {case_id: k for k, case_id in enumerate(ids or ())}
    picked: list[int] = []
    for entry in _entries(spec):
        if _INDEX_RE.fullmatch(entry):
            index = int(entry)
            if index >= len(items):
                raise ValueError(
                    f"case {index} does not exist: there are {len(items)} cases "
                    f"(0..{len(items) - 1})"
                )
            picked.append(index)
        elif entry in position:
            picked.append(position[entry])
    return [items[i] for i in dict.fromkeys(picked)]


def spread(n: int, limit: int | None) -> list[int]:
    """``limit`` indices spread evenly over ``range(n)`` (all of them without a limit)."""
    if limit is None or limit >= n:
        return list(range(n))
    picks = np.linspace(0, n - 1, limit).round().astype(int)
    return sorted(set(picks.tolist()))
