"""Gaps and formations, generalising Wall: robots cross walls through gaps to assigned goals.

Walls run across the workspace, each broken by gaps of their own width and
place (down to the robot's diameter plus a small margin); robots start in a
formation on one side and must all be inside their own goals at one moment
(for a while together, from level 3). From level 2 some robots start on the
far side, so the teams swap through the same gaps; pillars (obstacles) and
hazards (regions never to enter) clutter the floor off any grid; from level 3
named robots must pass through a named gap; at level 5 the middle wall has a
single gap that every robot must share.

Witness first: each robot's route is the shortest path of a visibility graph
(corners of the inflated obstacles, the gaps' centres) that keeps clear of
walls, pillars and hazards, and of the goals of the robots planned before it
and the starts of those planned after it (where they park and wait). Robots
leave one after another, each at the earliest time it stays clear of those
before it (:mod:`autotamp_envs.procgen.schedule`); the last one to arrive
holds for the joint stay.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotamp_envs.procgen.family import Family, GeneratedCase, Redraw, witness_speed
from autotamp_envs.procgen.schedule import SEPARATION, earliest, join
from autotamp_envs.procgen.task import (
    Assigned,
    Avoid,
    Joint,
    Part,
    Seq,
    Visit,
    choose_phrasings,
    describe_set,
)
from autotamp_envs.procgen.task import formula as tree_formula
from autotamp_envs.procgen.task import instruction as tree_instruction
from autotamp_envs.routes import Box, Point, timed_polyline
from autotamp_envs.scenario import Obstacle, Region

#: How the regions are described (by name; hazards also as a set).
NAMING = ("name", "function")
GAP_NAMES = "ABCDEFGHIJKLMNOP"
#: Side of a goal's square (m).
GOAL = 0.5


@dataclass(frozen=True)
class GapKnobs:
    """The knobs of a gaps-and-formations level (lengths in metres, times in seconds)."""

    robots: int  # 2..8
    width: float
    height: float
    walls: int  # walls across the workspace
    gaps: tuple[int, int]  # gaps per wall (range); a single one in the middle wall if 0
    gap: tuple[float, float]  # gap width range
    gap_margin: float  # narrowest gap = robot diameter + this
    thickness: tuple[float, float]  # wall thickness range
    swap: float  # fraction of the robots that start on the far side
    spacing: float  # least distance between the points of a formation
    pillars: int  # box obstacles off the grid
    hazards: int  # regions never to enter
    hold: tuple[float, float] | None  # joint stay duration range (None: arrival only)
    gated: int  # robots that must pass a named gap
    single_middle: bool  # the middle wall has one gap only
    waypoints: int  # waypoint budget per plan


LEVELS = {
    1: GapKnobs(4, 6.0, 4.0, 1, (1, 1), (1.0, 1.0), 0.3, (0.2, 0.2), 0.0, 0.9, 0, 0,
                None, 0, False, 12),
    2: GapKnobs(4, 7.0, 4.5, 1, (2, 2), (0.6, 0.9), 0.2, (0.1, 0.3), 0.25, 0.85, 2, 1,
                None, 0, False, 12),
    3: GapKnobs(5, 8.0, 5.0, 2, (1, 2), (0.45, 0.7), 0.12, (0.08, 0.3), 0.4, 0.8, 4, 2,
                (2.0, 4.0), 1, False, 16),
    4: GapKnobs(6, 9.0, 5.5, 2, (1, 2), (0.4, 0.55), 0.08, (0.06, 0.3), 0.5, 0.8, 6, 3,
                (2.0, 5.0), 2, False, 20),
    5: GapKnobs(8, 11.0, 6.5, 3, (1, 2), (0.36, 0.48), 0.06, (0.05, 0.3), 0.5, 0.8, 8, 4,
                (3.0, 6.0), 3, True, 24),
}  # fmt: skip


def _point_box(p: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance from each point ``p[q]`` to box ``boxes[q]`` (0 inside), pairwise."""
    dx = np.maximum(np.maximum(boxes[:, 0] - p[:, 0], 0.0), p[:, 0] - boxes[:, 1])
    dy = np.maximum(np.maximum(boxes[:, 2] - p[:, 1], 0.0), p[:, 1] - boxes[:, 3])
    return np.hypot(dx, dy)


def segments_boxes(a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance from each segment ``a[q]-b[q]`` to box ``boxes[q]``, 0 where they meet:
    many pairs at once (numpy), for the visibility graph."""
    out = np.minimum(_point_box(a, boxes), _point_box(b, boxes))
    d = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    for cx, cy in ((0, 2), (0, 3), (1, 2), (1, 3)):
        ux, uy = boxes[:, cx] - a[:, 0], boxes[:, cy] - a[:, 1]
        s = np.clip((ux * d[:, 0] + uy * d[:, 1]) / length2, 0.0, 1.0)
        out = np.minimum(out, np.hypot(ux - s * d[:, 0], uy - s * d[:, 1]))
    t0 = np.zeros(len(out))  # slab test: does the segment meet the box?
    t1 = np.ones(len(out))
    for axis, (lo, hi) in enumerate(((0, 1), (2, 3))):
        da, pa = d[:, axis], a[:, axis]
        flat = np.abs(da) < 1e-12
        safe = np.where(flat, 1.0, da)
        u, v = (boxes[:, lo] - pa) / safe, (boxes[:, hi] - pa) / safe
        inside = (boxes[:, lo] <= pa) & (pa <= boxes[:, hi])
        t0 = np.where(flat, np.where(inside, t0, 2.0), np.maximum(t0, np.minimum(u, v)))
        t1 = np.where(flat, t1, np.minimum(t1, np.maximum(u, v)))
    return np.where(t0 <= t1, 0.0, out)


def lines_clear(a: np.ndarray, b: np.ndarray, boxes: np.ndarray, clearance: float) -> np.ndarray:
    """Whether each segment ``a[i]-b[i]`` keeps ``clearance`` from every box, ``(m,)``;
    only the boxes near a segment's bounding box are measured."""
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    ok = np.ones(len(a), dtype=bool)
    if not len(a) or not len(boxes):
        return ok
    lo, hi = np.minimum(a, b) - clearance, np.maximum(a, b) + clearance
    near = (
        (boxes[None, :, 0] <= hi[:, None, 0]) & (boxes[None, :, 1] >= lo[:, None, 0])
        & (boxes[None, :, 2] <= hi[:, None, 1]) & (boxes[None, :, 3] >= lo[:, None, 1])
    )  # fmt: skip
    i, k = np.nonzero(near)
    bad = segments_boxes(a[i], b[i], boxes[k]) < clearance
    ok[i[bad]] = False
    return ok


def _box(x0: float, x1: float, y0: float, y1: float) -> Box:
    return (round(x0, 3), round(x1, 3), round(y0, 3), round(y1, 3))


def _square(p: Point, half: float) -> Box:
    return _box(p[0] - half, p[0] + half, p[1] - half, p[1] + half)


class _Graph:
    """A visibility graph among boxes: nodes at the inflated corners and extra points,
    edges where the straight line keeps ``clearance`` from every box."""

    def __init__(self, boxes: np.ndarray, clearance: float, workspace: Box,
                 extra: Sequence[Point]) -> None:  # fmt: skip
        self.boxes = boxes
        self.clearance = clearance
        self.workspace = workspace
        d = clearance + 0.02
        corners = [
            (x, y)
            for x0, x1, y0, y1 in boxes
            for x, y in ((x0 - d, y0 - d), (x0 - d, y1 + d), (x1 + d, y0 - d), (x1 + d, y1 + d))
        ]
        self.nodes = self._free([*corners, *extra], boxes)
        n = len(self.nodes)
        self.cost = np.full((n, n), np.inf)
        i, j = np.triu_indices(n, 1)
        self._link(self.cost, self.nodes, i, j, boxes)

    def _free(self, points: Sequence[Point], boxes: np.ndarray) -> list[Point]:
        """The points inside the workspace that keep the clearance from ``boxes``."""
        if not points:
            return []
        p = np.asarray(points, dtype=float)
        x0, x1, y0, y1 = self.workspace
        c = self.clearance
        ok = (p[:, 0] >= x0 + c) & (p[:, 0] <= x1 - c) & (p[:, 1] >= y0 + c) & (p[:, 1] <= y1 - c)
        if len(boxes):
            ok &= lines_clear(p, p, boxes, c)
        return [points[k] for k in np.flatnonzero(ok)]

    def _clear(self, a: np.ndarray, b: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        return lines_clear(a, b, boxes, self.clearance)

    def _link(self, cost: np.ndarray, nodes: Sequence[Point], i: np.ndarray, j: np.ndarray,
              boxes: np.ndarray) -> None:  # fmt: skip
        """Set the costs of the pairs ``(i[k], j[k])`` whose lines are clear of ``boxes``."""
        p = np.asarray(nodes, dtype=float)
        ok = self._clear(p[i], p[j], boxes)
        i, j = i[ok], j[ok]
        cost[i, j] = cost[j, i] = np.hypot(*(p[i] - p[j]).T)

    def path(self, a: Point, b: Point, parked: np.ndarray, via: Sequence[Point] = ()
             ) -> list[Point]:  # fmt: skip
        """Shortest clear path a -> (via...) -> b that also keeps off the ``parked`` boxes."""
        out = [a]
        for goal in [*via, b]:
            out += self._leg(out[-1], goal, parked)[1:]
        return out

    def _leg(self, a: Point, b: Point, parked: np.ndarray) -> list[Point]:
        d = self.clearance + 0.02
        own = [
            (x, y)
            for x0, x1, y0, y1 in parked
            for x, y in ((x0 - d, y0 - d), (x0 - d, y1 + d), (x1 + d, y0 - d), (x1 + d, y1 + d))
        ]
        both = np.vstack([self.boxes, parked]) if len(parked) else self.boxes
        nodes = [*self.nodes, *self._free(own, both), a, b]
        n0, n = len(self.nodes), len(nodes)
        cost = np.full((n, n), np.inf)
        cost[:n0, :n0] = self.cost
        p = np.asarray(nodes, dtype=float)
        if len(parked):  # drop the graph's edges that the parked robots block
            i, j = np.nonzero(np.isfinite(np.triu(self.cost)))
            blocked = ~self._clear(p[i], p[j], parked)
            cost[i[blocked], j[blocked]] = cost[j[blocked], i[blocked]] = np.inf
        i, j = np.triu_indices(n, 1)
        new = j >= n0
        self._link(cost, nodes, i[new], j[new], both)
        src, dst = n - 2, n - 1
        dist = np.full(n, np.inf)
        prev = np.full(n, -1)
        dist[src] = 0.0
        heap = [(0.0, src)]
        while heap:
            du, u = heapq.heappop(heap)
            if u == dst:
                break
            if du > dist[u]:
                continue
            for v in np.flatnonzero(np.isfinite(cost[u])):
                nd = du + cost[u, v]
                if nd < dist[v] - 1e-12:
                    dist[v] = nd
                    prev[v] = u
                    heapq.heappush(heap, (nd, int(v)))
        if not np.isfinite(dist[dst]):
            raise Redraw
        out = [dst]
        while out[-1] != src:
            out.append(int(prev[out[-1]]))
        return [nodes[i] for i in reversed(out)]


class Gaps(Family):
    """Gaps and formations (Wall generalised)."""

    name = "Gaps"
    code = 104
    generalises = "gaps and formations generalising Wall"
    constraint = "Gaps and Formations"
    radius = 0.15
    vmax = 1.0
    levels = LEVELS

    def workspace(self, knobs: GapKnobs) -> Box:
        return (0.0, knobs.width, 0.0, knobs.height)

    def max_regions(self, knobs: GapKnobs) -> int:
        return knobs.robots + knobs.hazards + knobs.walls * knobs.gaps[1]

    def max_obstacles(self, knobs: GapKnobs) -> int:
        return knobs.walls * (knobs.gaps[1] + 1) + knobs.pillars

    def horizon(self, knobs: GapKnobs) -> float:
        # every robot after the one before, each on a detour of twice the workspace
        trip = 2 * (knobs.width + knobs.height)
        hold = knobs.hold[1] + 1 if knobs.hold else 0.0
        return float(math.ceil((knobs.robots * trip / witness_speed(self) + hold) / 10) * 10)

    def summary(self, knobs: GapKnobs) -> str:
        hold = f", joint stay {knobs.hold[0]:g}-{knobs.hold[1]:g} s" if knobs.hold else ""
        return (
            f"{knobs.robots} robots, {knobs.walls} wall(s) with {knobs.gaps[0]}-{knobs.gaps[1]} "
            f"gaps of {knobs.gap[0]:g}-{knobs.gap[1]:g} m, {knobs.swap:g} swap, "
            f"{knobs.pillars} pillars, {knobs.hazards} hazards{hold}, {knobs.gated} gated"
        )

    def generate(self, knobs: GapKnobs, rng: np.random.Generator) -> GeneratedCase:
        if not 2 <= knobs.robots <= 8:
            raise ValueError(f"robots must be 2..8, got {knobs.robots}")
        if knobs.walls * knobs.gaps[1] > len(GAP_NAMES) or knobs.walls < 1:
            raise ValueError(
                f"walls x gaps must be 1..{len(GAP_NAMES)}, got {knobs.walls} x {knobs.gaps[1]}"
            )
        r = self.radius
        clear = min(0.05, knobs.gap_margin / 2 * 0.9)
        W, H = knobs.width, knobs.height
        n = knobs.robots

        # --- walls with gaps
        walls: list[Obstacle] = []
        gap_regions: list[Region] = []
        gap_points: list[list[Point]] = []
        band = W / (knobs.walls + 2)  # the two outer bands hold the formations
        xs = []
        for w in range(knobs.walls):
            x = round(band * (w + 1.5) + rng.uniform(-0.2, 0.2) * band, 2)
            t = round(float(rng.uniform(*knobs.thickness)), 2)
            middle = knobs.single_middle and w == knobs.walls // 2
            count = 1 if middle else int(rng.integers(knobs.gaps[0], knobs.gaps[1] + 1))
            widths = np.round(rng.uniform(*knobs.gap, size=count), 2)
            widths = np.maximum(widths, 2 * r + knobs.gap_margin)
            pieces = H - widths.sum()
            if pieces < 0.4 * (count + 1):
                raise Redraw
            share = rng.uniform(0.4, 1.0, size=count + 1)
            solid = pieces * share / share.sum()
            y = 0.0
            here = []
            for k in range(count + 1):
                walls.append(
                    Obstacle(f"wall{w + 1}_{k + 1}", _box(x - t / 2, x + t / 2, y, y + solid[k]))
                )
                y += solid[k]
                if k == count:
                    break
                y0, y1 = round(y, 3), round(y + widths[k], 3)
                name = f"gap{GAP_NAMES[len(gap_regions)]}"
                gap_regions.append(Region(name, "white", "gap", _box(x - t / 2, x + t / 2, y0, y1)))
                here.append((x, round((y0 + y1) / 2, 3)))
                y += widths[k]
            gap_points.append(here)
            xs.append((x, t))

        # --- formations: starts and goals in the outer bands
        left = (0.45, xs[0][0] - xs[0][1] / 2 - 0.5)
        right = (xs[-1][0] + xs[-1][1] / 2 + 0.5, W - 0.45)
        far = round(knobs.swap * n)
        sides = np.array([1] * far + [0] * (n - far))[rng.permutation(n)]  # 1: starts right

        def lattice(zone: tuple[float, float], count: int) -> list[Point]:
            s = knobs.spacing
            cols = int((zone[1] - zone[0]) // s) + 1
            rows = int((H - 0.9) // s) + 1
            if cols * rows < count:
                raise Redraw
            x0 = zone[0] + ((zone[1] - zone[0]) - (cols - 1) * s) / 2
            y0 = 0.45 + ((H - 0.9) - (rows - 1) * s) / 2
            jitter = (s - 2 * r - SEPARATION - 0.25) / 2
            cells = rng.permutation(cols * rows)[:count]
            return [
                (round(x0 + (c % cols) * s + rng.uniform(-jitter, jitter), 2),
                 round(y0 + (c // cols) * s + rng.uniform(-jitter, jitter), 2))
                for c in cells
            ]  # fmt: skip

        on_left = lattice(left, n)  # starts of the left team, goals of the right team
        on_right = lattice(right, n)
        starts: list[Point] = [(0.0, 0.0)] * n
        goals: list[Point] = [(0.0, 0.0)] * n
        li = ri = 0
        for i in range(n):
            if sides[i]:
                starts[i], goals[i] = on_right[ri], on_left[li]
            else:
                starts[i], goals[i] = on_left[li], on_right[ri]
            li, ri = li + 1, ri + 1
        keep = [*starts, *goals]

        # --- clutter: pillars and hazards between the walls and round the formations
        def place(count: int, size: tuple[float, float], avoid: list[Box]) -> list[Box]:
            """Up to ``count`` boxes, each leaving a robot's passage round it."""
            out: list[Box] = []
            for _ in range(count * 80):
                if len(out) == count:
                    break
                w_, h_ = rng.uniform(*size, size=2)
                cx, cy = rng.uniform(0.5, W - 0.5), rng.uniform(0.5, H - 0.5)
                box = _box(cx - w_ / 2, cx + w_ / 2, cy - h_ / 2, cy + h_ / 2)
                near = [b for b in [*avoid, *out] if _overlap(b, box, 2 * r + 0.15)]
                if near or any(_point_near(p, box, 2 * r + 0.1) for p in keep):
                    continue
                out.append(box)
            return out

        wall_boxes = [o.box for o in walls]
        gap_boxes = [_box(g.box[0] - 0.6, g.box[1] + 0.6, g.box[2], g.box[3]) for g in gap_regions]
        pillars = place(knobs.pillars, (0.2, 0.6), [*wall_boxes, *gap_boxes])
        hazards = place(knobs.hazards, (0.3, 0.8), [*wall_boxes, *gap_boxes, *pillars])
        walls += [Obstacle(f"pillar{k + 1}", b) for k, b in enumerate(pillars)]
        goal_regions = [Region(f"goal{i + 1}", "blue", "goal", _square(goals[i], GOAL / 2))
                        for i in range(n)]  # fmt: skip
        hazard_regions = [Region(f"hazard{k + 1}", "red", "hazard", b)
                          for k, b in enumerate(hazards)]  # fmt: skip
        regions = [*goal_regions, *hazard_regions, *gap_regions]

        # --- routes: a visibility graph, robots parked where others must not pass
        solid = np.array([o.box for o in walls] + [list(b) for b in hazards], dtype=float)
        all_gaps = [p for ps in gap_points for p in ps]
        graph = _Graph(solid, r + clear, self.workspace(knobs), all_gaps)
        gated = sorted(rng.permutation(n)[: knobs.gated].tolist())
        via: dict[int, int] = {}
        for i in gated:
            via[i] = int(rng.integers(len(all_gaps)))
        order = rng.permutation(n).tolist()
        speed = witness_speed(self)
        park = r + SEPARATION / 2 + 0.05
        plans: dict[int, np.ndarray] = {}
        for rank, i in enumerate(order):
            parked = [goals[j] for j in order[:rank]] + [starts[j] for j in order[rank + 1 :]]
            boxes = np.array([_square(p, park) for p in parked], dtype=float).reshape(-1, 4)
            through = [all_gaps[via[i]]] if i in via else []
            points = graph.path(starts[i], goals[i], boxes, through)
            base = timed_polyline(points, speed)

            def build(t: float, base: np.ndarray = base) -> np.ndarray:
                return base + np.array([0.0, 0.0, t])

            plans[i] = join(None, earliest(build, list(plans.values()), 0.0, r))
        witness = [plans[i] for i in range(n)]

        # --- the task
        assign = tuple((i, describe_set(regions, [f"goal{i + 1}"], rng, NAMING)) for i in range(n))
        hold = None
        if knobs.hold:
            hold = float(np.round(rng.uniform(*knobs.hold) * 2) / 2)
            last = max(range(n), key=lambda i: float(witness[i][-1, 2]))
            end = witness[last][-1]
            witness[last] = np.vstack([witness[last], [end[0], end[1], end[2] + hold + 0.5]])
        parts: list[Part] = [Joint(assign, hold)]
        if hazards:
            names = [h.name for h in hazard_regions]
            parts.append(Avoid(describe_set(regions, names, rng, NAMING)))
        for i in gated:
            gap = describe_set(regions, [gap_regions[via[i]].name], rng, NAMING)
            parts.append(Assigned(i, Seq((Visit(gap), Visit(assign[i][1])))))
        tree = choose_phrasings(parts, rng)
        return GeneratedCase(
            regions=tuple(regions),
            obstacles=tuple(walls),
            starts=tuple(starts),
            tree=tree,
            instruction=tree_instruction(tree),
            formula=tree_formula(tree),
            witness=tuple(witness),
            vmax=self.vmax,
            stats={"walls": len(walls), "gaps": len(all_gaps), "swapping": far},
        )


def _overlap(a: Box, b: Box, pad: float) -> bool:
    return not (a[1] + pad < b[0] or b[1] + pad < a[0] or a[3] + pad < b[2] or b[3] + pad < a[2])


def _point_near(p: Point, box: Box, d: float) -> bool:
    return box[0] - d < p[0] < box[1] + d and box[2] - d < p[1] < box[3] + d
