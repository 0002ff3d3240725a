"""Overcooked: two robots gather ingredients and return to the CookingRoom (paper, Fig. 4c)."""

from __future__ import annotations

from typing import Any

from autotamp_envs.scenario import (
    Instance,
    Scenario,
    any_of,
    numbered,
    points_from,
    regions_from,
    suite_instance,
    walls_from,
)


class Overcooked(Scenario):
    """A narrow kitchen ring around an inadmissible square; one public instance, two new."""

    name = "Overcooked"
    data_key = "Overcooked"
    instruction_dir = "overcooked"
    seed_code = 3
    n_agents = 2
    constraint = "Hard Time & Geometric"
    summary = "two robots gather every ingredient, then both end in the CookingRoom, in time"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        walls = walls_from(facts["walls"], facts["inadmissible_square"])
        vmax = float(choices["vmax"])
        out = []
        for raw in choices["instances"]:
            regions = raw.get("regions")
            out.append(
                suite_instance(
                    raw,
                    facts,
                    regions=regions_from(regions if regions is not None else facts["regions"]),
                    obstacles=walls,
                    starts=points_from(raw.get("starts") or facts["agent_starts_in_source"]),
                    vmax=vmax,
                )
            )
        return out

    def task_formula(self, instance: Instance, task: int) -> str:
        """Every ingredient entered by some robot; a robot that entered one reaches the
        CookingRoom afterwards."""
        ingredients = numbered(instance, "ingredient")
        parts = [f"F enter({n})" for n in ingredients]
        parts.append(f"each_agent(G ({any_of(ingredients)} -> F enter(CookingRoom)))")
        return " & ".join(parts)
