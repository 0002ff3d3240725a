"""Generated maze and depot worlds for the planner's scale curve (``bench planner --scale``).

Two families, both sized by one number so that a curve can be drawn against it:

- ``maze n``: an ``n x n`` grid of 1 m cells carved into a perfect maze (a
  random spanning tree, depth-first), its interior walls as thin boxes
  (collinear pieces merged); pickups in distinct cells, far from the starts.
- ``depot n``: an open floor with ``n`` rows of shelves (boxes) broken by
  cross aisles; pickups in the aisles beside the shelves.

Each problem asks for ``tasks`` pickups to be visited by some robot
(``F enter(pickup_k)``) with ``robots`` robots; the horizon is twice a greedy
allocation's makespan along the maze's (or the floor's) cell graph, plus a
margin, so every problem is feasible for a planner that allocates sensibly.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from planners.planning import PlanningProblem

CELL = 1.0  # metres per maze cell
WALL = 0.1  # wall thickness
RADIUS = 0.15
VMAX = 1.0


@dataclass
class ScaleWorld:
    """One generated problem, with the figures the curve is drawn against."""

    family: str
    size: int
    robots: int
    tasks: int
    problem: PlanningProblem

    @property
    def walls(self) -> int:
        return len(self.problem.obstacles)


def _merged_walls(segments: list[tuple[int, int, int, int]]) -> list[list[float]]:
    """Boxes for unit wall segments ``(x0, y0, x1, y1)`` on the cell lattice, collinear runs
    merged into one box each."""
    horizontal: dict[int, list[int]] = {}
    vertical: dict[int, list[int]] = {}
    for x0, y0, x1, y1 in segments:
        if y0 == y1:
            horizontal.setdefault(y0, []).append(min(x0, x1))
        else:
            vertical.setdefault(x0, []).append(min(y0, y1))
    half = WALL / 2
    boxes = []
    for fixed, starts, along_x in [
        *((y, s, True) for y, s in horizontal.items()),
        *((x, s, False) for x, s in vertical.items()),
    ]:
        starts = sorted(starts)
        run = [starts[0], starts[0] + 1]
        runs = []
        for s in starts[1:]:
            if s == run[1]:
                run[1] = s + 1
            else:
                runs.append(run)
                run = [s, s + 1]
        runs.append(run)
        for a, b in runs:
            lo, hi = a * CELL - half, b * CELL + half
            c = fixed * CELL
            boxes.append([lo, hi, c - half, c + half] if along_x else [c - half, c + half, lo, hi])
    return sorted(boxes)


def _maze(n: int, rng: np.random.Generator) -> tuple[list[list[float]], dict]:
    """Interior walls of a perfect n x n maze and its cell adjacency."""
    seen = np.zeros((n, n), dtype=bool)
    open_edges: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    stack = [(int(rng.integers(n)), int(rng.integers(n)))]
    seen[stack[0]] = True
    while stack:
        i, j = stack[-1]
        options = [
            (i + di, j + dj)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < n and 0 <= j + dj < n and not seen[i + di, j + dj]
        ]
        if not options:
            stack.pop()
            continue
        nxt = options[int(rng.integers(len(options)))]
        seen[nxt] = True
        open_edges.add(((i, j), nxt))
        open_edges.add((nxt, (i, j)))
        stack.append(nxt)
    segments = []
    for i in range(n):
        for j in range(n):
            if i + 1 < n and ((i, j), (i + 1, j)) not in open_edges:
                segments.append((i + 1, j, i + 1, j + 1))  # wall on x = i + 1
            if j + 1 < n and ((i, j), (i, j + 1)) not in open_edges:
                segments.append((i, j + 1, i + 1, j + 1))  # wall on y = j + 1
    adjacency: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for a, b in open_edges:
        adjacency.setdefault(a, []).append(b)
    return _merged_walls(segments), adjacency


def _depot(n: int) -> tuple[list[list[float]], dict, int, int]:
    """Shelf rows of an ``n``-row depot: boxes, the free cells' adjacency, width, height."""
    width, height = 2 * n + 4, 2 * n + 1
    shelf = np.zeros((width, height), dtype=bool)  # cells taken by shelves
    boxes = []
    for row in range(n):
        y = 2 * row + 1
        for x0 in range(2, width - 2, 5):
            x1 = min(x0 + 4, width - 2)
            shelf[x0:x1, y] = True
            lo, hi = y * CELL + 0.15, (y + 1) * CELL - 0.15
            boxes.append([x0 * CELL + 0.05, x1 * CELL - 0.05, lo, hi])
    adjacency: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for i in range(width):
        for j in range(height):
            if shelf[i, j]:
                continue
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                a, b = i + di, j + dj
                if 0 <= a < width and 0 <= b < height and not shelf[a, b]:
                    adjacency.setdefault((i, j), []).append((a, b))
    return boxes, adjacency, width, height


def _cell_distances(adjacency: dict, source: tuple[int, int]) -> dict[tuple[int, int], int]:
    out = {source: 0}
    queue = deque([source])
    while queue:
        c = queue.popleft()
        for d in adjacency.get(c, []):
            if d not in out:
                out[d] = out[c] + 1
                queue.append(d)
    return out


def _greedy_makespan(adjacency: dict, starts: list, pickups: list) -> float:
    """Cells walked by the longest robot when each next pickup goes to the robot that
    would finish it earliest (a feasible allocation, for the horizon)."""
    dist = {c: _cell_distances(adjacency, c) for c in {*starts, *pickups}}
    pos, spent = list(starts), [0.0] * len(starts)
    left = list(pickups)
    while left:
        r, k = min(
            ((r, k) for r in range(len(pos)) for k in range(len(left))),
            key=lambda rk: spent[rk[0]] + dist[pos[rk[0]]][left[rk[1]]],
        )
        spent[r] += dist[pos[r]][left[k]]
        pos[r] = left.pop(k)
    return max(spent)


def generate(family: str, size: int, robots: int, tasks: int, seed: int) -> ScaleWorld:
    """One feasible problem of the family (``maze`` or ``depot``), sized ``size``."""
    if family not in ("maze", "depot"):
        raise ValueError(f"unknown world family {family!r}; expected 'maze' or 'depot'")
    if size < 2 or robots < 1 or tasks < 1:
        raise ValueError(f"need size >= 2, robots >= 1, tasks >= 1; got {size}, {robots}, {tasks}")
    rng = np.random.default_rng([seed, size, robots, tasks, family == "maze"])
    if family == "maze":
        boxes, adjacency = _maze(size, rng)
        width = height = size
    else:
        boxes, adjacency, width, height = _depot(size)
    cells = sorted(adjacency)
    if robots + tasks > len(cells):
        raise ValueError(f"{family} {size} has {len(cells)} free cells: too few for the problem")
    order = rng.permutation(len(cells))
    starts = [cells[k] for k in order[:robots]]
    pickups = [cells[k] for k in order[robots : robots + tasks]]
    side = 0.6 * CELL if family == "maze" else 0.5 * CELL
    regions = {}
    for k, (i, j) in enumerate(pickups):
        cx, cy = (i + 0.5) * CELL, (j + 0.5) * CELL
        regions[f"pickup{k + 1}"] = [cx - side / 2, cx + side / 2, cy - side / 2, cy + side / 2]
    formula = " & ".join(f"F enter(pickup{k + 1})" for k in range(tasks))
    walked = _greedy_makespan(adjacency, starts, pickups) * CELL
    horizon = math.ceil(2.0 * walked / VMAX + 10.0)
    problem = PlanningProblem(
        formula,
        regions,
        [((i + 0.5) * CELL, (j + 0.5) * CELL) for i, j in starts],
        obstacles=boxes,
        workspace=[0.0, width * CELL, 0.0, height * CELL],
        radius=RADIUS,
        vmax=VMAX,
        horizon=float(horizon),
    )
    return ScaleWorld(family, size, robots, tasks, problem)


# the three curves: map size (2 robots, 4 pickups), robots (maze 8, 8 pickups),
# task length (maze 8, 2 robots); each point on ``cases`` seeds of both families
CURVES: dict[str, list[tuple[int, int, int]]] = {
    "map size": [(s, 2, 4) for s in (4, 6, 8, 10, 12, 15)],
    "robots": [(8, r, 8) for r in (1, 2, 4, 6, 8)],
    "task length": [(8, 2, t) for t in (2, 4, 8, 12)],
}
