"""Axis-aligned boxes and polylines: the only geometry the scenarios need.

Every region and obstacle is a box ``(x_min, x_max, y_min, y_max)``; a point is
``(x, y)``. The box itself, its validation and distances are the planner's
(:mod:`planners.planning.geometry`), so the environments and the planner share
one definition of "inside"; this module adds what only the scenarios use.
Kept free of pymunk and of the scenarios.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from planners.planning.geometry import Box, Point, as_box, distance_to_box, shrink_box

__all__ = [
    "Box",
    "Point",
    "as_box",
    "boxes_overlap",
    "center",
    "contains",
    "distance_to_box",
    "edge_distance",
    "polyline_length",
    "shortest_visit_path",
    "shrink_box",
    "timed_polyline",
    "timed_route",
]


def center(box: Box) -> Point:
    return ((box[0] + box[1]) / 2.0, (box[2] + box[3]) / 2.0)


def contains(box: Box, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Which of the ``(..., 2)`` points lie inside the box shrunk by ``margin``."""
    p = np.asarray(points, dtype=float)
    return (
        (p[..., 0] >= box[0] + margin)
        & (p[..., 0] <= box[1] - margin)
        & (p[..., 1] >= box[2] + margin)
        & (p[..., 1] <= box[3] - margin)
    )


def edge_distance(box: Box, point: Sequence[float]) -> float:
    """Distance from a point to the boundary of a box, from inside or outside."""
    outside = distance_to_box(box, point)
    if outside > 0:
        return outside
    return min(point[0] - box[0], box[1] - point[0], point[1] - box[2], box[3] - point[1])


def boxes_overlap(a: Box, b: Box) -> bool:
    return a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]


def polyline_length(points: np.ndarray) -> float:
    p = np.asarray(points, dtype=float)
    return float(np.sum(np.hypot(*np.diff(p[:, :2], axis=0).T))) if len(p) > 1 else 0.0


def timed_polyline(
    points: Sequence[Sequence[float]], speed: float, delay: float = 0.0
) -> np.ndarray:
    """Waypoints ``(x, y, t)`` that run along ``points`` at constant ``speed``.

    ``delay`` (seconds) is spent waiting at the first point before moving.
    Repeated points are dropped so that times strictly increase.
    """
    if speed <= 0:
        raise ValueError(f"speed must be positive, got {speed}")
    pts: list[tuple[float, float]] = []
    for p in points:
        q = (float(p[0]), float(p[1]))
        if not pts or math.hypot(q[0] - pts[-1][0], q[1] - pts[-1][1]) > 1e-9:
            pts.append(q)
    rows = [(pts[0][0], pts[0][1], 0.0)]
    t = 0.0
    if delay > 0:
        t = float(delay)
        rows.append((pts[0][0], pts[0][1], t))
    for a, b in itertools.pairwise(pts):
        t += math.hypot(b[0] - a[0], b[1] - a[1]) / speed
        rows.append((b[0], b[1], t))
    return np.array(rows, dtype=float)


def timed_route(
    start: Sequence[float], items: Sequence[Any], end: Sequence[float] | None, speed: float
) -> np.ndarray:
    """Waypoints along ``start``, ``items`` (points, or ``("wait", s)`` to stay put for s
    seconds) and ``end``, moving at ``speed``."""
    rows = [(float(start[0]), float(start[1]), 0.0)]
    for item in [*items, *([] if end is None else [end])]:
        x, y, t = rows[-1]
        if isinstance(item, tuple) and item and item[0] == "wait":
            rows.append((x, y, t + float(item[1])))
            continue
        d = math.hypot(item[0] - x, item[1] - y)
        if d > 1e-9:
            rows.append((float(item[0]), float(item[1]), t + d / speed))
    return np.array(rows, dtype=float)


def shortest_visit_path(
    start: Sequence[float], boxes: Sequence[Box], end: Sequence[float] | None = None
) -> np.ndarray:
    """Shortest polyline from ``start`` through ``boxes`` in order (then to ``end``).

    Free space only (no obstacles): used for HouseWorld, whose rooms are not
    walls. The path length is convex in the via points, so a local solver
    finds the optimum: IPOPT (through CasADi, a dependency of the planner) on
    the length with segment norms smoothed by 1e-12 m^2, then each via point
    clipped into its box against solver round-off.
    """
    import casadi as ca  # lazy: only HouseWorld's reference plan needs it

    a = np.asarray(start, dtype=float)
    z = None if end is None else np.asarray(end, dtype=float)
    if not boxes:
        return np.array([a] if z is None else [a, z])
    opti = ca.Opti()
    p = opti.variable(2, len(boxes))
    pts = [ca.DM(a), *[p[:, i] for i in range(len(boxes))]] + ([] if z is None else [ca.DM(z)])
    opti.minimize(sum(ca.sqrt(ca.sumsqr(q - r) + 1e-12) for r, q in itertools.pairwise(pts)))
    for i, (x0, x1, y0, y1) in enumerate(boxes):
        opti.subject_to(opti.bounded(x0, p[0, i], x1))
        opti.subject_to(opti.bounded(y0, p[1, i], y1))
    opti.set_initial(p, np.array([center(b) for b in boxes]).T)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10})
    try:
        raw = opti.solve().value(p)
    except RuntimeError:  # e.g. "search direction too small": at the optimum to round-off
        raw = opti.debug.value(p)
    via = np.array(raw, dtype=float).reshape(2, -1).T
    lo = np.array([[b[0], b[2]] for b in boxes])
    hi = np.array([[b[1], b[3]] for b in boxes])
    via = np.clip(via, lo, hi)
    return np.array([a, *via] + ([] if z is None else [z]), dtype=float)
