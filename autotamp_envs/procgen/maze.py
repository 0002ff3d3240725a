"""Key-door mazes, generalising Chip's Challenge: one robot, keys that open doors, a goal.

A maze of ``cols x rows`` cells (a random spanning tree, plus loops) whose
walls are off the grid: every grid line is jittered and has its own
thickness, and every passage is a gap of its own width at its own place
along the wall, down to the robot's diameter plus ``gap_margin``. Key/door
pairs lie in forced order along the route from start to goal: door ``m`` is
a bridge of the maze (no loop passes round it), key ``m`` lies before it,
behind door ``m - 1``, in the farthest dead end of its compartment at the
higher levels. The witness is the cell route through every key in order,
shortened by straight lines wherever they keep clear of the walls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autotamp_envs.procgen.clearance import shorten
from autotamp_envs.procgen.family import Family, GeneratedCase, Redraw, witness_speed
from autotamp_envs.procgen.grid import (
    GridLayout,
    adjacency,
    bfs,
    grid_neighbours,
    path_to,
    spanning_tree,
)
from autotamp_envs.procgen.task import Seq, Until, Visit, choose_phrasings, describe_set
from autotamp_envs.procgen.task import formula as tree_formula
from autotamp_envs.procgen.task import instruction as tree_instruction
from autotamp_envs.routes import Box, timed_polyline
from autotamp_envs.scenario import Region

PAIR_COLORS = ("red", "blue", "green", "yellow", "purple", "orange")
#: How the maze's regions are described (they are not rooms: no colour alone).
NAMING = ("name", "color function")


@dataclass(frozen=True)
class MazeKnobs:
    """The knobs of a maze level (lengths in metres)."""

    cols: int
    rows: int
    pairs: int  # key/door pairs, in forced order (at most 6)
    cell: float  # nominal cell size
    loops: float  # fraction of the walls inside a compartment that get a passage too
    jitter: float  # grid-line jitter, a fraction of the cell
    thickness: tuple[float, float]  # wall thickness range
    gap: tuple[float, float]  # passage width range (clipped to the wall's free length)
    gap_margin: float  # narrowest passage = robot diameter + this
    key_size: float  # side of a key's square
    hidden_keys: bool  # keys in the farthest dead end of their compartment
    waypoints: int  # waypoint budget per plan (a witness beyond it is redrawn)


LEVELS = {
    1: MazeKnobs(4, 4, 2, 1.6, 0.0, 0.0, (0.1, 0.1), (2.0, 2.0), 0.3, 0.4, False, 24),
    2: MazeKnobs(6, 6, 3, 1.4, 0.1, 0.1, (0.08, 0.16), (0.7, 1.1), 0.2, 0.35, False, 40),
    3: MazeKnobs(8, 8, 4, 1.25, 0.15, 0.18, (0.06, 0.22), (0.45, 0.8), 0.1, 0.3, True, 96),
    4: MazeKnobs(11, 11, 5, 1.1, 0.2, 0.22, (0.05, 0.25), (0.36, 0.6), 0.06, 0.26, True, 192),
    5: MazeKnobs(15, 15, 6, 1.0, 0.2, 0.25, (0.05, 0.28), (0.34, 0.5), 0.04, 0.22, True, 256),
}


class Maze(Family):
    """Key-door mazes (Chip's Challenge generalised)."""

    name = "Maze"
    code = 101
    generalises = "key-door mazes generalising Chip's Challenge"
    constraint = "Key-Door Maze"
    radius = 0.15
    vmax = 1.0
    levels = LEVELS

    def workspace(self, knobs: MazeKnobs) -> Box:
        return (0.0, round(knobs.cols * knobs.cell, 2), 0.0, round(knobs.rows * knobs.cell, 2))

    def max_regions(self, knobs: MazeKnobs) -> int:
        return 2 * knobs.pairs + 1

    def max_obstacles(self, knobs: MazeKnobs) -> int:
        return GridLayout.max_walls(knobs.cols, knobs.rows)

    def horizon(self, knobs: MazeKnobs) -> float:
        # a bound on a witness: every cell crossed once per stage, at 0.8 vmax, rounded up
        cells = knobs.cols * knobs.rows
        return float(np.ceil(cells * knobs.cell * 1.5 / witness_speed(self) / 10) * 10)

    def summary(self, knobs: MazeKnobs) -> str:
        return (
            f"{knobs.cols}x{knobs.rows} cells of {knobs.cell:g} m, {knobs.pairs} key/door pairs, "
            f"loops {knobs.loops:g}, passages {knobs.gap[0]:g}-{knobs.gap[1]:g} m"
        )

    def generate(self, knobs: MazeKnobs, rng: np.random.Generator) -> GeneratedCase:
        if not 1 <= knobs.pairs <= len(PAIR_COLORS):
            raise ValueError(f"pairs must be 1..{len(PAIR_COLORS)}, got {knobs.pairs}")
        r = self.radius
        clear = knobs.gap_margin / 2  # clearance on each side of the narrowest passage
        cols, rows = knobs.cols, knobs.rows
        n = cols * rows
        free_min = max(2 * (r + clear), knobs.key_size) + 0.1
        xs, ys, tv, th = GridLayout.draw(
            cols, rows, knobs.cell, knobs.jitter, knobs.thickness, free_min, rng
        )

        # --- topology: tree, start/goal, doors on the main path, loops inside compartments
        tree = spanning_tree(cols, rows, rng)
        adj = adjacency(n, tree)
        start_cell = int(rng.integers(n))
        dist, parent = bfs(adj, start_cell)
        goal_cell = int(np.argmax(dist))
        main = path_to(parent, goal_cell)
        k = knobs.pairs
        if len(main) < 2 * k + 2:
            raise Redraw
        spots = []
        for m in range(1, k + 1):
            base = round(m * (len(main) - 1) / (k + 1))
            spots.append(int(np.clip(base + rng.integers(-1, 2), 1, len(main) - 2)))
        if len(set(spots)) < k or sorted(spots) != spots:
            raise Redraw
        doors = [(min(main[s], main[s + 1]), max(main[s], main[s + 1])) for s in spots]
        door_set = set(doors)
        comp = np.full(n, -1)
        entries = [start_cell] + [main[s + 1] for s in spots]
        for m, entry in enumerate(entries):
            d, _ = bfs(adj, entry, door_set)
            comp[d >= 0] = m
        edges = set(tree)
        closed = [
            e for e in grid_neighbours(cols, rows) if e not in edges and comp[e[0]] == comp[e[1]]
        ]
        for idx in rng.permutation(len(closed))[: round(knobs.loops * len(closed))]:
            edges.add(closed[int(idx)])
        adj = adjacency(n, edges)

        # --- keys: in compartment m-1, a far dead end (hidden) or any cell but the start
        key_cells = []
        for m in range(k):
            entry = entries[m]
            d, _ = bfs(adj, entry, door_set)
            cand = [c for c in range(n) if comp[c] == m and c != start_cell and c != entry]
            if not cand:
                cand = [c for c in range(n) if comp[c] == m and c != start_cell]
            if not cand:
                raise Redraw
            if knobs.hidden_keys:
                ends = [c for c in cand if len(adj[c]) == 1] or cand
                far = max(d[c] for c in ends)
                cand = [c for c in ends if d[c] == far]
            key_cells.append(cand[int(rng.integers(len(cand)))])

        # --- geometry of passages and walls
        gaps = GridLayout.passages(cols, xs, ys, tv, th, edges, knobs.gap, 2 * (r + clear), rng)
        grid = GridLayout(cols, rows, xs, ys, tv, th, gaps)
        walls = grid.walls()

        # --- regions: keys and the goal are squares in their cells, doors the passages
        def square(p: tuple[float, float], h: float) -> Box:
            return (round(p[0] - h, 3), round(p[0] + h, 3), round(p[1] - h, 3), round(p[1] + h, 3))

        regions: list[Region] = []
        key_points = [grid.spot(key_cells[m], r + clear, rng) for m in range(k)]
        for m in range(k):
            box = square(key_points[m], knobs.key_size / 2)
            regions.append(Region(f"key{m + 1}", PAIR_COLORS[m], "key", box))
        for m in range(k):
            regions.append(Region(f"door{m + 1}", PAIR_COLORS[m], "door", grid.door_box(doors[m])))
        goal_point = grid.spot(goal_cell, r + clear, rng)
        regions.append(Region("goal", "cyan", "goal", square(goal_point, knobs.key_size * 0.75)))
        start = grid.spot(start_cell, r + clear, rng)

        # --- the witness: stage m goes to key m with doors >= m shut; then to the goal
        points: list[tuple[float, float]] = [start]
        keep = [True]
        crossed: list[frozenset[int]] = []
        here = start_cell
        targets = [*zip(key_cells, key_points, strict=True), (goal_cell, goal_point)]
        for m, (cell, point) in enumerate(targets):
            _, par = bfs(adj, here, doors[m:])
            via, passed = grid.route_points(path_to(par, cell), r + clear)
            for edge in passed:
                which = frozenset([doors.index(edge)]) if edge in door_set else frozenset()
                crossed += [frozenset(), which]
            points += via
            keep += [False] * len(via)
            points.append(point)
            keep.append(True)
            crossed.append(frozenset())
            here = cell
        wall_boxes = np.array([o.box for o in walls])
        door_boxes = [regions[k + m].box for m in range(k)]
        idx = shorten(points, keep, wall_boxes, r + 0.9 * clear, guards=door_boxes, crossed=crossed)
        witness = timed_polyline([points[i] for i in idx], witness_speed(self))

        # --- the task: the goal, and each door only after its key
        parts = [Seq((Visit(describe_set(regions, ["goal"], rng, NAMING)),))]
        for m in range(k):
            parts.append(
                Until(
                    describe_set(regions, [f"door{m + 1}"], rng, NAMING),
                    describe_set(regions, [f"key{m + 1}"], rng, NAMING),
                )
            )
        tree_ = choose_phrasings(parts, rng)
        return GeneratedCase(
            regions=tuple(regions),
            obstacles=tuple(walls),
            starts=(start,),
            tree=tree_,
            instruction=tree_instruction(tree_),
            formula=tree_formula(tree_),
            witness=(witness,),
            vmax=self.vmax,
            stats={"walls": len(walls), "passages": len(edges), "route_cells": len(points)},
        )
