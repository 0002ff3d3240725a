"""The registry as test parameters, and the hand-made correct plans."""

from __future__ import annotations

import numpy as np

import autotamp_envs

# The fixed scenarios; the procedural levels have tests of their own (test_procgen.py).
ALL = list(autotamp_envs.scenario_names("fixed"))
SINGLE = [n for n in autotamp_envs.single_agent_names() if n in ALL]
MULTI = [n for n in ALL if n not in SINGLE]
INSTANCES = [
    (name, k) for name in ALL for k in range(len(autotamp_envs.get_scenario(name).instances))
]


def reference_actions(env, speed_fraction: float = 0.8) -> dict[str, np.ndarray]:
    """The scenario's hand-made correct plan for the env's current task, per agent."""
    sc, task = env.scenario, env.task
    inst = sc.instances[task.instance]
    plans = sc.reference_plan(inst, task.starts, task.goals, speed_fraction * inst.vmax)
    return dict(zip(env.possible_agents, plans, strict=True))


def all_violations(infos: dict) -> list[str]:
    return [v for info in infos.values() for v in info["violations"]]
