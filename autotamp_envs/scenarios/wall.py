"""Wall: four robots pass one gap to reach their goals (Sun et al. 2022; paper, Fig. 4e)."""

from __future__ import annotations

from typing import Any

from autotamp_envs.routes import as_box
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
    instruction_dir = "wall"
    seed_code = 5
    n_agents = 4
    constraint = "Hard Time & Geometric"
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

    def task_formula(self, instance: Instance, task: int) -> str:
        """At one moment every robot inside its own goal region."""
        goals = instance.goal_regions or ()
        return "F (" + " & ".join(f"enter({g}, {i})" for i, g in enumerate(goals)) + ")"
