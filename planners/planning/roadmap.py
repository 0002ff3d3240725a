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

import itertools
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


GRID_ABOVE = 28
"""Blocking boxes beyond which :func:`make_roadmap` builds a :class:`GridRoadmap`: the
visibility graph's cost grows with the cube of the boxes (O(n^2 B) visibility tests,
O(n^3) shortest paths), the grid's with its cells only."""

GRID_CELLS = 90_000
"""Cells of a grid roadmap at most (its resolution follows from the workspace's area)."""


def _overlapping(boxes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Which boxes overlap the rectangle ``lo``-``hi`` (only they can block a segment in it)."""
    return (
        (boxes[:, 0] <= hi[0])
        & (boxes[:, 1] >= lo[0])
        & (boxes[:, 2] <= hi[1])
        & (boxes[:, 3] >= lo[1])
    )


def make_roadmap(
    boxes: np.ndarray, workspace: np.ndarray, scale: float, deadline: float = math.inf
) -> Roadmap | GridRoadmap:
    """The roadmap for a set of blocking boxes: the exact visibility graph for a few
    tens of boxes, a grid with cached distance fields for more (mazes, depots)."""
    boxes = as_boxes(boxes)
    if boxes.shape[0] > GRID_ABOVE:
        return GridRoadmap(boxes, workspace, scale, deadline)
    return Roadmap(boxes, workspace, scale, deadline)


class GridRoadmap:
    """Shortest paths among many boxes on an 8-connected grid, straightened exactly.

    Free cells are those whose centre keeps half a cell diagonal from every
    blocking box, so a move between two neighbouring free centres never touches
    one; a query runs Dijkstra (scipy) from the start's cell once and caches the
    distance field, so the cost per query is O(C log C) for C cells, whatever the
    number of boxes. The returned polyline is the grid path with its corners cut
    where the straight segment is free (checked exactly against the boxes), so it
    is collision-free like the visibility graph's, and a few percent longer than the
    shortest path through gaps wider than about two cells (narrower ones are lost).
    Same interface as :class:`Roadmap` (``nodes`` is empty:
    region candidates come from the region's own sample points).
    """

    CACHE = 96  # distance fields kept (one per start cell)
    LOOKAHEAD = 64  # corners of the grid path tried as the end of one straight segment

    def __init__(
        self,
        boxes: np.ndarray,
        workspace: np.ndarray,
        scale: float,
        deadline: float = math.inf,
        cells: int = GRID_CELLS,
    ) -> None:
        from scipy.sparse import coo_matrix

        self.boxes = as_boxes(boxes)
        self.workspace = np.asarray(workspace, dtype=float)
        self.deadline = deadline
        self.eps = 1e-4 * scale
        self.nodes = np.zeros((0, 2))
        ws = self.workspace
        w, h = max(ws[1] - ws[0], 1e-9), max(ws[3] - ws[2], 1e-9)
        self.h = math.sqrt(w * h / cells)
        self.xs = np.linspace(ws[0], ws[1], max(2, int(w / self.h) + 1))
        self.ys = np.linspace(ws[2], ws[3], max(2, int(h / self.h) + 1))
        self.h = max(float(self.xs[1] - self.xs[0]), float(self.ys[1] - self.ys[0]))
        nx, ny = len(self.xs), len(self.ys)
        free = np.ones((nx, ny), dtype=bool)
        keep = self.h / math.sqrt(2) + self.eps
        for b in self.boxes:
            i0, i1 = np.searchsorted(self.xs, [b[0] - keep, b[1] + keep])
            j0, j1 = np.searchsorted(self.ys, [b[2] - keep, b[3] + keep])
            free[i0:i1, j0:j1] = False
        self.grid_free = free
        index = -np.ones((nx, ny), dtype=np.intp)
        index[free] = np.arange(int(free.sum()))
        self.index = index
        cells_ij = np.argwhere(free)
        self.cells = np.column_stack([self.xs[cells_ij[:, 0]], self.ys[cells_ij[:, 1]]])
        rows, cols, weights = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = index[max(0, -di) : nx - max(0, di), max(0, -dj) : ny - max(0, dj)]
            b = index[max(0, di) : nx - max(0, -di), max(0, dj) : ny - max(0, -dj)]
            ok = (a >= 0) & (b >= 0)
            rows.append(a[ok])
            cols.append(b[ok])
            weights.append(np.full(int(ok.sum()), self.h * math.hypot(di, dj)))
        r, c, wt = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
        m = self.cells.shape[0]
        self.graph = coo_matrix(
            (np.concatenate([wt, wt]), (np.concatenate([r, c]), np.concatenate([c, r]))),
            shape=(m, m),
        ).tocsr()
        self._fields: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        if time.perf_counter() > deadline:
            raise RoadmapTimeout(f"a grid among {self.boxes.shape[0]} boxes")

    def free(self, points: np.ndarray) -> np.ndarray:
        """Points not strictly inside any blocking box and inside the workspace."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        ws = self.workspace
        ok = (p[:, 0] >= ws[0]) & (p[:, 0] <= ws[1]) & (p[:, 1] >= ws[2]) & (p[:, 1] <= ws[3])
        if self.boxes.shape[0]:
            ok &= ~np.any(face_margin(p, self.boxes) < -1e-12, axis=1)
        return ok

    def _visible(self, a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        if boxes.shape[0] == 0 or a.shape[0] == 0:
            return np.ones(a.shape[0], dtype=bool)
        return ~np.any(segments_hit_boxes(a, b, boxes), axis=1)

    def _attach(self, p: np.ndarray, boxes: np.ndarray) -> tuple[int, float]:
        """The nearest free cell seen from ``p`` in a straight line, and how far it is."""
        nx, ny = self.grid_free.shape
        ci = int(np.clip(np.searchsorted(self.xs, p[0]), 0, nx - 1))
        cj = int(np.clip(np.searchsorted(self.ys, p[1]), 0, ny - 1))
        for reach in (2, 5, 12):
            win = self.index[
                max(0, ci - reach) : min(nx, ci + reach + 1),
                max(0, cj - reach) : min(ny, cj + reach + 1),
            ]
            ids = win[win >= 0]
            if ids.size == 0:
                continue
            pts = self.cells[ids]
            d = np.linalg.norm(pts - p, axis=1)
            order = np.argsort(d)[:12]
            lo, hi = np.minimum(pts[order].min(0), p), np.maximum(pts[order].max(0), p)
            near = boxes[_overlapping(boxes, lo, hi)]
            seen = self._visible(np.repeat(p[None, :], len(order), axis=0), pts[order], near)
            if np.any(seen):
                k = order[int(np.argmax(seen))]
                return int(ids[k]), float(d[k])
        return -1, math.inf

    def _field(self, source: int) -> tuple[np.ndarray, np.ndarray]:
        from scipy.sparse.csgraph import dijkstra

        hit = self._fields.pop(source, None)
        if hit is None:
            if time.perf_counter() > self.deadline:
                raise RoadmapTimeout(f"distances on a grid among {self.boxes.shape[0]} boxes")
            dist, pred = dijkstra(self.graph, indices=source, return_predecessors=True)
            hit = (dist, pred)
            while len(self._fields) >= self.CACHE:
                self._fields.pop(next(iter(self._fields)))
        self._fields[source] = hit
        return hit

    def _sight(self, a: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Which segments from ``a`` to each of ``ends`` pass free cells only (sampled every
        half cell): a fast test whose result is confirmed exactly afterwards."""
        length = np.linalg.norm(ends - a, axis=1)
        m = max(2, int(np.ceil(length.max() / (0.5 * self.h))) + 1)
        t = np.linspace(0.0, 1.0, m)
        pts = a[None, None, :] + t[None, :, None] * (ends - a)[:, None, :]
        nx, ny = self.grid_free.shape
        i = np.clip(np.rint((pts[..., 0] - self.xs[0]) / (self.xs[1] - self.xs[0])), 0, nx - 1)
        j = np.clip(np.rint((pts[..., 1] - self.ys[0]) / (self.ys[1] - self.ys[0])), 0, ny - 1)
        return np.all(self.grid_free[i.astype(np.intp), j.astype(np.intp)], axis=1)

    def _straighten(self, pts: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
        """The polyline with corners cut where the straight segment passes free cells;
        each cut is then checked exactly (segments from the first point against
        ``first``, to the last against ``last``: the boxes relaxed for a start or an end
        near a wall; the others against all) and, where it fails, the grid path kept."""
        if pts.shape[0] > 2:  # the cells in the middle of straight runs first
            d = np.diff(pts, axis=0)
            turn = np.abs(d[1:, 0] * d[:-1, 1] - d[1:, 1] * d[:-1, 0]) > 1e-12
            pts = pts[np.concatenate([[True], turn, [True]])]
        n = pts.shape[0]
        keep = [0]
        i = 0
        while i < n - 1:
            for reach in (8, self.LOOKAHEAD):  # near corners first: most cuts are short
                ahead = pts[i + 1 : i + 1 + reach]
                ok = self._sight(pts[i], ahead)
                ok[0] = True
                if not ok[-1] or len(ahead) < reach:
                    break
            i = i + 1 + int(np.flatnonzero(ok)[-1])
            keep.append(i)
        out = [pts[0]]
        for a, b in itertools.pairwise(keep):
            if b == a + 1:
                out.append(pts[b])
                continue
            boxes = first if a == 0 else (last if b == n - 1 else self.boxes)
            lo, hi = np.minimum(pts[a], pts[b]), np.maximum(pts[a], pts[b])
            near = boxes[_overlapping(boxes, lo, hi)]
            if self._visible(pts[a][None, :], pts[b][None, :], near)[0]:
                out.append(pts[b])
            else:
                out.extend(pts[a + 1 : b + 1])
        return np.array(out)

    def path(self, q: np.ndarray, goal: np.ndarray) -> tuple[float, np.ndarray | None]:
        """Length and polyline (rows of points, q first, goal last) of a short path."""
        cost, paths = self.paths_to(np.asarray(q, float), np.asarray(goal, float)[None, :])
        return float(cost[0]), paths[0]

    def paths_to(
        self, q: np.ndarray, cands: np.ndarray, *, best_only: bool = True
    ) -> tuple[np.ndarray, list[np.ndarray | None]]:
        """Path lengths from q to each candidate point (along the grid: upper bounds of
        the straightened polylines' lengths, so that candidates are ranked alike), and the
        polyline(s); like :meth:`Roadmap.paths_to`."""
        q = np.asarray(q, dtype=float)
        cands = np.asarray(cands, dtype=float).reshape(-1, 2)
        m = cands.shape[0]
        boxes_q = _relax_for(q, self.boxes, self.eps)
        relaxed = [_relax_for(c, boxes_q, self.eps) for c in cands]
        direct = np.zeros(m, dtype=bool)
        for i in range(m):
            lo, hi = np.minimum(q, cands[i]), np.maximum(q, cands[i])
            near = relaxed[i][_overlapping(relaxed[i], lo, hi)]
            direct[i] = self._visible(q[None, :], cands[i : i + 1], near)[0]
        costs = np.where(direct, np.linalg.norm(cands - q, axis=1), math.inf)
        src, lead = self._attach(q, boxes_q)
        ends: list[tuple[int, float]] = [(-1, math.inf)] * m
        if src >= 0:
            dist, pred = self._field(src)
            for i in range(m):
                if direct[i]:
                    continue
                cell, tail = self._attach(cands[i], relaxed[i])
                if cell >= 0 and math.isfinite(dist[cell]):
                    ends[i] = (cell, tail)
                    costs[i] = lead + dist[cell] + tail
        paths: list[np.ndarray | None] = [None] * m
        wanted = [int(np.argmin(costs))] if (best_only and m) else range(m)
        for i in wanted:
            if not math.isfinite(costs[i]):
                continue
            if direct[i]:
                paths[i] = np.array([q, cands[i]])
                continue
            cell = ends[i][0]
            chain = [cell]
            while chain[-1] != src:
                chain.append(int(pred[chain[-1]]))
            line = np.vstack([q[None, :], self.cells[chain[::-1]], cands[i][None, :]])
            line = self._straighten(line, boxes_q, relaxed[i])
            paths[i] = line
        return costs, paths
