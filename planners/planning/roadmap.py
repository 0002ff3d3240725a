"""Shortest collision-free paths among boxes: a visibility graph over inflated corners.

With axis-aligned box obstacles inflated (square corners) by the robot radius
plus a margin, shortest paths bend only at the inflated corners, so a graph on
those corners with all-pairs shortest paths (Floyd-Warshall, a few hundred
nodes at most) answers "shortest path from here to that point" or "to the
nearest free point of that region" exactly, in microseconds after one build.
Regions to keep out of (``G !enter(R)``, a door before its key) are added as
further boxes; each distinct set of blocking boxes gets its own cached graph.
"""

from __future__ import annotations

import math
import time

import numpy as np

from planners.planning.geometry import (
    PAIRS_PER_CHUNK,
    as_boxes,
    face_margin,
    segments_hit_boxes,
)


def _relax_for(point: np.ndarray, boxes: np.ndarray, keep: float) -> np.ndarray:
    """Boxes shrunk so that ``point`` is not strictly inside any (a start near a wall)."""
    if boxes.shape[0] == 0:
        return boxes
    m = face_margin(point, boxes)[0]  # > 0 outside
    out = boxes.copy()
    inside = m < 0
    if np.any(inside):
        depth = -m[inside] + keep
        out[inside] = out[inside] + np.column_stack([depth, -depth, depth, -depth])
    return out


class RoadmapTimeout(Exception):
    """The roadmap could not be built before the planner's deadline (very many boxes)."""


class Roadmap:
    """Visibility graph for one set of blocking boxes inside a workspace.

    Building it costs O(n^2 B) for the visibility of n = 4 B corners among B
    boxes, then O(n^3) for all-pairs shortest paths: milliseconds for tens of
    boxes, seconds for a few hundred. It checks ``deadline`` (a
    ``time.perf_counter()`` value) as it goes and raises RoadmapTimeout past it.
    """

    def __init__(
        self,
        boxes: np.ndarray,
        workspace: np.ndarray,
        scale: float,
        deadline: float = math.inf,
    ) -> None:
        self.boxes = as_boxes(boxes)
        self.workspace = np.asarray(workspace, dtype=float)
        self.deadline = deadline
        self.eps = 1e-4 * scale
        ws = self.workspace
        nodes = []
        e = self.eps
        for b in self.boxes:
            for x, y in ((b[0] - e, b[2] - e), (b[0] - e, b[3] + e), (b[1] + e, b[2] - e)):
                nodes.append((x, y))
            nodes.append((b[1] + e, b[3] + e))
        pts = np.array(nodes, dtype=float).reshape(-1, 2)
        if pts.shape[0]:
            ok = (
                (pts[:, 0] >= ws[0])
                & (pts[:, 0] <= ws[1])
                & (pts[:, 1] >= ws[2])
                & (pts[:, 1] <= ws[3])
            )
            if self.boxes.shape[0]:
                ok &= ~np.any(face_margin(pts, self.boxes) < 0, axis=1)
            pts = pts[ok]
        self.nodes = pts
        n = pts.shape[0]
        self.dist = np.full((n, n), math.inf)
        self.next = -np.ones((n, n), dtype=np.intp)
        if n:
            ii, jj = np.triu_indices(n, 1)
            free = self._visible(pts[ii], pts[jj], self.boxes)
            d = np.linalg.norm(pts[ii] - pts[jj], axis=1)
            self.dist[ii[free], jj[free]] = d[free]
            self.dist[jj[free], ii[free]] = d[free]
            np.fill_diagonal(self.dist, 0.0)
            idx = np.arange(n)
            self.next[:] = np.where(np.isfinite(self.dist), idx[None, :], -1)
            for k in range(n):  # Floyd-Warshall with next hops
                if k % 16 == 0 and time.perf_counter() > deadline:
                    raise RoadmapTimeout(f"shortest paths among {n} corners")
                via = self.dist[:, k : k + 1] + self.dist[k : k + 1, :]
                better = via < self.dist
                if np.any(better):
                    self.dist = np.where(better, via, self.dist)
                    self.next = np.where(better, self.next[:, k : k + 1], self.next)

    def _visible(self, a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """Which segments a-b cross no box: in chunks, checking the deadline between them."""
        if boxes.shape[0] == 0 or a.shape[0] == 0:
            return np.ones(a.shape[0], dtype=bool)
        free = np.empty(a.shape[0], dtype=bool)
        step = max(1, PAIRS_PER_CHUNK // boxes.shape[0])
        for start in range(0, a.shape[0], step):
            if time.perf_counter() > self.deadline:
                raise RoadmapTimeout(f"visibility among {boxes.shape[0]} boxes")
            part = slice(start, start + step)
            free[part] = ~np.any(segments_hit_boxes(a[part], b[part], boxes), axis=1)
        return free

    def free(self, points: np.ndarray) -> np.ndarray:
        """Points not strictly inside any blocking box and inside the workspace."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        ws = self.workspace
        ok = (p[:, 0] >= ws[0]) & (p[:, 0] <= ws[1]) & (p[:, 1] >= ws[2]) & (p[:, 1] <= ws[3])
        if self.boxes.shape[0]:
            ok &= ~np.any(face_margin(p, self.boxes) < -1e-12, axis=1)
        return ok

    def path(self, q: np.ndarray, goal: np.ndarray) -> tuple[float, np.ndarray | None]:
        """Length and polyline (rows of points, q first, goal last) of the shortest path."""
        q, goal = np.asarray(q, float), np.asarray(goal, float)
        cost, paths = self.paths_to(q, goal[None, :])
        return float(cost[0]), paths[0]

    def paths_to(
        self, q: np.ndarray, cands: np.ndarray, *, best_only: bool = True
    ) -> tuple[np.ndarray, list[np.ndarray | None]]:
        """Shortest path lengths from q to each candidate point, and the polyline(s).

        With ``best_only`` only the cheapest candidate's polyline is built.
        Blocking boxes that contain q (a start within the margin of a wall)
        are shrunk for the segments leaving q; those that contain a candidate
        likewise for the segments reaching it.
        """
        q = np.asarray(q, dtype=float)
        cands = np.asarray(cands, dtype=float).reshape(-1, 2)
        boxes_q = _relax_for(q, self.boxes, self.eps)
        n, m = self.nodes.shape[0], cands.shape[0]
        relaxed = [_relax_for(c, boxes_q, self.eps) for c in cands]
        same = [r is boxes_q or np.array_equal(r, boxes_q) for r in relaxed]
        direct = np.zeros(m, dtype=bool)
        if all(same):
            direct = self._visible(np.repeat(q[None, :], m, axis=0), cands, boxes_q)
        else:
            for i in range(m):
                direct[i] = self._visible(q[None, :], cands[i : i + 1], relaxed[i])[0]
        costs = np.where(direct, np.linalg.norm(cands - q, axis=1), math.inf)
        best_uv: list[tuple[int, int] | None] = [None] * m
        if n:
            vis_q = self._visible(np.repeat(q[None, :], n, axis=0), self.nodes, boxes_q)
            first = np.where(vis_q, np.linalg.norm(self.nodes - q, axis=1), math.inf)
            reach = first[:, None] + self.dist  # (u, v): q -> u -> ... -> v
            via = np.argmin(reach, axis=0)
            reach_v = reach[via, np.arange(n)]
            a = np.repeat(cands, n, axis=0)
            b = np.tile(self.nodes, (m, 1))
            if all(same):
                vis_c = self._visible(a, b, boxes_q).reshape(m, n)
            else:
                vis_c = np.vstack(
                    [
                        self._visible(a[i * n : (i + 1) * n], self.nodes, relaxed[i])
                        for i in range(m)
                    ]
                )
            last = np.where(vis_c, np.linalg.norm(b - a, axis=1).reshape(m, n), math.inf)
            total = reach_v[None, :] + last  # (c, v)
            v_best = np.argmin(total, axis=1)
            t_best = total[np.arange(m), v_best]
            better = t_best < costs
            for i in np.flatnonzero(better):
                best_uv[i] = (int(via[v_best[i]]), int(v_best[i]))
            costs = np.where(better, t_best, costs)
        paths: list[np.ndarray | None] = [None] * m
        wanted = [int(np.argmin(costs))] if (best_only and m) else range(m)
        for i in wanted:
            if not math.isfinite(costs[i]):
                continue
            if best_uv[i] is None:
                paths[i] = np.array([q, cands[i]])
                continue
            u, v = best_uv[i]
            seq = [u]
            while seq[-1] != v:
                nxt = int(self.next[seq[-1], v])
                if nxt < 0 or len(seq) > n + 1:
                    break
                seq.append(nxt)
            paths[i] = np.vstack([q[None, :], self.nodes[seq], cands[i][None, :]])
        return costs, paths
