"""Rover: three rovers observe, transmit and recharge (Sun et al. 2022; paper, Fig. 4d)."""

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


class Rover(Scenario):
    """Observation spots (blue), transmitters (red), charging stations (green)."""

    name = "Rover"
    data_key = "Rover"
    n_agents = 3
    summary = "three rovers visit every observation spot, transmit in time, return to charge"

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        self.transmit_within = float(choices["transmit_within"])
        self.charge_within = float(choices["charge_within"])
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

    def default_spec(self, instance: Instance) -> tuple[str, str]:
        obs = [r.name for r in instance.regions if r.function == "observation spot"]
        tx = [r.name for r in instance.regions if r.function == "transmitter"]
        ch = [r.name for r in instance.regions if r.function == "charging station"]
        td, tc = f"{self.transmit_within:g}", f"{self.charge_within:g}"

        def any_of(names: list[str]) -> str:
            return "(" + " | ".join(f"enter({n})" for n in names) + ")"

        instruction = (
            f"Every blue observation spot ({', '.join(obs)}) must be visited by at least one "
            f"rover. After visiting an observation spot, a rover must reach a red transmitter "
            f"({' or '.join(tx)}) within {td} seconds. Whenever a rover is outside the green "
            f"charging stations ({' and '.join(ch)}) it must be back in one within {tc} "
            "seconds. Avoid the walls and each other, and finish within the time limit."
        )
        parts = [f"F enter({n})" for n in obs]
        parts.append(f"each_agent(G ({any_of(obs)} -> F[0,{td}] {any_of(tx)}))")
        parts.append(f"each_agent(G (!{any_of(ch)} -> F[0,{tc}] {any_of(ch)}))")
        return instruction, " & ".join(parts)
