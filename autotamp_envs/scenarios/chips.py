"""Chip's Challenge: one robot, keys that open doors, goals (paper, Fig. 4b)."""

from __future__ import annotations

from typing import Any

from autotamp_envs.scenario import (
    Instance,
    Scenario,
    numbered,
    regions_from,
    route_from,
    walls_from,
)


class ChipsChallenge(Scenario):
    """Reach every goal; door i may be entered only after key i. Three source instances."""

    name = "ChipsChallenge"
    data_key = "ChipsChallenge"
    instruction_dir = "chips_challenge"
    seed_code = 2
    n_agents = 1
    hard_time_limit = False
    constraint = "Hard Geometric Constraints"
    summary = "one robot reaches every goal; each door may be entered only after its key"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        routes, starts = choices["routes"], choices["starts"]
        return [
            Instance(
                name=f"env{i + 1}",
                regions=regions_from(raw["regions"]),
                obstacles=walls_from(raw["walls"]),
                starts=((float(starts[i][0]), float(starts[i][1])),),
                vmax=float(facts["vmax"]),
                source=f"{facts['source']}; start {facts['start_in_source']}"
                + ("" if i == 0 else " (moved into the key room here: see suite.json)"),
                route=route_from(routes[i]),
            )
            for i, raw in enumerate(facts["instances"])
        ]

    def instructions(self) -> list[tuple[int, str, list[str]]]:
        """The ten published paraphrases and ten written here; the first is the base."""
        p = self.paragraphs("task01.txt") + self.paragraphs("task01_more.txt")
        return [(1, p[0], p)]

    def task_formula(self, instance: Instance, task: int) -> str:
        """Every goal; door i not entered before key i was entered."""
        parts = [f"F enter({g})" for g in numbered(instance, "goal")]
        parts += [f"(!enter(door{k[3:]}) U enter({k}))" for k in numbered(instance, "key")]
        return " & ".join(parts)
