"""Chip's Challenge: one robot, keys that open doors, goals (paper, Fig. 4b)."""

from __future__ import annotations

import re
from typing import Any

from autotamp_envs.scenario import Instance, Scenario, regions_from, route_from, walls_from


def _numbered(instance: Instance, prefix: str) -> list[str]:
    names = [r.name for r in instance.regions if re.fullmatch(prefix + r"\d+", r.name)]
    return sorted(names, key=lambda n: int(n[len(prefix) :]))


class ChipsChallenge(Scenario):
    """Reach every goal; door i may be entered only after key i. Three source instances."""

    name = "ChipsChallenge"
    data_key = "ChipsChallenge"
    n_agents = 1
    hard_time_limit = False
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

    def default_spec(self, instance: Instance) -> tuple[str, str]:
        goals = _numbered(instance, "goal")
        keys = _numbered(instance, "key")
        parts = [f"F enter({g})" for g in goals]
        parts += [f"(!enter(door{k[3:]}) U enter({k}))" for k in keys]
        goal_list = ", ".join(goals[:-1]) + f" and {goals[-1]}" if len(goals) > 1 else goals[0]
        instruction = (
            f"Reach every goal ({goal_list}). Each door is locked until you have entered "
            "its key: enter key1 before door1, key2 before door2, and so on for every door. "
            "Never touch the walls."
        )
        return instruction, " & ".join(parts)
