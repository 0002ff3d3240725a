"""Overcooked: two robots gather ingredients and return to the CookingRoom (paper, Fig. 4c)."""

from __future__ import annotations

from typing import Any

from autotamp_envs.scenario import (
    Instance,
    Scenario,
    points_from,
    regions_from,
    suite_instance,
    walls_from,
)


class Overcooked(Scenario):
    """A narrow kitchen ring around an inadmissible square; one public instance, two new."""

    name = "Overcooked"
    data_key = "Overcooked"
    n_agents = 2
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

    def default_spec(self, instance: Instance) -> tuple[str, str]:
        ingredients = sorted(r.name for r in instance.regions if r.name.startswith("ingredient"))
        listed = ", ".join(ingredients[:-1]) + f" and {ingredients[-1]}"
        instruction = (
            f"Work together to gather every ingredient: {listed} must each be entered by "
            "one of the robots. Then both robots must return to the red CookingRoom and stay "
            "there, all within the time limit. The black square in the middle is inadmissible."
        )
        parts = [f"F enter({n})" for n in ingredients]
        parts.append("each_agent(F G enter(CookingRoom))")
        return instruction, " & ".join(parts)
