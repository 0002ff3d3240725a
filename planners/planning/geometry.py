"""Axis-aligned boxes, and exact distances between points, segments and boxes (numpy).

The one definition of a box ``(x_min, x_max, y_min, y_max)`` and its checks,
shared by the planner and the environments (which import it from here).
Plans are piecewise linear, so clearance can be checked exactly segment by
segment instead of on samples: a robot that passes a wall corner between two
samples is still caught.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

Box = tuple[float, float, float, float]
"""An axis-aligned box ``(x_min, x_max, y_min, y_max)``."""
Point = tuple[float, float]


def as_box(raw: Any, what: str = "box", *, allow_flat: bool = True) -> Box:
    """A validated box from four numbers; a ``ValueError`` that names ``what`` otherwise.

    A flat box (zero width or height) is a legal region unless ``allow_flat``
    is false (a workspace must have an area).
    """
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        arr = np.array([])
    if arr.shape != (4,):
        raise ValueError(f"{what}: expected a box [x_min, x_max, y_min, y_max], got {raw!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what}: box {list(arr)} has a non-finite value (NaN or inf)")
    x0, x1, y0, y1 = (float(v) for v in arr)
    if x0 > x1 or y0 > y1:
        raise ValueError(f"{what}: box {[x0, x1, y0, y1]} has x_min > x_max or y_min > y_max")
    if not allow_flat and (x0 == x1 or y0 == y1):
        raise ValueError(
            f"{what}: box {[x0, x1, y0, y1]} has zero width or height: robots need room to move"
        )
    return x0, x1, y0, y1


def distance_to_box(box: Sequence[float], point: Sequence[float]) -> float:
    """Euclidean distance from one point to one box (0 inside)."""
    dx = max(box[0] - point[0], 0.0, point[0] - box[1])
    dy = max(box[2] - point[1], 0.0, point[1] - box[3])
    return math.hypot(dx, dy)


def shrink_box(box: Sequence[float], by: float) -> np.ndarray:
    """The box with every side moved inwards by ``by`` (collapsed to its centre line if thin)."""
    x0, x1, y0, y1 = (float(v) for v in box)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    return np.array(
        [min(x0 + by, cx), max(x1 - by, cx), min(y0 + by, cy), max(y1 - by, cy)], dtype=float
    )


def as_boxes(boxes: object) -> np.ndarray:
    """Boxes as a float ``(B, 4)`` array (``(0, 4)`` when there are none)."""
    arr = np.asarray(boxes, dtype=float)
    return arr.reshape(-1, 4)


def face_margin(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """``max`` over the four faces of the signed offset beyond the face, shape ``(P, B)``.

    Positive outside (a lower bound on the Euclidean distance there), negative
    inside (minus the depth). ``min``-of-faces of the opposite sign is the
    STL ``enter`` margin.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    b = as_boxes(boxes)
    x, y = p[:, 0:1], p[:, 1:2]
    return np.maximum.reduce([b[:, 0] - x, x - b[:, 1], b[:, 2] - y, y - b[:, 3]])


def point_box_distance(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to each box, shape ``(P, B)``; minus the depth inside."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    b = as_boxes(boxes)
    x, y = p[:, 0:1], p[:, 1:2]
    dx = np.maximum(b[:, 0] - x, x - b[:, 1])
    dy = np.maximum(b[:, 2] - y, y - b[:, 3])
    outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
    return np.where((dx < 0) & (dy < 0), np.maximum(dx, dy), outside)


def point_segment_distance(q: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distance from points q (broadcast) to segments p0-p1 (broadcast)."""
    d = p1 - p0
    dd = np.sum(d * d, axis=-1)
    s = np.where(dd > 0, np.sum((q - p0) * d, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    closest = p0 + s[..., None] * d
    return np.linalg.norm(q - closest, axis=-1)


#: Segment-box pairs tested at once: bounds the temporaries of the slab test (~8 MB
#: each) however many segments and boxes a problem has.
PAIRS_PER_CHUNK = 1 << 20


def segments_hit_boxes(p0: np.ndarray, p1: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Whether each segment meets the interior of each box (slab test), shape ``(S, B)``.

    Done in chunks of segments, so memory beyond the boolean result stays
    bounded (1,000 boxes and millions of segments fit in a few tens of MB).
    """
    a = np.asarray(p0, dtype=float).reshape(-1, 2)
    c = np.asarray(p1, dtype=float).reshape(-1, 2)
    b = as_boxes(boxes)
    rows = max(1, PAIRS_PER_CHUNK // max(1, b.shape[0]))
    if a.shape[0] <= rows:
        return _hits(a, c, b)
    out = np.empty((a.shape[0], b.shape[0]), dtype=bool)
    for start in range(0, a.shape[0], rows):
        out[start : start + rows] = _hits(a[start : start + rows], c[start : start + rows], b)
    return out


def _hits(p0: np.ndarray, p1: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    a = p0.reshape(-1, 1, 2)
    d = p1.reshape(-1, 1, 2) - a
    b = boxes[None, :, :]
    lo_t = np.zeros(a.shape[:1] + b.shape[1:2])
    hi_t = np.ones_like(lo_t)
    ok = np.ones_like(lo_t, dtype=bool)
    for axis in (0, 1):
        lo_b, hi_b = b[..., 2 * axis], b[..., 2 * axis + 1]
        da, aa = d[..., axis], a[..., axis]
        small = np.abs(da) < 1e-15
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo_b - aa) / np.where(small, 1.0, da)
            t2 = (hi_b - aa) / np.where(small, 1.0, da)
        tmin, tmax = np.minimum(t1, t2), np.maximum(t1, t2)
        inside_slab = (aa > lo_b) & (aa < hi_b)
        lo_t = np.where(small, lo_t, np.maximum(lo_t, tmin))
        hi_t = np.where(small, hi_t, np.minimum(hi_t, tmax))
        ok &= np.where(small, inside_slab, True)
    return ok & (hi_t - lo_t > 1e-12)


def segment_box_distance(p0: np.ndarray, p1: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Least Euclidean distance from each segment to each box, ``(S, B)``; 0 when they meet.

    For disjoint convex sets in the plane the least distance is attained at a
    segment endpoint or a box corner, so five point distances suffice.
    """
    a = np.asarray(p0, dtype=float).reshape(-1, 2)
    c = np.asarray(p1, dtype=float).reshape(-1, 2)
    b = as_boxes(boxes)
    if b.shape[0] == 0:
        return np.full((a.shape[0], 0), np.inf)
    d = np.minimum(
        np.maximum(point_box_distance(a, b), 0.0), np.maximum(point_box_distance(c, b), 0.0)
    )
    corners = np.stack(
        [b[:, [0, 2]], b[:, [0, 3]], b[:, [1, 2]], b[:, [1, 3]]], axis=0
    )  # (4, B, 2)
    for corner in corners:
        d = np.minimum(d, point_segment_distance(corner[None, :, :], a[:, None, :], c[:, None, :]))
    return np.where(segments_hit_boxes(a, c, b), 0.0, d)


def segment_origin_distance(d0: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """Least norm of ``d0 + s (d1 - d0)`` over ``s`` in [0, 1] (relative motion of two robots)."""
    zero = np.zeros_like(d0)
    return point_segment_distance(zero, d0, d1)


def interpolate(waypoints: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Positions ``(len(times), 2)`` of a piecewise-linear plan; it holds still after its end."""
    w = np.asarray(waypoints, dtype=float)
    return np.column_stack([np.interp(times, w[:, 2], w[:, 0]), np.interp(times, w[:, 2], w[:, 1])])
