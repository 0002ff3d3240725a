"""Prioritised space-time search: robots that would collide take turns instead.

The visit search plans each robot on its own. When two plans come too close,
robots are re-planned one at a time in a priority order: the first keeps its
plan, each next one follows its own visit sequence on a grid in space and
time (a numpy wavefront: every step the reachable cells dilate by one and
lose the cells near the robots already planned), so it waits, gives way or
detours as needed, e.g. steps aside to let another robot through a
one-robot-wide gap. Several priority orders are tried (seeded).
"""

from __future__ import annotations

import math
import time

import numpy as np

from planners.planning.geometry import face_margin, interpolate, segment_origin_distance
from planners.planning.problem import PlanningProblem
from planners.planning.seeding import Candidate, SeedBuilder
from planners.planning.verify import retime_segments


def pair_conflicts(plans: list[np.ndarray], distance: float) -> list[tuple[int, int]]:
    """Pairs of robots whose plans come closer than ``distance`` (exact between samples)."""
    times = np.unique(np.concatenate([w[:, 2] for w in plans]))
    pos = [interpolate(w, times) for w in plans]
    out = []
    for i in range(len(plans)):
        for j in range(i + 1, len(plans)):
            rel = pos[i] - pos[j]
            d = (
                segment_origin_distance(rel[:-1], rel[1:])
                if len(times) > 1
                else np.linalg.norm(rel, axis=1)
            )
            if np.min(d) < distance:
                out.append((i, j))
    return out


STEP_CELLS = 3
"""Cells a robot may move per time step (any offset within this radius): with a
step of ``STEP_CELLS * h / (0.9 vmax)`` straight and diagonal moves both run at
85-90% of vmax, unlike 8-connected unit moves (64% along the axes)."""

OFFSETS = [
    (di, dj)
    for di in range(-STEP_CELLS, STEP_CELLS + 1)
    for dj in range(-STEP_CELLS, STEP_CELLS + 1)
    if di * di + dj * dj <= STEP_CELLS * STEP_CELLS
]


def _dilate(mask: np.ndarray) -> np.ndarray:
    """Cells within one move of a reachable cell."""
    out = mask.copy()
    nx, ny = mask.shape
    for di, dj in OFFSETS:
        if di == 0 and dj == 0:
            continue
        src = mask[max(0, -di) : nx - max(0, di), max(0, -dj) : ny - max(0, dj)]
        out[max(0, di) : nx - max(0, -di), max(0, dj) : ny - max(0, -dj)] |= src
    return out


class _Grid:
    def __init__(self, problem: PlanningProblem, builder: SeedBuilder, margin: float) -> None:
        p = problem
        self.problem = p
        self.builder = builder
        self.h = max((2 * p.radius + margin) / 5.0, p.scale / 400.0)
        ws = builder.workspace
        self.x = np.arange(ws[0], ws[1] + 1e-12, self.h)
        self.y = np.arange(ws[2], ws[3] + 1e-12, self.h)
        X, Y = np.meshgrid(self.x, self.y, indexing="ij")
        self.centers = np.column_stack([X.ravel(), Y.ravel()])
        obs = np.array(p.obstacles, dtype=float).reshape(-1, 4)
        c = p.radius + 0.5 * margin
        if obs.shape[0]:
            m = face_margin(self.centers, obs)  # beyond-face distance, > 0 outside
            self.free = (np.min(m, axis=1) >= c).reshape(X.shape)
        else:
            self.free = np.ones(X.shape, dtype=bool)
        self.shape = X.shape
        self.dt = STEP_CELLS * self.h / (0.9 * p.vmax)
        self.distance = 2 * p.radius + margin + 0.25 * self.h

    def cell(self, q: np.ndarray) -> tuple[int, int]:
        i = int(np.clip(round((q[0] - self.x[0]) / self.h), 0, len(self.x) - 1))
        j = int(np.clip(round((q[1] - self.y[0]) / self.h), 0, len(self.y) - 1))
        return i, j

    def point(self, c: tuple[int, int]) -> np.ndarray:
        return np.array([self.x[c[0]], self.y[c[1]]])

    def box_cells(self, box: np.ndarray) -> np.ndarray:
        X, Y = self.centers[:, 0].reshape(self.shape), self.centers[:, 1].reshape(self.shape)
        return (box[0] <= X) & (box[1] >= X) & (box[2] <= Y) & (box[3] >= Y) & self.free

    def blocked(self, others: list[np.ndarray], steps: int, starts: list[np.ndarray]) -> np.ndarray:
        """(steps, nx, ny): cells too close to the robots already planned (or yet to leave)."""
        out = np.zeros((steps, *self.shape), dtype=bool)
        X = self.centers[:, 0].reshape(self.shape)
        Y = self.centers[:, 1].reshape(self.shape)
        d2 = self.distance**2
        for w in others:
            for t in range(steps):
                for frac in (-0.5, -0.25, 0.0, 0.25, 0.5):
                    q = interpolate(w, np.array([max((t + frac) * self.dt, 0.0)]))[0]
                    out[t] |= (X - q[0]) ** 2 + (Y - q[1]) ** 2 < d2
        # robots not planned yet sit at their starts at first: keep clear while they leave
        hold = max(1, math.ceil(self.distance / (0.9 * self.problem.vmax) / self.dt))
        for q in starts:
            near = (X - q[0]) ** 2 + (Y - q[1]) ** 2 < d2
            out[: min(hold, steps)] |= near[None]
        return out


def _plan_one(
    grid: _Grid,
    agent: int,
    state: tuple[int, ...],
    blocked: np.ndarray,
    deadline: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Space-time plan of one robot through its visit sequence, with a mask of the
    waypoints where it reaches (or ends a stay at) a target; None if none in time."""
    p = grid.problem
    b = grid.builder
    steps = blocked.shape[0]
    never_after = np.flip(np.logical_or.accumulate(np.flip(blocked, 0), 0), 0)  # blocked at >= t
    cum = np.concatenate(  # int32: half the memory of int64 on big maps
        [np.zeros((1, *grid.shape), np.int32), np.cumsum(blocked, 0, dtype=np.int32)]
    )
    t = 0
    cur = grid.cell(p.starts[agent])
    path: list[tuple[int, tuple[int, int]]] = [(0, cur)]
    anchors: list[int] = []  # grid steps at which a target is reached (kept by shortcuts)
    legs: list[tuple[np.ndarray, int, bool]] = []
    for k, ti in enumerate(state):
        tgt = b.targets[ti]
        # a robot stays where its plan ends: with no goal after it, the last visit is a
        # final stay too (parked shallow, far side: room for the robots coming after)
        final = tgt.terminal or (p.goals is None and k == len(state) - 1)
        box = b.shallow[tgt.region] if final else b.inner[tgt.region]
        legs.append((grid.box_cells(box), math.inf if final else tgt.dwell, tgt.earliest))
    if p.goals is not None:
        goal_cell = np.zeros(grid.shape, bool)
        goal_cell[grid.cell(p.goals[agent])] = True
        legs.append((goal_cell, math.inf, 0.0))
    for target, dwell, earliest in legs:
        if not np.any(target):
            return None
        reach = [np.zeros(grid.shape, bool)]
        reach[0][cur] = True
        t0 = t
        found = None
        while t < steps - 1:
            if time.perf_counter() > deadline:
                return None
            # can we stop here?
            hits = reach[-1] & target
            if np.any(hits):
                stay_steps = (
                    None
                    if math.isinf(dwell)
                    else max(math.ceil(max(dwell * 1.02, earliest - t * grid.dt) / grid.dt) + 1, 0)
                )
                if stay_steps is None:
                    ok = hits & ~never_after[t]
                else:
                    end = min(t + stay_steps + 1, steps)
                    ok = hits & ((cum[end] - cum[t]) == 0)
                if np.any(ok):
                    idx = np.argwhere(ok)
                    # nearest reachable cell; for a final stay the farthest (room for others)
                    d = np.hypot(idx[:, 0] - cur[0], idx[:, 1] - cur[1])
                    pick = int(np.argmax(d)) if stay_steps is None else int(np.argmin(d))
                    found = tuple(int(v) for v in idx[pick])
                    break
            nxt = _dilate(reach[-1]) & grid.free & ~blocked[t + 1]
            reach.append(nxt)
            t += 1
        if found is None:
            return None
        # backtrack from (t, found) to (t0, cur)
        cells = [found]
        for k in range(len(reach) - 2, -1, -1):
            ci, cj = cells[-1]
            best, best_d = None, math.inf
            for di, dj in OFFSETS:
                ni, nj = ci + di, cj + dj
                if 0 <= ni < grid.shape[0] and 0 <= nj < grid.shape[1] and reach[k][ni, nj]:
                    dd = math.hypot(ni - cur[0], nj - cur[1]) + (0.01 if (di or dj) else 0.0)
                    if dd < best_d:
                        best, best_d = (ni, nj), dd
            if best is None:
                return None
            cells.append(best)
        cells.reverse()
        for k, c in enumerate(cells[1:], start=1):
            path.append((t0 + k, c))
        anchors.append(t)
        cur = found
        if math.isinf(dwell):
            break
        stay = max(math.ceil(max(dwell * 1.02, earliest - t * grid.dt) / grid.dt) + 1, 0)
        if dwell > 0 or earliest > t * grid.dt:
            for k in range(1, stay + 1):
                if t + k < steps:
                    path.append((t + k, cur))
            t = min(t + stay, steps - 1)
            anchors.append(t)
    rows = [(float(p.starts[agent][0]), float(p.starts[agent][1]), 0.0)]
    for k, c in path[1:]:
        q = grid.point(c)
        rows.append((float(q[0]), float(q[1]), k * grid.dt))
    if p.goals is not None:
        g = p.goals[agent]
        last = rows[-1]
        d = math.hypot(g[0] - last[0], g[1] - last[1])
        rows.append((float(g[0]), float(g[1]), last[2] + max(d / (0.9 * p.vmax), 1e-3)))
    arr = np.array(rows)
    marks = np.zeros(len(arr), dtype=bool)
    marks[0] = marks[-1] = True
    step_of = {k: idx for idx, (k, _c) in enumerate(path)}
    for a in anchors:
        if a in step_of:
            marks[step_of[a]] = True
    keep = _simplify_mask(arr) | marks
    out = retime_segments(arr[keep], 0.95 * p.vmax)
    return out, marks[keep]


def shortcut(
    w: np.ndarray,
    anchors: np.ndarray,
    others: list[np.ndarray],
    obstacles: np.ndarray,
    clearance: float,
    distance: float,
    vcap: float,
) -> np.ndarray:
    """Straighten a grid plan: replace runs of waypoints by one timed segment where that
    segment is no faster than ``vcap``, keeps ``clearance`` from every obstacle and
    ``distance`` from every other (already planned) robot over its whole time span.
    The times of the kept waypoints do not change, so synchronisation is kept."""
    from planners.planning.geometry import segment_box_distance

    if w.shape[0] <= 2:
        return w

    def ok(i: int, j: int) -> bool:
        a, b = w[i], w[j]
        if np.linalg.norm(b[:2] - a[:2]) > vcap * (b[2] - a[2]) + 1e-12:
            return False
        if (
            obstacles.shape[0]
            and np.min(segment_box_distance(a[None, :2], b[None, :2], obstacles)) < clearance
        ):
            return False
        if others:
            ts = np.unique(np.concatenate([[a[2], b[2]], *(o[:, 2] for o in others)]))
            ts = ts[(ts >= a[2]) & (ts <= b[2])]
            mine = a[:2] + (ts - a[2])[:, None] / (b[2] - a[2]) * (b[:2] - a[:2])[None, :]
            for o in others:
                rel = mine - interpolate(o, ts)
                d = (
                    segment_origin_distance(rel[:-1], rel[1:])
                    if len(ts) > 1
                    else np.linalg.norm(rel, axis=1)
                )
                if np.min(d) < distance:
                    return False
        return True

    keep = [0]
    i = 0
    n = w.shape[0]
    while i < n - 1:
        j = i + 1
        nxt = i + 1 + int(np.argmax(anchors[i + 1 :]))  # never jump over a visit
        for k in range(nxt, i + 1, -1):
            if ok(i, k):
                j = k
                break
        keep.append(j)
        i = j
    return w[keep]


def _simplify_mask(w: np.ndarray) -> np.ndarray:
    """Waypoints to keep: those where the velocity changes (first and last always)."""
    keep = np.zeros(w.shape[0], dtype=bool)
    keep[0] = keep[-1] = True
    last = 0
    for k in range(1, w.shape[0] - 1):
        a, b, c = w[last], w[k], w[k + 1]
        v1 = (b[:2] - a[:2]) / (b[2] - a[2])
        v2 = (c[:2] - b[:2]) / (c[2] - b[2])
        if np.linalg.norm(v1 - v2) > 1e-9:
            keep[k] = True
            last = k
    return keep


def resolve_conflicts(
    problem: PlanningProblem,
    builder: SeedBuilder,
    cand: Candidate,
    *,
    margin: float,
    rng: np.random.Generator,
    orders: int,
    deadline: float,
) -> list[np.ndarray] | None:
    """Conflict-free seeds for a candidate (its own plans when they have no conflict), or None."""
    plans = cand.waypoints
    need = 2 * problem.radius + margin
    if not pair_conflicts(plans, need):
        return plans
    n = problem.n_agents
    grid = _Grid(problem, builder, margin)
    obstacles = np.array(problem.obstacles, dtype=float).reshape(-1, 4)
    clearance = problem.radius + 0.5 * margin
    end = max(problem.horizon, max(float(w[-1, 2]) for w in plans))
    steps = math.ceil(end / grid.dt) + 2
    durations = [float(w[-1, 2]) for w in plans]
    tried: list[tuple[int, ...]] = []
    first = tuple(sorted(range(n), key=lambda a: -durations[a]))
    candidates = [first, tuple(range(n))]
    for _ in range(max(0, orders - 2) + 4):
        candidates.append(tuple(int(a) for a in rng.permutation(n)))
    for order in candidates:
        if order not in tried and len(tried) < orders:
            tried.append(order)
    # first the leader keeps its own plan; if no order works, the leader too follows the
    # grid (which parks a final stay at the far side of its region instead of the near
    # one, so that the robots after it are not shut out of a small room)
    for replan_leader in (False, True):
        for order in tried:
            fixed: dict[int, np.ndarray] = {}
            if not replan_leader:
                fixed[order[0]] = plans[order[0]]
            ok = True
            for k, a in enumerate(order):
                if a in fixed:
                    continue
                if time.perf_counter() > deadline:
                    return None
                others = [fixed[x] for x in order[:k]]
                later = [problem.starts[x] for x in order[k + 1 :]]
                blocked = grid.blocked(others, steps, later)
                planned = _plan_one(grid, a, cand.visits[a], blocked, deadline)
                if planned is None:
                    ok = False
                    break
                w, anchors = planned
                fixed[a] = shortcut(
                    w, anchors, others, obstacles, clearance, need, 0.95 * problem.vmax
                )
            if ok:
                return [fixed[a] for a in range(n)]
    return None
