"""Vectorised clearance tests and route shortening shared by the families (numpy only)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from autotamp_envs.routes import Box


def _point_box_distance(p: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance from one point to each box ``(k, 4)`` (0 inside)."""
    dx = np.maximum(np.maximum(boxes[:, 0] - p[0], 0.0), p[0] - boxes[:, 1])
    dy = np.maximum(np.maximum(boxes[:, 2] - p[1], 0.0), p[1] - boxes[:, 3])
    return np.hypot(dx, dy)


def _segment_hits(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Whether the segment a-b meets each box (slab test)."""
    d = b - a
    t0 = np.zeros(len(boxes))
    t1 = np.ones(len(boxes))
    for axis, (lo, hi) in enumerate(((0, 1), (2, 3))):
        if abs(d[axis]) < 1e-12:
            inside = (boxes[:, lo] <= a[axis]) & (a[axis] <= boxes[:, hi])
            t0 = np.where(inside, t0, 2.0)
            continue
        u = (boxes[:, lo] - a[axis]) / d[axis]
        v = (boxes[:, hi] - a[axis]) / d[axis]
        t0 = np.maximum(t0, np.minimum(u, v))
        t1 = np.minimum(t1, np.maximum(u, v))
    return t0 <= t1


def segment_box_distance(a: Sequence[float], b: Sequence[float], boxes: np.ndarray) -> np.ndarray:
    """Distance from the segment a-b to each box of ``boxes`` ``(k, 4)`` (0 where they meet)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    if len(boxes) == 0:
        return np.zeros(0)
    out = np.minimum(_point_box_distance(a, boxes), _point_box_distance(b, boxes))
    d = b - a
    length2 = float(d @ d)
    if length2 > 0:
        for cx, cy in ((0, 2), (0, 3), (1, 2), (1, 3)):
            ux, uy = boxes[:, cx] - a[0], boxes[:, cy] - a[1]
            s = np.clip((ux * d[0] + uy * d[1]) / length2, 0.0, 1.0)
            out = np.minimum(out, np.hypot(ux - s * d[0], uy - s * d[1]))
    return np.where(_segment_hits(a, b, boxes), 0.0, out)


def segment_clear(
    a: Sequence[float], b: Sequence[float], boxes: np.ndarray, clearance: float
) -> bool:
    """Whether a disc whose centre runs along a-b keeps ``clearance`` from every box."""
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    lo = np.minimum(a, b) - clearance
    hi = np.maximum(a, b) + clearance
    near = boxes[
        (boxes[:, 0] <= hi[0]) & (boxes[:, 1] >= lo[0]) & (boxes[:, 2] <= hi[1])
        & (boxes[:, 3] >= lo[1])
    ]  # fmt: skip
    return bool(np.all(segment_box_distance(a, b, near) >= clearance))


def shorten(
    points: Sequence[Sequence[float]],
    keep: Sequence[bool],
    walls: np.ndarray,
    clearance: float,
    *,
    guards: Sequence[Box] = (),
    crossed: Sequence[frozenset[int]] | None = None,
    lookahead: int = 12,
) -> list[int]:
    """Indices of a shorter route through ``points``: from each point, straight on to
    the next points while the line stays clear, never skipping a ``keep`` point.

    A straight line must keep ``clearance`` from ``walls`` and may meet guard box
    ``g`` only where the original route between its ends crossed it
    (``crossed[i]``: the guards crossed between point ``i`` and ``i + 1``), so a
    shortcut never enters a region the task forbids at that moment. Lines reach
    at most ``lookahead`` points ahead (the cost stays linear in the route).
    """
    pts = np.asarray(points, dtype=float)
    guard_boxes = np.asarray(guards, dtype=float).reshape(-1, 4)
    n = len(pts)
    out = [0]
    i = 0
    while i < n - 1:
        best = i + 1
        allowed: set[int] = set(crossed[i]) if crossed else set()
        for j in range(i + 2, min(n, i + 1 + lookahead)):
            if keep[j - 1]:
                break  # never skip a kept point
            if crossed:
                allowed |= crossed[j - 1]
            if not segment_clear(pts[i], pts[j], walls, clearance):
                break
            if len(guard_boxes):
                hit = segment_box_distance(pts[i], pts[j], guard_boxes) <= 1e-3
                if any(h and g not in allowed for g, h in enumerate(hit)):
                    break
            best = j
        out.append(best)
        i = best
    return out
