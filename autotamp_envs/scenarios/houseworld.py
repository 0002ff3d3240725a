"""HouseWorld1 and HouseWorld2: one robot in the LTLMoP house (paper, Fig. 4a).

HouseWorld2 is the same house with a hard time limit: the duration of the
correct trajectory at 0.8 of vmax (paper, section IV). Both share the ten
tasks below and the dataset's 200 cases; docs/dataset.md gives every formula
with the reading of each ambiguous phrase.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from autotamp_envs.routes import (
    Box,
    Point,
    as_box,
    distance_to_box,
    edge_distance,
    shortest_visit_path,
    shrink_box,
    timed_polyline,
    timed_route,
)
from autotamp_envs.scenario import Instance, Scenario, any_of, regions_from, walls_from

ROOMS = (
    "Kitchen",
    "RestRoom2",
    "MasterBedroom",
    "Bedroom",
    "LivingRoom",
    "ExerciseRoom",
    "RestRoom",
    "DiningRoom",
)


def _task10() -> str:
    """Every room; the living room before the first room and between any two rooms; ER last."""
    others = [r for r in ROOMS if r != "LivingRoom"]
    parts = [f"F enter({r})" for r in ROOMS]
    parts.append(f"(!{any_of(others)} U enter(LivingRoom))")
    for a in others:
        rest = any_of([r for r in others if r != a])
        hub = f"(!{rest} U enter(LivingRoom))"
        if a == "ExerciseRoom":  # the last room: after it, no room at all, or the hub again
            parts.append(f"G (enter({a}) -> (G !{rest} | {hub}))")
        else:
            parts.append(f"G (enter({a}) -> {hub})")
    parts.append(
        f"F (enter(ExerciseRoom) & G !{any_of([r for r in ROOMS if r != 'ExerciseRoom'])})"
    )
    return " & ".join(parts)


#: The reference formula of each of the ten tasks (infix STL).
TASK_FORMULAS: dict[int, str] = {
    # green bedroom = MasterBedroom (green), then yellow bathroom = RestRoom (yellow)
    1: "F (enter(MasterBedroom) & F enter(RestRoom))",
    # yellow RestRoom, then pink Bedroom; Kitchen and DiningRoom in any order; "conclude in"
    # red RestRoom2: every visit to one of the four is followed by RestRoom2, so RestRoom2
    # is the last of the five rooms (equal to "RestRoom2, then none of the four again")
    2: "F (enter(RestRoom) & F enter(Bedroom)) & F enter(Kitchen) & F enter(DiningRoom) & "
    "G (" + any_of(["RestRoom", "Bedroom", "Kitchen", "DiningRoom"]) + " -> F enter(RestRoom2))",
    3: "F (enter(MasterBedroom) & F enter(RestRoom)) & G !enter(LivingRoom)",
    # cyan room = Kitchen; "the bedroom" = Bedroom, "the restroom" = RestRoom (by name);
    # true blue = LivingRoom and ExerciseRoom, avoided throughout
    4: "F (enter(Kitchen) & F (G[0,5] enter(Bedroom) & F enter(RestRoom))) & "
    "G !enter(LivingRoom) & G !enter(ExerciseRoom)",
    # near red but not pure red: pink Bedroom and purple DiningRoom; red is not forbidden
    5: "F enter(Bedroom) & F enter(DiningRoom)",
    # every room that is neither pink nor cyan; pink and cyan are not forbidden
    6: " & ".join(f"F enter({r})" for r in ROOMS if r not in ("Bedroom", "Kitchen")),
    # bathrooms = RestRoom and RestRoom2 (also the yellow and red rooms), both required,
    # neither before Kitchen; blue rooms avoided throughout
    7: "((!enter(RestRoom) & !enter(RestRoom2)) U enter(Kitchen)) & F enter(RestRoom) & "
    "F enter(RestRoom2) & G !enter(LivingRoom) & G !enter(ExerciseRoom)",
    # blue rooms avoided from the kitchen until the 10 s stay in Bedroom begins; the way
    # back to the kitchen goes through LivingRoom (blue, named explicitly)
    8: "F (enter(Kitchen) & ((!enter(LivingRoom) & !enter(ExerciseRoom)) U "
    "(G[0,10] enter(Bedroom) & F (enter(LivingRoom) & F enter(Kitchen)))))",
    # every room; pink Bedroom only after LivingRoom
    9: " & ".join(f"F enter({r})" for r in ROOMS) + " & (!enter(Bedroom) U enter(LivingRoom))",
    10: _task10(),
}

#: Instruction 9's own start and end boxes: (-1.35, -1.1) and (1.15, 1.15), each +-U(0.1)
#: per axis (scenarios.json ``starts_in_source.instruction_9``).
TASK9_START: Box = (-1.45, -1.25, -1.2, -1.0)
TASK9_GOAL: Box = (1.05, 1.25, 1.05, 1.25)
#: A start or end point this close to a room's edge (either side) is redrawn: at the edge,
#: "in the room" flips, and "end outside room X" could not hold with positive robustness
#: (the end range touches RestRoom and MasterBedroom).
EDGE_CLEARANCE = 0.02

# Hand-made routes for the tasks the planner's search cannot seed (a room visited twice,
# task 8; the living room between every two rooms, task 10). Per start range (draw 1,
# draw 2): via points after the start, ``("wait", s)`` to stay put; the goal point
# follows. The dataset build verifies each like any plan before using it.
_LR = {"se": (0.3, -0.3), "ne": (0.3, 0.3), "n": (0.0, 0.3), "nw": (-0.3, 0.3)}
_T10_EAST = [
    _LR["se"], (0.45, -1.0), _LR["se"],  # RestRoom2
    (1.0, 0.5), _LR["ne"],  # Bedroom
    (0.5, 1.1), _LR["n"],  # MasterBedroom
    (-0.6, 1.1), _LR["nw"],  # RestRoom
]  # fmt: skip
_T10_WEST = [
    (-1.0, -0.95), (-0.4, -0.4),  # Kitchen
    (-0.5, -1.05), (-0.4, -0.4),  # DiningRoom
]  # fmt: skip
_T10_END = [(-0.4, 0.1), (-0.95, 0.2), (-0.6, 0.65), (0.0, 0.65)]  # ExerciseRoom, then out
_T8 = [
    (-1.0, -1.0), (-0.9, -0.6), (0.55, -0.6),  # Kitchen, then below the living room
    (1.0, 0.5), ("wait", 10.1),  # Bedroom, 10 s
    (0.2, 0.0), (-1.0, -1.0),  # LivingRoom, Kitchen
]  # fmt: skip
ROUTES: dict[int, tuple[list[Any], list[Any]]] = {
    8: (_T8, _T8),
    10: (
        [(1.3, -0.6), *_T10_EAST, (-0.4, -0.4), *_T10_WEST, *_T10_END],
        [(-0.4, -0.3), *_T10_WEST, *_T10_EAST, *_T10_END],
    ),
}


class HouseWorld1(Scenario):
    """Rooms to visit in order, start and end points drawn per episode; no hard time limit."""

    name = "HouseWorld1"
    data_key = "HouseWorld"
    dataset_group = "HouseWorld"
    instruction_dir = "houseworld"
    draws = 2
    seed_code = 1
    n_agents = 1
    hard_time_limit = False
    constraint = "Soft Time Constraint"
    summary = "one robot visits rooms of a house and ends at a goal point; no hard time limit"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        lo = self.start_ranges[0]
        return [
            Instance(
                name="house",
                regions=regions_from(facts["regions"]),
                obstacles=walls_from(facts["walls"]),
                starts=(((lo[0] + lo[1]) / 2, (lo[2] + lo[3]) / 2),),
                vmax=float(facts["vmax"]),
                source=facts["source"],
            )
        ]

    @property
    def start_ranges(self) -> list[Box]:
        """The source's two start boxes (a draw picks one)."""
        return [as_box(b) for b in self.choices["start_ranges"]]

    @property
    def goal_range(self) -> Box:
        return as_box(self.choices["goal_range"])

    def instructions(self) -> list[tuple[int, str, list[str]]]:
        """The paper's ten instructions per task; the first, hand-written, is also the base."""
        return [(k, p[0], p) for k, p in self.instruction_files()]

    def task_formula(self, instance: Instance, task: int) -> str:
        return TASK_FORMULAS[task]

    def draw_point(self, box: Box, instance: Instance, rng: np.random.Generator) -> Point:
        """A point of ``box`` on the 0.01 grid, clear of the walls and of every room's edge."""
        for _ in range(1000):
            p = (
                round(float(rng.uniform(box[0], box[1])), 2) + 0.0,
                round(float(rng.uniform(box[2], box[3])), 2) + 0.0,
            )
            if any(distance_to_box(o.box, p) <= 1.05 * self.radius for o in instance.obstacles):
                continue
            if any(edge_distance(r.box, p) < EDGE_CLEARANCE for r in instance.regions):
                continue
            return p
        raise RuntimeError(f"no clear point in {box}")  # pragma: no cover

    def sample_starts(self, instance: Instance, rng: np.random.Generator) -> tuple[Point, ...]:
        """One of the source's two start ranges, then a point in it."""
        box = self.start_ranges[int(rng.integers(len(self.start_ranges)))]
        return (self.draw_point(box, instance, rng),)

    def sample_goals(self, instance: Instance, rng: np.random.Generator) -> tuple[Point, ...]:
        return (self.draw_point(self.goal_range, instance, rng),)

    def draw_case(
        self, instance: int, task: int, paraphrase: int, draw: int, rng: np.random.Generator
    ) -> tuple[tuple[Point, ...], tuple[Point, ...]]:
        """Draw 1 starts in the source's first start range, draw 2 in its second; task 9
        has its own start and end boxes."""
        inst = self.instances[instance]
        if task == 9:
            start_box, goal_box = TASK9_START, TASK9_GOAL
        else:
            start_box, goal_box = self.start_ranges[draw - 1], self.goal_range
        start = self.draw_point(start_box, inst, rng)
        return (start,), (self.draw_point(goal_box, inst, rng),)

    def reference_plan(
        self,
        instance: Instance,
        starts: tuple[Point, ...],
        goals: tuple[Point | None, ...] | None,
        speed: float,
    ) -> list[np.ndarray]:
        """Shortest path start -> MasterBedroom -> RestRoom -> goal (rooms are not walls)."""
        m = float(self.choices["reference_margin"])
        boxes = [shrink_box(instance.region(n).box, m) for n in ("MasterBedroom", "RestRoom")]
        end = None if goals is None else goals[0]
        path = shortest_visit_path(starts[0], boxes, end)
        return [timed_polyline(path, speed)]

    def case_reference_plan(
        self,
        instance: int,
        task: int,
        draw: int,
        starts: tuple[Point, ...],
        goals: Sequence[Point | None] | None,
        speed: float,
    ) -> tuple[list[np.ndarray], str] | None:
        """Task 1: the shortest path; tasks 8 and 10: their hand-made routes; else none."""
        goals = None if goals is None else tuple(goals)
        if task == 1:
            plans = self.reference_plan(self.instances[instance], starts, goals, speed)
            return plans, "shortest path (the scenario's reference plan)"
        routes = ROUTES.get(task)
        if routes is None:
            return None
        end = None if goals is None else goals[0]
        return [timed_route(starts[0], routes[draw - 1], end, speed)], "hand-made route"


class HouseWorld2(HouseWorld1):
    """HouseWorld1 with a hard time limit: the reference plan's duration at 0.8 vmax."""

    name = "HouseWorld2"
    hard_time_limit = True
    constraint = "Hard Time Constraint"
    summary = "HouseWorld1 with a hard time limit (the correct trajectory's duration at 0.8 vmax)"
