"""Rover: three rovers observe, transmit and recharge (Sun et al. 2022; paper, Fig. 4d)."""

from __future__ import annotations

from typing import Any

from autotamp_envs.routes import as_box
from autotamp_envs.scenario import (
    Instance,
    Region,
    Scenario,
    any_of,
    numbered,
    points_from,
    suite_instance,
    walls_from,
)


class Rover(Scenario):
    """Observation spots (blue), transmitters (red), charging stations (green)."""

    name = "Rover"
    data_key = "Rover"
    instruction_dir = "rover"
    seed_code = 4
    n_agents = 3
    constraint = "Hard Time & Geometric"
    summary = "three rovers visit every observation spot, transmit in time, return to charge"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        params = facts["stlplanning_params"]["multi_agent"]
        fixed = [
            Region(f"transmitter{i + 1}", "red", "transmitter", as_box(b))
            for i, b in enumerate(facts["transmitters"])
        ] + [
            Region(f"charger{i + 1}", "green", "charging station", as_box(b))
            for i, b in enumerate(facts["charging_stations"])
        ]
        walls = walls_from(facts["walls"])
        out = []
        for raw in choices["instances"]:
            spots = (
                raw.get("observation_spots")
                or facts["instances_in_source"][raw["spots_from"]]["observation_spots"]
            )
            obs = [
                Region(f"obs{i + 1}", "blue", "observation spot", as_box(b))
                for i, b in enumerate(spots)
            ]
            out.append(
                suite_instance(
                    raw,
                    facts,
                    regions=(*obs, *fixed),
                    obstacles=walls,
                    starts=points_from(raw.get("starts") or facts["agent_starts_in_source"]),
                    vmax=float(params["vmax"]),
                    time_limit=float(params["tmax"]),
                )
            )
        return out

    def task_formula(self, instance: Instance, task: int) -> str:
        """Every spot observed; after an observation a transmitter within ``transmit_within``
        seconds; outside the chargers, back in one within ``charge_within`` seconds."""
        obs = numbered(instance, "obs")
        tx = any_of(numbered(instance, "transmitter"))
        ch = any_of(numbered(instance, "charger"))
        td = f"{float(self.choices['transmit_within']):g}"
        tc = f"{float(self.choices['charge_within']):g}"
        parts = [f"F enter({n})" for n in obs]
        parts.append(f"each_agent(G ({any_of(obs)} -> F[0,{td}] {tx}))")
        parts.append(f"each_agent(G (!{ch} -> F[0,{tc}] {ch}))")
        return " & ".join(parts)
