"""One episode: reset on a case, let the agent act until the environment ends it, report.

This is the unit the evaluation runs in parallel, and the quickest way to try
a method by hand::

    from agents import make_agent
    from agents.episode import run_episode
    outcome = run_episode(make_agent("oracle"), "HouseWorld1", case=None, seed=0)
    outcome["success"], outcome["robustness"]
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import autotamp_envs
from agents.base import Agent
from agents.context import context_from_env

#: Waypoint limit of the environments the methods act in (plans of many sub-tasks are long).
MAX_WAYPOINTS = 256


def make_env(scenario: str, agent: Agent, **kwargs: Any) -> Any:
    """The parallel environment a method runs in: as many attempts as the method uses."""
    kwargs.setdefault("max_attempts", agent.attempts)
    kwargs.setdefault("max_waypoints", MAX_WAYPOINTS)
    kwargs.setdefault("strict", False)  # a malformed plan is a failed attempt, not a crash
    return autotamp_envs.parallel_env(scenario, instance=kwargs.pop("instance", None), **kwargs)


def run_episode(
    agent: Agent,
    env: Any,
    *,
    case: int | None = None,
    seed: int | None = 0,
) -> dict[str, Any]:
    """Runs ``agent`` on one case of ``env`` (an environment, or a scenario name).

    Returns the outcome as plain data: success, robustness, violations,
    attempts, the executed trajectories, the agent's trace summary, and
    ``steps``: per environment step (one per attempt in waypoint control) the
    plan each robot was given, what it executed and what went wrong, so a
    report can show every attempt and tell plan from execution.
    """
    if isinstance(env, str):
        env = make_env(env, agent)
    start = time.perf_counter()
    options = None if case is None else {"case": case}
    obs, _ = env.reset(seed=seed, options=options)
    agent.reset(context_from_env(env, with_reference=agent.needs_reference))
    info: dict[str, Any] = {}
    infos_all: dict[str, Any] = {}
    steps: list[dict[str, Any]] = []
    while env.agents:
        plan = agent.act(obs)
        obs, _, _, _, infos_all = env.step(plan)
        info = next(iter(infos_all.values()))
        steps.append(_step_record(infos_all))
    violations = {a: i["violations"] for a, i in infos_all.items() if i["violations"]}
    return {
        "success": bool(info.get("success", False)),
        "robustness": float(info.get("robustness", float("-inf"))),
        "violations": violations,
        "task_failures": info.get("task_failures", []),
        "attempts": int(info.get("attempt", 0)),
        "trajectories": {a: np.asarray(i["trajectory"]).tolist() for a, i in infos_all.items()},
        "total_time_s": time.perf_counter() - start,
        "steps": steps,
        **agent.trace.summary(),
    }


def _step_record(infos: dict[str, Any]) -> dict[str, Any]:
    """One step's plans, executed trajectories and verdict, as plain lists."""

    def plain(value: Any) -> Any:
        return None if value is None else np.asarray(value).tolist()

    first = next(iter(infos.values()))
    return {
        "attempt": int(first.get("attempt", 0)),
        "success": bool(first.get("success", False)),
        "robustness": float(first.get("robustness", float("-inf"))),
        "plans": {a: plain(i.get("plan")) for a, i in infos.items()},
        "trajectories": {a: plain(i.get("trajectory")) for a, i in infos.items()},
        "violations": {a: list(i.get("violations", [])) for a, i in infos.items()},
        "task_failures": list(first.get("task_failures", [])),
    }
