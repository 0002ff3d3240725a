"""A scenario defined outside the package, as a user would write one (a plugin module).

Importing it registers ``ToyRooms``; ``autotamp eval --plugin tests.envs.toy_scenario``
imports it in the command and in every worker.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from autotamp_envs import Instance, Obstacle, Region, Scenario, register_scenario


@register_scenario
class ToyRooms(Scenario):
    """Two rooms either side of a short wall: visit A, then B."""

    name = "ToyRooms"
    n_agents = 1
    hard_time_limit = False
    instruction_dir = Path(__file__).parent / "toy_instructions"
    draws = 2
    constraint = "Toy Constraint"
    summary = "one robot visits room A, then room B"

    def data(self) -> tuple[dict[str, Any], dict[str, Any]]:
        return {"workspace": [0, 4, 0, 2], "tmax": 20.0}, {"radius": 0.1}

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        rooms = (
            Region("A", "red", "room", (0.5, 1.5, 0.5, 1.5)),
            Region("B", "blue", "room", (2.5, 3.5, 0.5, 1.5)),
        )
        wall = (Obstacle("wall1", (1.9, 2.1, 1.0, 2.0)),)
        return [Instance("two_rooms", rooms, wall, ((0.3, 0.3),), vmax=1.0, source="a test")]

    def task_formula(self, instance: Instance, task: int) -> str:
        return "F (enter(A) & F enter(B))"
