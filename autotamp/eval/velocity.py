"""Velocity-control episodes (a learned or scripted policy) in the format the report reads.

:func:`velocity_episode` runs one episode of ``control="velocity"`` with a
policy and keeps, beside the executed trajectories, a ``series``: the time,
reward and robustness after every step. :func:`write_velocity_run` writes
such episodes as a results directory (``results.jsonl`` and
``episodes/``), so ``autotamp report DIR`` shows them like any run, with the
reward and robustness plotted over time on each case's page.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

import autotamp_envs
from autotamp.eval.run_folder import episode_file, pair_folder, results_path
from autotamp.eval.store import ResultStore
from autotamp_envs import dataset

#: A policy: (observations per robot, the environment) -> a velocity command per robot.
Policy = Callable[[dict[str, Any], Any], dict[str, np.ndarray]]


def velocity_episode(
    scenario: str, policy: Policy, *, case: int, seed: int = 0, **env_kwargs: Any
) -> dict[str, Any]:
    """One episode of ``policy`` on dataset case ``case``: its row and its episode record."""
    env = autotamp_envs.parallel_env(scenario, control="velocity", **env_kwargs)
    obs, _ = env.reset(seed=seed, options={"case": case})
    series: dict[str, list[float]] = {"t": [], "reward": [], "robustness": []}
    infos: dict[str, Any] = {}
    while env.agents:
        obs, rewards, _, _, infos = env.step(policy(obs, env))
        first = next(iter(infos.values()))
        series["t"].append(round(len(series["t"]) * env.step_dt + env.step_dt, 9))
        series["reward"].append(float(next(iter(rewards.values()))))
        series["robustness"].append(float(first["robustness"]))
    first = next(iter(infos.values()))
    row = {
        "success": bool(first["success"]),
        "robustness": float(first["robustness"]),
        "violations": {a: list(i["violations"]) for a, i in infos.items() if i["violations"]},
        "task_failures": list(first.get("task_failures", [])),
        "attempts": 1,
    }
    trajectories = {a: np.asarray(i["trajectory"]).tolist() for a, i in infos.items()}
    return {"row": row, "trajectories": trajectories, "series": series}


def write_velocity_run(
    out: str | os.PathLike, method: str, scenario: str, episodes: Iterable[tuple[int, dict]]
) -> Path:
    """Appends ``(case, episode)`` records of :func:`velocity_episode` to a results directory."""
    out = Path(out)
    store = ResultStore(results_path(out))
    cases = dataset.load(scenario)
    for case, episode in episodes:
        relative = episode_file(scenario, pair_folder(method, None), int(case))
        path = out / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(episode))
        store.append(
            {
                **episode["row"],
                "method": method,
                "scenario": scenario,
                "case": int(case),
                "case_id": cases[int(case)].id,
                "model": None,
                "episode": str(relative),
            }
        )
    return out
