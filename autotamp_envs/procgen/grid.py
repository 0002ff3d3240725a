"""A jittered grid of cells with walls of varied thickness and passages of their own width.

Shared by the maze (small cells) and the floor plans (rooms): the grid lines
are jittered off the nominal grid, each line has its own thickness, and each
passage between two cells is a gap of its own width at its own place along
the wall. :meth:`GridLayout.crossing` gives the two points either side of a
passage; a route that joins crossing points and points inside cells with
straight lines keeps its clearance by construction (each cell's free space
is a rectangle, so convex).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from autotamp_envs.procgen.family import Redraw
from autotamp_envs.routes import Box, Point
from autotamp_envs.scenario import Obstacle

Edge = tuple[int, int]


def grid_lines(
    n: int,
    cell: float,
    jitter: float,
    thick: np.ndarray,
    rng: np.random.Generator,
    free_min: float,
) -> np.ndarray:
    """Line positions ``0 = x_0 < ... < x_n``, jittered, each cell at least ``free_min``
    wide inside its walls (the jitter is halved until that holds)."""
    nominal = np.arange(n + 1) * cell
    shift = rng.uniform(-1.0, 1.0, size=n + 1)
    shift[0] = shift[-1] = 0.0
    scale = jitter * cell
    for _ in range(12):
        x = np.round(nominal + shift * scale, 2)
        free = np.diff(x) - thick[:-1] / 2 - thick[1:] / 2
        if free.min() >= free_min:
            return x
        scale /= 2
    raise Redraw


def spanning_tree(cols: int, rows: int, rng: np.random.Generator) -> set[Edge]:
    """A random spanning tree of the cell grid (depth-first: long corridors, dead ends)."""
    n = cols * rows
    seen = np.zeros(n, dtype=bool)
    first = int(rng.integers(n))
    stack = [first]
    seen[first] = True
    edges: set[Edge] = set()
    while stack:
        c = stack[-1]
        i, j = c % cols, c // cols
        nbrs = [
            (i + di) + (j + dj) * cols
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < cols and 0 <= j + dj < rows and not seen[(i + di) + (j + dj) * cols]
        ]
        if not nbrs:
            stack.pop()
            continue
        nxt = nbrs[int(rng.integers(len(nbrs)))]
        seen[nxt] = True
        edges.add((min(c, nxt), max(c, nxt)))
        stack.append(nxt)
    return edges


def grid_neighbours(cols: int, rows: int) -> list[Edge]:
    """Every pair of side-by-side cells ``(a, b)``, ``a < b``."""
    return [
        (c, c + step)
        for c in range(cols * rows)
        for step, ok in ((1, c % cols < cols - 1), (cols, c // cols < rows - 1))
        if ok
    ]


def adjacency(n: int, edges: Iterable[Edge]) -> list[list[int]]:
    adj: list[list[int]] = [[] for _ in range(n)]
    for a, b in sorted(edges):
        adj[a].append(b)
        adj[b].append(a)
    return adj


def bfs(
    adj: list[list[int]], start: int, blocked: Iterable[Edge] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Distances (-1: unreachable) and parents from ``start``, not using ``blocked`` edges
    (nor entering cells whose every edge is blocked)."""
    blocked = set(blocked)
    n = len(adj)
    dist = np.full(n, -1)
    parent = np.full(n, -1)
    dist[start] = 0
    q = deque([start])
    while q:
        c = q.popleft()
        for d in adj[c]:
            if dist[d] < 0 and (min(c, d), max(c, d)) not in blocked:
                dist[d] = dist[c] + 1
                parent[d] = c
                q.append(d)
    return dist, parent


def path_to(parent: np.ndarray, goal: int) -> list[int]:
    """The cells from the BFS start to ``goal`` (``[goal]`` alone if it is the start)."""
    out = [goal]
    while parent[out[-1]] >= 0:
        out.append(int(parent[out[-1]]))
    return out[::-1]


@dataclass(frozen=True)
class GridLayout:
    """Grid lines ``xs``/``ys`` with thicknesses ``tv``/``th``, and the passages: edge ->
    the gap ``(lo, hi)`` along its wall."""

    cols: int
    rows: int
    xs: np.ndarray
    ys: np.ndarray
    tv: np.ndarray
    th: np.ndarray
    gaps: dict[Edge, tuple[float, float]]

    @staticmethod
    def draw(
        cols: int,
        rows: int,
        cell: float,
        jitter: float,
        thickness: tuple[float, float],
        free_min: float,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Jittered lines and their thicknesses: ``xs, ys, tv, th``."""
        tv = np.round(rng.uniform(*thickness, size=cols + 1), 2)
        th = np.round(rng.uniform(*thickness, size=rows + 1), 2)
        xs = grid_lines(cols, cell, jitter, tv, rng, free_min)
        ys = grid_lines(rows, cell, jitter, th, rng, free_min)
        return xs, ys, tv, th

    @staticmethod
    def passages(
        cols: int,
        xs: np.ndarray,
        ys: np.ndarray,
        tv: np.ndarray,
        th: np.ndarray,
        edges: Iterable[Edge],
        width: tuple[float, float],
        narrowest: float,
        rng: np.random.Generator,
    ) -> dict[Edge, tuple[float, float]]:
        """A gap per edge: width drawn from ``width`` (at least ``narrowest``, at most the
        wall's free length), placed uniformly along the wall."""
        gaps: dict[Edge, tuple[float, float]] = {}
        for a, b in sorted(edges):
            i, j = a % cols, a // cols
            if b == a + 1:  # vertical wall on line i + 1, along y in row j
                lo, hi = ys[j] + th[j] / 2, ys[j + 1] - th[j + 1] / 2
            else:  # horizontal wall on line j + 1, along x in column i
                lo, hi = xs[i] + tv[i] / 2, xs[i + 1] - tv[i + 1] / 2
            room = float(np.floor((hi - lo) * 1000) / 1000)
            w = max(min(float(rng.uniform(*width)), room), narrowest)
            w = min(float(np.ceil(w * 1000) / 1000), room)  # whole millimetres
            c = float(rng.uniform(lo + w / 2, hi - w / 2))
            g0 = round(c - w / 2, 3)
            gaps[(a, b)] = (g0, round(g0 + w, 3))
        return gaps

    @property
    def n(self) -> int:
        return self.cols * self.rows

    def cell_rect(self, c: int, margin: float = 0.0) -> Box:
        """The free space of cell ``c`` inside its walls, shrunk by ``margin``."""
        i, j = c % self.cols, c // self.cols
        xs, ys, tv, th = self.xs, self.ys, self.tv, self.th
        return (
            round(float(xs[i] + tv[i] / 2 + margin), 3),
            round(float(xs[i + 1] - tv[i + 1] / 2 - margin), 3),
            round(float(ys[j] + th[j] / 2 + margin), 3),
            round(float(ys[j + 1] - th[j + 1] / 2 - margin), 3),
        )

    def spot(self, c: int, margin: float, rng: np.random.Generator) -> Point:
        """A point drawn uniformly in cell ``c`` at least ``margin`` from its walls (0.01 m)."""
        x0, x1, y0, y1 = self.cell_rect(c, margin)
        return (round(float(rng.uniform(x0, x1)), 2), round(float(rng.uniform(y0, y1)), 2))

    def door_box(self, edge: Edge) -> Box:
        """The passage itself: the gap across the wall's thickness."""
        a, b = edge
        g0, g1 = self.gaps[edge]
        if b == a + 1:
            k = a % self.cols + 1
            x, t = float(self.xs[k]), float(self.tv[k])
            return (round(x - t / 2, 3), round(x + t / 2, 3), g0, g1)
        k = a // self.cols + 1
        y, t = float(self.ys[k]), float(self.th[k])
        return (g0, g1, round(y - t / 2, 3), round(y + t / 2, 3))

    def crossing(self, edge: Edge, start: int, off: float) -> tuple[Point, Point]:
        """The points either side of a passage, ``off`` from the wall's faces, ``start``'s
        side first."""
        lo, hi = edge
        g0, g1 = self.gaps[edge]
        g = (g0 + g1) / 2
        if hi == lo + 1:
            k = lo % self.cols + 1
            x, t = float(self.xs[k]), float(self.tv[k])
            a, b = (round(x - t / 2 - off, 3), g), (round(x + t / 2 + off, 3), g)
        else:
            k = lo // self.cols + 1
            y, t = float(self.ys[k]), float(self.th[k])
            a, b = (g, round(y - t / 2 - off, 3)), (g, round(y + t / 2 + off, 3))
        return (a, b) if start == lo else (b, a)

    def route_points(self, cells: list[int], off: float) -> tuple[list[Point], list[Edge]]:
        """Crossing points along a cell route, and the edge each pair of them crosses."""
        points: list[Point] = []
        edges: list[Edge] = []
        for a, b in itertools.pairwise(cells):
            edge = (min(a, b), max(a, b))
            points += list(self.crossing(edge, a, off))
            edges.append(edge)
        return points, edges

    def walls(self) -> list[Obstacle]:
        """Maximal wall runs along every grid line, broken at the passages, named wall1..."""
        cols, rows = self.cols, self.rows
        xs, ys, tv, th = self.xs, self.ys, self.tv, self.th
        x_end, y_end = float(xs[-1]), float(ys[-1])
        out: list[Obstacle] = []

        def add(box: tuple[float, float, float, float]) -> None:
            b = (max(0.0, box[0]), min(x_end, box[1]), max(0.0, box[2]), min(y_end, box[3]))
            out.append(Obstacle(f"wall{len(out) + 1}", tuple(round(float(v), 3) for v in b)))

        for i in range(cols + 1):  # vertical lines
            pieces = []
            for j in range(rows):
                lo, hi = ys[j] - th[j] / 2, ys[j + 1] + th[j + 1] / 2
                edge = (j * cols + i - 1, j * cols + i) if 0 < i < cols else None
                pieces += _broken(lo, hi, self.gaps.get(edge))
            for lo, hi in _runs(pieces):
                add((xs[i] - tv[i] / 2, xs[i] + tv[i] / 2, lo, hi))
        for j in range(rows + 1):  # horizontal lines
            pieces = []
            for i in range(cols):
                lo, hi = xs[i] - tv[i] / 2, xs[i + 1] + tv[i + 1] / 2
                edge = ((j - 1) * cols + i, j * cols + i) if 0 < j < rows else None
                pieces += _broken(lo, hi, self.gaps.get(edge))
            for lo, hi in _runs(pieces):
                add((lo, hi, ys[j] - th[j] / 2, ys[j] + th[j] / 2))
        return out

    @staticmethod
    def max_walls(cols: int, rows: int) -> int:
        """Most wall runs: one per grid line, plus one per possible passage."""
        return cols + rows + 2 + len(grid_neighbours(cols, rows))


def _broken(lo: float, hi: float, gap: tuple[float, float] | None) -> list[tuple[float, float]]:
    return [(lo, hi)] if gap is None else [(lo, gap[0]), (gap[1], hi)]


def _runs(pieces: list[tuple[float, float]]) -> list[tuple[float, float]]:
    merged: list[list[float]] = []
    for lo, hi in sorted(pieces):
        if hi - lo <= 1e-9:
            continue
        if merged and lo <= merged[-1][1] + 1e-9:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(a, b) for a, b in merged]
