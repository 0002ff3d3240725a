"""HouseWorld1 and HouseWorld2: one robot in the LTLMoP house (paper, Fig. 4a).

HouseWorld2 is the same house with a hard time limit: the duration of the
correct trajectory at 0.8 of vmax (paper, section IV).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from autotamp_envs.geometry import (
    Box,
    Point,
    as_box,
    distance_to_box,
    shortest_visit_path,
    shrink,
    timed_polyline,
)
from autotamp_envs.scenario import Instance, Scenario, regions_from, walls_from


class HouseWorld1(Scenario):
    """Rooms to visit in order, start and end points drawn per episode; no hard time limit."""

    name = "HouseWorld1"
    data_key = "HouseWorld"
    n_agents = 1
    hard_time_limit = False
    summary = "one robot visits rooms of a house and ends at a goal point; no hard time limit"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        self.start_ranges: list[Box] = [as_box(b) for b in choices["start_ranges"]]
        self.goal_range: Box = as_box(choices["goal_range"])
        self.reference_margin = float(choices["reference_margin"])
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

    def _draw(self, box: Box, instance: Instance, rng: np.random.Generator) -> Point:
        """A point of ``box``, rounded to 0.01, whose robot disc touches no wall."""
        for _ in range(1000):
            p = (
                round(float(rng.uniform(box[0], box[1])), 2) + 0.0,
                round(float(rng.uniform(box[2], box[3])), 2) + 0.0,
            )
            if all(distance_to_box(o.box, p) > 1.05 * self.radius for o in instance.obstacles):
                return p
        raise RuntimeError("no clear point in the range")  # pragma: no cover

    def sample_starts(self, instance: Instance, rng: np.random.Generator) -> tuple[Point, ...]:
        """One of the source's two start ranges, then a point in it."""
        box = self.start_ranges[int(rng.integers(len(self.start_ranges)))]
        return (self._draw(box, instance, rng),)

    def sample_goals(self, instance: Instance, rng: np.random.Generator) -> tuple[Point, ...]:
        return (self._draw(self.goal_range, instance, rng),)

    def default_spec(self, instance: Instance) -> tuple[str, str]:
        return (
            "Go to the green MasterBedroom first, then to the yellow RestRoom, "
            "and finish at your goal position.",
            "F (enter(MasterBedroom) & F enter(RestRoom))",
        )

    def reference_plan(
        self,
        instance: Instance,
        starts: tuple[Point, ...],
        goals: tuple[Point | None, ...] | None,
        speed: float,
    ) -> list[np.ndarray]:
        """Shortest path start -> MasterBedroom -> RestRoom -> goal (rooms are not walls)."""
        m = self.reference_margin
        boxes = [shrink(instance.region(n).box, m) for n in ("MasterBedroom", "RestRoom")]
        end = None if goals is None else goals[0]
        path = shortest_visit_path(starts[0], boxes, end)
        return [timed_polyline(path, speed)]


class HouseWorld2(HouseWorld1):
    """HouseWorld1 with a hard time limit: the reference plan's duration at 0.8 vmax."""

    name = "HouseWorld2"
    hard_time_limit = True
    summary = "HouseWorld1 with a hard time limit (the correct trajectory's duration at 0.8 vmax)"
