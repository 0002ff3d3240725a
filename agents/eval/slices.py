"""Choosing cases: ``--cases 0:20``, ``::10``, ``-5:`` or a comma list ``3,8,13``."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TypeVar

T = TypeVar("T")

_SLICE_RE = re.compile(r"\s*(-?\d+)?\s*:\s*(-?\d+)?\s*(?::\s*(-?\d+)?\s*)?")
_LIST_RE = re.compile(r"\s*\d+\s*(?:,\s*\d+\s*)*,?\s*")


def select(items: Sequence[T], spec: str | None) -> list[T]:
    """Items picked by a Python-style slice or a comma list of indices; all when ``spec`` is None.

    Raises ``ValueError`` naming the problem for malformed text, a zero step or
    an index out of range.
    """
    if spec is None or spec.strip() == "":
        return list(items)
    m = _SLICE_RE.fullmatch(spec)
    if m:
        start, stop, step = (None if g is None else int(g) for g in m.groups())
        if step == 0:
            raise ValueError(f"malformed case slice {spec!r}: the step must not be 0")
        return list(items[slice(start, stop, step)])
    if _LIST_RE.fullmatch(spec):
        indices = [int(part) for part in spec.split(",") if part.strip()]
        bad = [i for i in indices if i >= len(items)]
        if bad:
            raise ValueError(
                f"case {bad[0]} does not exist: there are {len(items)} cases (0..{len(items) - 1})"
            )
        return [items[i] for i in dict.fromkeys(indices)]
    raise ValueError(
        f"malformed case selection {spec!r}: use a slice such as 0:20 or ::10, "
        "or a comma list such as 3,8,13"
    )
