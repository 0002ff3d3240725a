"""Multi-robot depots, generalising Overcooked and Rover: robots fetch pickups to drop-offs.

The depot is a comb: along the bottom, bays behind divider walls (each robot's
charging pad, and the drop-off stations); across the middle, one corridor;
above it, dead-end aisles between shelves, a pickup at the end of each. Every
width is drawn on its own (aisles, shelves, bays, dividers, aisle depths), so
nothing lies on a grid. Up to level 2 the corridor has two lanes (one per
direction); from level 3 it is one lane wide, so robots meeting in it must
yield, and aisles narrow down to the robot's diameter plus a small margin.

The task: every pickup visited by some robot; each robot that visits a pickup
brings it to the drop-off of its colour (within a window after leaving it,
from level 2); from level 3 every robot back on a charging pad within a time
after leaving one, and some pickups assigned to a named robot.

Witness first: the pickups are dealt to the robots; each job is a round trip
from the robot's own pad (pad, aisle, pickup, drop-off, pad) along the lanes;
jobs are planned robot after robot, each starting at the earliest time it
stays clear of every robot planned before (:mod:`autotamp_envs.procgen.schedule`):
robots wait only on their own pads, where no other robot goes. The windows
follow from the witness's own times, stretched by the level's slack.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autotamp_envs.procgen.family import Family, GeneratedCase, Redraw, witness_speed
from autotamp_envs.procgen.schedule import earliest, join
from autotamp_envs.procgen.task import (
    Assigned,
    Part,
    Recharge,
    Ref,
    Respond,
    Seq,
    Some,
    Visit,
    choose_phrasings,
    describe_set,
)
from autotamp_envs.procgen.task import formula as tree_formula
from autotamp_envs.procgen.task import instruction as tree_instruction
from autotamp_envs.routes import Box, Point, timed_polyline
from autotamp_envs.scenario import Obstacle, Region

DROP_COLORS = ("red", "blue", "yellow", "purple", "orange", "cyan")
#: How depot regions are described (they are not rooms: no colour alone).
NAMING = ("name", "function", "color function")
#: Depth of the bays along the bottom (m) and the height of a robot's spot in its bay.
BAY_DEPTH = 1.2
BAY_SPOT = 0.5
#: Side of a pad's or drop-off's square, and the clearance the witness keeps from walls.
PAD = 0.36
CLEAR = 0.04


@dataclass(frozen=True)
class DepotKnobs:
    """The knobs of a depot level (lengths in metres, times in seconds)."""

    robots: int  # 2..8
    pickups: int  # one per aisle
    dropoffs: int  # drop-off stations, one colour each
    width: float  # the depot's width
    aisle: tuple[float, float]  # aisle width range (down to the robot's diameter + margin)
    depth: tuple[float, float]  # aisle depth range
    corridor: float  # corridor width: two lanes at 1.0 m or more, else one
    bay: tuple[float, float]  # bay width range
    deadline_slack: float  # window after a pickup = witness time x this (0: no window)
    charge_slack: float  # recharge time = longest witness round trip x this (0: none)
    assigned: int  # pickups a named robot must fetch itself
    waypoints: int  # waypoint budget per plan


LEVELS = {
    1: DepotKnobs(2, 3, 1, 5.0, (0.8, 1.0), (1.2, 1.8), 1.6, (0.6, 0.8), 0.0, 0.0, 0, 24),
    2: DepotKnobs(3, 4, 2, 6.0, (0.6, 0.9), (1.2, 2.2), 1.3, (0.55, 0.75), 1.5, 0.0, 0, 32),
    3: DepotKnobs(4, 6, 2, 7.0, (0.45, 0.7), (1.2, 2.6), 0.8, (0.5, 0.7), 1.3, 1.3, 1, 32),
    4: DepotKnobs(6, 9, 3, 8.5, (0.4, 0.6), (1.2, 3.0), 0.65, (0.46, 0.6), 1.2, 1.2, 2, 40),
    5: DepotKnobs(8, 12, 4, 10.0, (0.36, 0.5), (1.2, 3.4), 0.5, (0.44, 0.55), 1.1, 1.1, 3, 48),
}


def _round_up(x: float, step: float = 0.5) -> float:
    return math.ceil(x / step - 1e-9) * step


def _spread(total: float, n: int, least: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` widths of at least ``least`` summing to ``total``, in random shares."""
    spare = total - n * least
    if spare < 0:
        raise Redraw
    share = rng.uniform(0.3, 1.0, size=n)
    return least + spare * share / share.sum()


def _time_at(plan: np.ndarray, point: Point) -> float:
    """When a plan first reaches ``point`` (one of its waypoints)."""
    hit = np.flatnonzero(np.hypot(plan[:, 0] - point[0], plan[:, 1] - point[1]) < 1e-9)
    return float(plan[hit[0], 2])


def _box(x0: float, x1: float, y0: float, y1: float) -> Box:
    return (round(x0, 3), round(x1, 3), round(y0, 3), round(y1, 3))


class Depot(Family):
    """Multi-robot depots (Overcooked and Rover generalised)."""

    name = "Depot"
    code = 103
    generalises = "multi-robot depots generalising Overcooked and Rover"
    constraint = "Multi-Robot Depot"
    radius = 0.15
    vmax = 1.0
    levels = LEVELS

    def _height(self, knobs: DepotKnobs) -> float:
        return round(BAY_DEPTH + knobs.corridor + knobs.depth[1] + 0.1, 2)

    def workspace(self, knobs: DepotKnobs) -> Box:
        return (0.0, knobs.width, 0.0, self._height(knobs))

    def max_regions(self, knobs: DepotKnobs) -> int:
        return knobs.pickups + knobs.dropoffs + knobs.robots

    def max_obstacles(self, knobs: DepotKnobs) -> int:
        # shelves (pickups + 1), aisle ends (pickups), dividers (bays + 1)
        return 2 * knobs.pickups + 1 + knobs.robots + knobs.dropoffs + 1

    def horizon(self, knobs: DepotKnobs) -> float:
        # every job one after another: a round trip across the depot and up an aisle
        trip = 3 * knobs.width + 2 * self._height(knobs)
        return float(math.ceil(knobs.pickups * trip / witness_speed(self) / 10) * 10)

    def summary(self, knobs: DepotKnobs) -> str:
        lanes = "two lanes" if knobs.corridor >= 1.0 else "one lane"
        timing = (
            f"windows at slack {knobs.deadline_slack:g}" if knobs.deadline_slack else "no windows"
        )
        charge = f", recharge at slack {knobs.charge_slack:g}" if knobs.charge_slack else ""
        return (
            f"{knobs.robots} robots, {knobs.pickups} pickups, {knobs.dropoffs} drop-offs, "
            f"corridor {knobs.corridor:g} m ({lanes}), aisles {knobs.aisle[0]:g}-"
            f"{knobs.aisle[1]:g} m, {timing}{charge}, {knobs.assigned} assigned"
        )

    def generate(self, knobs: DepotKnobs, rng: np.random.Generator) -> GeneratedCase:
        if not 2 <= knobs.robots <= 8:
            raise ValueError(f"robots must be 2..8, got {knobs.robots}")
        if not 1 <= knobs.dropoffs <= len(DROP_COLORS):
            raise ValueError(f"dropoffs must be 1..{len(DROP_COLORS)}, got {knobs.dropoffs}")
        r, width, height = self.radius, knobs.width, self._height(knobs)
        y_corr = BAY_DEPTH
        y_top = BAY_DEPTH + knobs.corridor
        speed = witness_speed(self)

        # --- the top: shelves and aisles, an aisle end and a pickup at the end of each
        p = knobs.pickups
        aisles = rng.uniform(*knobs.aisle, size=p)
        shelves = _spread(width - aisles.sum(), p + 1, 0.15, rng)
        walls: list[Obstacle] = []
        regions: list[Region] = []
        pick_points: list[Point] = []
        colors = [DROP_COLORS[i] for i in range(knobs.dropoffs)]
        deal = [colors[i % len(colors)] for i in range(p)]  # every drop-off gets a pickup
        deal = [deal[int(i)] for i in rng.permutation(p)]
        x = 0.0
        for k in range(p + 1):
            walls.append(Obstacle(f"shelf{k + 1}", _box(x, x + shelves[k], y_top, height)))
            x += shelves[k]
            if k == p:
                break
            x0, x1 = x, x + aisles[k]
            end = y_top + rng.uniform(*knobs.depth)
            walls.append(Obstacle(f"aisle_end{k + 1}", _box(x0, x1, end, height)))
            cx = round((x0 + x1) / 2, 2)
            half = min((x1 - x0) / 2 - 0.01, 0.3)
            py = round(end - r - CLEAR - 0.06, 2)
            regions.append(
                Region(f"pickup{k + 1}", deal[k], "pickup", _box(cx - half, cx + half,
                                                                  py - 0.3, end - 0.01))
            )  # fmt: skip
            pick_points.append((cx, py))
            x = x1

        # --- the bottom: bays behind dividers, robots' pads and drop-offs mixed
        n_bays = knobs.robots + knobs.dropoffs
        bays = rng.uniform(*knobs.bay, size=n_bays)
        dividers = _spread(width - bays.sum(), n_bays + 1, 0.05, rng)
        kinds = ["pad"] * knobs.robots + ["drop"] * knobs.dropoffs
        kinds = [kinds[int(i)] for i in rng.permutation(n_bays)]
        pads: list[Point] = []
        drops: dict[str, Point] = {}
        x = 0.0
        for k in range(n_bays + 1):
            walls.append(Obstacle(f"divider{k + 1}", _box(x, x + dividers[k], 0.0, y_corr)))
            x += dividers[k]
            if k == n_bays:
                break
            cx = round(x + bays[k] / 2, 2)
            half = min(bays[k] / 2 - 0.02, PAD / 2)
            box = _box(cx - half, cx + half, BAY_SPOT - half, BAY_SPOT + half)
            if kinds[k] == "pad":
                pads.append((cx, BAY_SPOT))
                regions.append(Region(f"pad{len(pads)}", "green", "charging pad", box))
            else:
                color = colors[len(drops)]
                drops[color] = (cx, BAY_SPOT)
                regions.append(Region(f"drop{len(drops)}", color, "drop-off", box))
            x += bays[k]

        # --- lanes: two (rightward low, leftward high) in a wide corridor, else one
        mid = (y_corr + y_top) / 2
        two = knobs.corridor >= 1.0
        off = r + CLEAR + 0.06 if two else 0.0
        if knobs.corridor / 2 - off < r + CLEAR:
            raise ValueError(f"corridor {knobs.corridor} m is too narrow for the robots")

        def lane(x_from: float, x_to: float) -> float:
            return round(mid - off if x_to >= x_from else mid + off, 3)

        def route(a: Point, b: Point) -> list[Point]:
            y = lane(a[0], b[0])
            return [a, (a[0], y), (b[0], y), b]

        # --- the jobs: pickups dealt to robots, each a round trip from the robot's pad
        order = rng.permutation(p)
        jobs: list[list[int]] = [[] for _ in range(knobs.robots)]
        first = int(rng.integers(knobs.robots))
        for n, k in enumerate(order):
            jobs[(first + n) % knobs.robots].append(int(k))
        plans: list[np.ndarray] = []
        times: dict[int, tuple[float, float]] = {}  # pickup -> (at pickup, at drop-off)
        trips: list[float] = []
        for i in range(knobs.robots):
            plan: np.ndarray | None = None
            ready = 0.0
            for k in jobs[i]:
                drop = drops[deal[k]]
                legs = route(pads[i], pick_points[k])
                legs += route(pick_points[k], drop)[1:] + route(drop, pads[i])[1:]
                base = timed_polyline(legs, speed)

                def build(t: float, base: np.ndarray = base) -> np.ndarray:
                    return base + np.array([0.0, 0.0, t])

                segment = earliest(build, plans, ready, r)
                times[k] = (_time_at(segment, pick_points[k]), _time_at(segment, drop))
                trips.append(float(base[-1, 2]))
                plan = join(plan, segment)
                ready = float(plan[-1, 2])
            if plan is None:
                plan = np.array([[*pads[i], 0.0]])
            plans.append(plan)

        # --- the task, from what the witness does
        def ref(names: list[str]) -> Ref:
            return describe_set(regions, names, rng, NAMING)

        parts: list[Part] = [Some(ref([f"pickup{k + 1}"])) for k in range(p)]
        for n, color in enumerate(colors):
            mine = [k for k in range(p) if deal[k] == color]
            within = None
            if knobs.deadline_slack:
                gap = max(times[k][1] - times[k][0] for k in mine)
                within = _round_up(gap * knobs.deadline_slack + 0.5)
            parts.append(Respond(ref([f"pickup{k + 1}" for k in mine]), ref([f"drop{n + 1}"]),
                                 within))  # fmt: skip
        if knobs.charge_slack:
            pad_names = [f"pad{i + 1}" for i in range(knobs.robots)]
            parts.append(Recharge(ref(pad_names), _round_up(max(trips) * knobs.charge_slack + 0.5)))
        owners = {k: i for i, ks in enumerate(jobs) for k in ks}
        for k in sorted(rng.permutation(p)[: knobs.assigned].tolist()):
            n = colors.index(deal[k])
            seq = Seq((Visit(ref([f"pickup{k + 1}"])), Visit(ref([f"drop{n + 1}"]))))
            parts.append(Assigned(owners[k], seq))
        tree = choose_phrasings(parts, rng)
        return GeneratedCase(
            regions=tuple(regions),
            obstacles=tuple(walls),
            starts=tuple(pads),
            tree=tree,
            instruction=tree_instruction(tree),
            formula=tree_formula(tree),
            witness=tuple(plans),
            vmax=self.vmax,
            stats={"walls": len(walls), "jobs": p, "lanes": 2 if two else 1},
        )
