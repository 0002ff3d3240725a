"""Floor plans, generalising HouseWorld: rooms behind doors, colours and functions shared.

Rooms are the cells of a jittered grid (:mod:`autotamp_envs.procgen.grid`);
doors are passages of their own width and place, one per edge of a random
spanning tree plus extra ones. Rooms share colours and functions, so a task
may say "one of the bathrooms" or "every blue room" as the paper's
paraphrases do, never a description that picks a different set.

Witness first: the generator picks what to avoid, then a tour of target rooms
(shortest door-to-door routes that never enter an avoided room), with stays;
the tour is timed at 0.8 vmax. Every other construct (deadlines, "within w of
the previous step", "not X before Y", "if X then later Y", either/or, "Y
between visits of X and Z") is proposed from what the timed tour does and
kept only if its formula holds on the tour with a margin, so the witness
satisfies the whole task by construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autotamp_envs.procgen.family import Family, GeneratedCase, Redraw, witness_speed
from autotamp_envs.procgen.grid import (
    GridLayout,
    adjacency,
    bfs,
    grid_neighbours,
    path_to,
    spanning_tree,
)
from autotamp_envs.procgen.task import (
    Avoid,
    Between,
    Deadline,
    Either,
    IfThen,
    Part,
    Ref,
    Seq,
    Stay,
    Step,
    Until,
    Visit,
    choose_phrasings,
    describe_set,
    part_formula,
)
from autotamp_envs.procgen.task import formula as tree_formula
from autotamp_envs.procgen.task import instruction as tree_instruction
from autotamp_envs.routes import Box, timed_route
from autotamp_envs.scenario import Region

COLORS = ("blue", "red", "green", "yellow", "pink", "purple", "orange", "cyan")
FUNCTIONS = (
    "bedroom", "bathroom", "kitchen", "office", "hallway", "lounge", "workshop", "cellar",
)  # fmt: skip
#: Robustness the tour must keep on each proposed part (m, or s-scaled where temporal).
MARGIN = 0.02
#: Time step of the tour's samples when proposed parts are checked.
SAMPLE_DT = 0.02


@dataclass(frozen=True)
class FloorKnobs:
    """The knobs of a floor-plan level (lengths in metres, times in seconds)."""

    cols: int
    rows: int
    room: float  # nominal room size
    jitter: float  # grid-line jitter, a fraction of the room size
    thickness: tuple[float, float]  # wall thickness range
    door: tuple[float, float]  # door width range
    extra_doors: float  # fraction of side-by-side rooms with a door beyond the tree's
    colors: int  # distinct colours (fewer: more rooms share one)
    functions: int  # distinct functions (fewer: more rooms share one)
    avoid: str  # "none", "room" or "group" (a colour or function shared by rooms)
    targets: int  # steps of the tour
    stays: int  # steps that are stays
    stay: tuple[float, float]  # stay duration range
    withins: int  # steps due within a window after the previous one
    deadlines: int  # absolute deadlines on steps
    slack: float  # deadline or window = the tour's time times this, rounded up to 0.5 s
    untils: int  # "not X before Y"
    ifthens: int  # "if X, then later Y"
    eithers: int  # either/or of two sequences
    betweens: int  # "after X, go through Y before Z"
    waypoints: int  # waypoint budget per plan


LEVELS = {
    1: FloorKnobs(4, 2, 2.0, 0.1, (0.1, 0.15), (0.8, 1.0), 0.3, 5, 5, "group",
                  3, 1, (2.0, 3.0), 0, 0, 2.0, 0, 0, 0, 0, 24),
    2: FloorKnobs(3, 3, 1.9, 0.15, (0.08, 0.18), (0.6, 0.9), 0.3, 4, 5, "group",
                  3, 1, (2.0, 4.0), 0, 1, 1.6, 1, 0, 0, 0, 32),
    3: FloorKnobs(4, 3, 1.7, 0.2, (0.06, 0.2), (0.5, 0.8), 0.25, 4, 5, "group",
                  4, 1, (2.0, 5.0), 1, 1, 1.3, 1, 1, 1, 0, 48),
    4: FloorKnobs(4, 4, 1.6, 0.22, (0.05, 0.22), (0.42, 0.65), 0.25, 4, 5, "group",
                  5, 2, (2.0, 5.0), 1, 2, 1.15, 1, 1, 1, 1, 64),
    5: FloorKnobs(5, 5, 1.5, 0.25, (0.05, 0.25), (0.36, 0.5), 0.2, 5, 6, "group",
                  7, 2, (2.0, 6.0), 2, 3, 1.05, 2, 2, 1, 1, 96),
}  # fmt: skip


def _round_up(x: float, step: float = 0.5) -> float:
    return math.ceil(x / step - 1e-9) * step


class FloorPlan(Family):
    """Floor plans (HouseWorld generalised)."""

    name = "FloorPlan"
    code = 102
    generalises = "floor plans generalising HouseWorld"
    constraint = "Floor Plan"
    radius = 0.15
    vmax = 1.0
    levels = LEVELS

    def workspace(self, knobs: FloorKnobs) -> Box:
        return (0.0, round(knobs.cols * knobs.room, 2), 0.0, round(knobs.rows * knobs.room, 2))

    def max_regions(self, knobs: FloorKnobs) -> int:
        return knobs.cols * knobs.rows

    def max_obstacles(self, knobs: FloorKnobs) -> int:
        return GridLayout.max_walls(knobs.cols, knobs.rows)

    def horizon(self, knobs: FloorKnobs) -> float:
        rooms = knobs.cols * knobs.rows
        walk = knobs.targets * rooms * knobs.room * 1.5 / witness_speed(self)
        return float(math.ceil((walk + knobs.stays * (knobs.stay[1] + 1)) / 10) * 10)

    def summary(self, knobs: FloorKnobs) -> str:
        return (
            f"{knobs.cols}x{knobs.rows} rooms, {knobs.targets} steps ({knobs.stays} stays), "
            f"{knobs.deadlines} deadlines at slack {knobs.slack:g}, doors "
            f"{knobs.door[0]:g}-{knobs.door[1]:g} m"
        )

    # --- layout ----------------------------------------------------------------------

    def _rooms(self, knobs: FloorKnobs, grid: GridLayout, rng: np.random.Generator
               ) -> list[Region]:  # fmt: skip
        n = grid.n
        functions = [FUNCTIONS[int(rng.integers(knobs.functions))] for _ in range(n)]
        colors = [COLORS[int(rng.integers(knobs.colors))] for _ in range(n)]
        out = []
        for c in range(n):
            f = functions[c]
            same = [k for k in range(n) if functions[k] == f]
            name = f.capitalize() + (str(same.index(c) + 1) if len(same) > 1 else "")
            out.append(Region(name, colors[c], f, grid.cell_rect(c)))
        return out

    def generate(self, knobs: FloorKnobs, rng: np.random.Generator) -> GeneratedCase:
        r = self.radius
        clear = 0.03
        cols, rows = knobs.cols, knobs.rows
        xs, ys, tv, th = GridLayout.draw(
            cols, rows, knobs.room, knobs.jitter, knobs.thickness, 2 * (r + clear) + 0.4, rng
        )
        edges = spanning_tree(cols, rows, rng)
        others = [e for e in grid_neighbours(cols, rows) if e not in edges]
        for idx in rng.permutation(len(others))[: round(knobs.extra_doors * len(others))]:
            edges.add(others[int(idx)])
        gaps = GridLayout.passages(cols, xs, ys, tv, th, edges, knobs.door, 2 * (r + clear), rng)
        grid = GridLayout(cols, rows, xs, ys, tv, th, gaps)
        rooms = self._rooms(knobs, grid, rng)
        names = [x.name for x in rooms]
        n = grid.n
        adj = adjacency(n, edges)
        start_room = int(rng.integers(n))

        # --- what to avoid: a shared colour or function (or one room) that leaves the rest
        # connected to the start
        avoided: list[int] = []
        if knobs.avoid != "none":
            groups = []
            for attr in ("color", "function"):
                for value in sorted({getattr(x, attr) for x in rooms}):
                    members = [c for c in range(n) if getattr(rooms[c], attr) == value]
                    if knobs.avoid == "room" or len(members) > 1:
                        groups.append(members)
            if knobs.avoid == "room":
                groups = [[c] for c in range(n)]
            order = rng.permutation(len(groups))
            for gi in order:
                g = groups[int(gi)]
                if start_room in g or len(g) > n // 3:
                    continue
                blocked = [e for e in edges if e[0] in g or e[1] in g]
                dist, _ = bfs(adj, start_room, blocked)
                if all(dist[c] >= 0 for c in range(n) if c not in g):
                    avoided = g
                    break
            if not avoided:
                raise Redraw
        blocked = [e for e in edges if e[0] in avoided or e[1] in avoided]
        allowed = [c for c in range(n) if c not in avoided]

        # --- the tour: targets, routes, stays, timed at 0.8 vmax
        start = grid.spot(start_room, r + clear, rng)
        targets: list[int] = []
        here = start_room
        for _ in range(knobs.targets):
            cand = [c for c in allowed if c != here and c not in targets[-2:]]
            here = cand[int(rng.integers(len(cand)))]
            targets.append(here)
        stay_steps = set(rng.permutation(knobs.targets)[: knobs.stays].tolist())
        items: list[object] = []
        here = start_room
        durations: dict[int, float] = {}
        for i, t in enumerate(targets):
            _, par = bfs(adj, here, blocked)
            via, _ = grid.route_points(path_to(par, t), r + clear)
            items += via
            items.append(grid.spot(t, r + clear, rng))
            if i in stay_steps:
                d = float(np.round(rng.uniform(*knobs.stay) * 2) / 2)
                durations[i] = d
                items.append(("wait", d + 0.3))
            here = t
        witness = timed_route(start, items, None, witness_speed(self))
        samples = _samples(witness)
        inside = {c: _inside(samples, rooms[c].box) for c in range(n)}

        # --- the parts
        ctx = _Context(rooms, names, samples, inside, rng, avoided)
        parts: list[Part] = []
        if avoided:
            parts.append(Avoid(ctx.ref_exact(avoided)))
        steps, arrivals = ctx.tour(targets, durations, knobs)
        parts.append(Seq(tuple(steps)))
        parts += ctx.deadlines(steps, arrivals, knobs)
        for _ in range(knobs.untils):
            parts += ctx.until()
        for _ in range(knobs.ifthens):
            parts += ctx.ifthen()
        for _ in range(knobs.eithers):
            parts += ctx.either(steps, allowed)
        for _ in range(knobs.betweens):
            parts += ctx.between(targets)
        parts = list(dict.fromkeys(parts))  # a part said twice is said once
        tree = choose_phrasings(parts, rng)
        walls = grid.walls()
        return GeneratedCase(
            regions=tuple(rooms),
            obstacles=tuple(walls),
            starts=(start,),
            tree=tree,
            instruction=tree_instruction(tree),
            formula=tree_formula(tree),
            witness=(witness,),
            vmax=self.vmax,
            stats={"walls": len(walls), "doors": len(edges), "parts": len(parts)},
        )


def _samples(plan: np.ndarray) -> np.ndarray:
    t = np.arange(0.0, float(plan[-1, 2]) + SAMPLE_DT / 2, SAMPLE_DT)
    return np.column_stack([np.interp(t, plan[:, 2], plan[:, 0]),
                            np.interp(t, plan[:, 2], plan[:, 1]), t])  # fmt: skip


def _inside(samples: np.ndarray, box: Box) -> np.ndarray:
    x, y = samples[:, 0], samples[:, 1]
    return (x > box[0]) & (x < box[1]) & (y > box[2]) & (y < box[3])


class _Context:
    """What the proposals need: the rooms, the tour's samples and who is where when."""

    def __init__(self, rooms, names, samples, inside, rng, avoided) -> None:
        self.rooms, self.names, self.samples = rooms, names, samples
        self.inside, self.rng, self.avoided = inside, rng, set(avoided)
        self.t = samples[:, 2]
        self.boxes = {x.name: list(x.box) for x in rooms}

    def holds(self, part: Part) -> bool:
        from planners.stl import parse, robustness

        f = parse(part_formula(part), self.boxes)
        return float(robustness(f, [self.samples], self.boxes)) >= MARGIN

    def ref_exact(self, cells: list[int]) -> Ref:
        return describe_set(self.rooms, [self.names[c] for c in cells], self.rng)

    def ref_for(self, cell: int) -> Ref:
        """A description of a set holding ``cell``: its name, or a colour or function group
        with no avoided room in it."""
        room = self.rooms[cell]
        options = [[cell]]
        for attr in ("color", "function"):
            g = [c for c, x in enumerate(self.rooms) if getattr(x, attr) == getattr(room, attr)]
            if len(g) > 1 and not self.avoided & set(g):
                options.append(g)
        pick = options[int(self.rng.integers(len(options)))]
        return self.ref_exact(pick)

    def first_entry(self, cells: list[int], after: float = 0.0) -> float:
        mask = np.zeros(len(self.t), dtype=bool)
        for c in cells:
            mask |= self.inside[c]
        mask &= self.t >= after
        hit = np.flatnonzero(mask)
        return float(self.t[hit[0]]) if len(hit) else math.inf

    def cells(self, ref: Ref) -> list[int]:
        return [self.names.index(n) for n in ref.regions]

    def tour(self, targets: list[int], durations: dict[int, float], knobs: FloorKnobs
             ) -> tuple[list[Step], list[float]]:  # fmt: skip
        steps: list[Step] = []
        arrivals: list[float] = []
        before = 0.0
        within_steps = set(
            (1 + self.rng.permutation(max(0, len(targets) - 1))[: knobs.withins]).tolist()
        )
        for i, t in enumerate(targets):
            ref = self.ref_for(t) if i not in durations else self.ref_exact([t])
            arrive = self.first_entry([t], before)
            within = None
            if i in within_steps:
                within = _round_up((arrive - arrivals[-1]) * knobs.slack + 0.5)
            step: Step = Stay(ref, durations[i], within) if i in durations else Visit(ref, within)
            steps.append(step)
            arrivals.append(arrive)
            before = arrive
        if not self.holds(Seq(tuple(steps))):
            raise Redraw  # a shared description reached early with a window: draw again
        return steps, arrivals

    def deadlines(self, steps: list[Step], arrivals: list[float], knobs: FloorKnobs
                  ) -> list[Part]:  # fmt: skip
        out: list[Part] = []
        order = self.rng.permutation(len(steps))[: knobs.deadlines]
        for i in sorted(order.tolist()):
            ref = steps[i].ref
            first = self.first_entry(self.cells(ref))
            part = Deadline(ref, _round_up(first * knobs.slack + 0.5))
            if self.holds(part):
                out.append(part)
        return out

    def _allowed_cells(self) -> list[int]:
        return [c for c in range(len(self.rooms)) if c not in self.avoided]

    def until(self) -> list[Part]:
        cells = self._allowed_cells()
        for _ in range(20):
            first = int(cells[int(self.rng.integers(len(cells)))])
            t_first = self.first_entry([first])
            later = [c for c in cells if c != first and self.first_entry([c]) > t_first + 1.0]
            if not later or t_first == math.inf:
                continue
            avoid = later[int(self.rng.integers(len(later)))]
            first_ref = self.ref_for(first)
            if self.names[avoid] in first_ref.regions:
                continue  # "not X before a set holding X" would undo itself
            part = Until(self.ref_exact([avoid]), first_ref)
            if self.holds(part):
                return [part]
        return []

    def ifthen(self) -> list[Part]:
        cells = self._allowed_cells()
        for _ in range(20):
            cond = int(cells[int(self.rng.integers(len(cells)))])
            seen = np.flatnonzero(self.inside[cond])
            if not len(seen):
                continue
            last = float(self.t[seen[-1]])
            later = [c for c in cells if c != cond and self.first_entry([c], last) < math.inf]
            if not later:
                continue
            then = later[int(self.rng.integers(len(later)))]
            part = IfThen(self.ref_for(cond), self.ref_for(then))
            if set(part.cond.regions) & set(part.then.regions):
                continue
            if self.holds(part):
                return [part]
        return []

    def either(self, steps: list[Step], allowed: list[int]) -> list[Part]:
        for _ in range(20):
            if len(steps) < 2:
                return []
            i, j = sorted(self.rng.choice(len(steps), size=2, replace=False).tolist())
            real = Seq((Visit(steps[i].ref), Visit(steps[j].ref)))
            decoy_cells = self.rng.choice(allowed, size=2, replace=False).tolist()
            decoy = Seq(tuple(Visit(self.ref_exact([int(c)])) for c in decoy_cells))
            if real == decoy:
                continue
            left, right = (real, decoy) if self.rng.integers(2) else (decoy, real)
            part = Either(left, right)
            if self.holds(part):
                return [part]
        return []

    def between(self, targets: list[int]) -> list[Part]:
        cells = self._allowed_cells()
        for _ in range(20):
            i, j = sorted(self.rng.choice(len(targets), size=2, replace=False).tolist())
            a, b = targets[i], targets[j]
            if a == b:
                continue
            seen = np.flatnonzero(self.inside[a])
            last = float(self.t[seen[-1]])
            t_b = self.first_entry([b], last)
            xs = [c for c in cells if c not in (a, b) and self.first_entry([c], last) < t_b]
            if not xs:
                continue
            x = xs[int(self.rng.integers(len(xs)))]
            part = Between(self.ref_exact([a]), self.ref_exact([x]), self.ref_exact([b]))
            if self.holds(part):
                return [part]
        return []
