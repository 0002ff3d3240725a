"""Wall: four robots pass one gap to reach their goals (Sun et al. 2022; paper, Fig. 4e)."""

from __future__ import annotations

from typing import Any

from autotamp_envs.geometry import as_box
from autotamp_envs.scenario import (
    Instance,
    Region,
    Scenario,
    points_from,
    suite_instance,
    walls_from,
)


class Wall(Scenario):
    """A wall across the workspace with one 1 m gap; robot i must reach goal i+1."""

    name = "Wall"
    data_key = "Wall"
    n_agents = 4
    summary = "four robots squeeze through one gap so that each occupies its goal, in time"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        walls = walls_from(facts["walls"])
        out = []
        for raw in choices["instances"]:
            spec = raw if "goals" in raw else facts["instances_in_source"][raw["name"]]
            goals = [
                Region(f"goal{i + 1}", "blue", "goal", as_box(b))
                for i, b in enumerate(spec["goals"])
            ]
            out.append(
                suite_instance(
                    raw,
                    facts,
                    regions=tuple(goals),
                    obstacles=walls,
                    starts=points_from(spec["starts"]),
                    vmax=float(spec["vmax"]),
                    time_limit=float(spec["tmax"]),
                    goal_regions=tuple(g.name for g in goals),
                )
            )
        return out

    def default_spec(self, instance: Instance) -> tuple[str, str]:
        goals = instance.goal_regions or ()
        pairs = ", ".join(f"agent_{i} to {g}" for i, g in enumerate(goals))
        instruction = (
            f"Each robot must reach its own goal region ({pairs}) so that at some moment "
            "every robot is inside its goal at the same time, within the time limit. "
            "All robots must pass through the single gap in the middle wall without touching "
            "the walls or each other."
        )
        formula = "F (" + " & ".join(f"enter({g}, {i})" for i, g in enumerate(goals)) + ")"
        return instruction, formula
