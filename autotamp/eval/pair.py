"""One (method, case) pair, run inside a worker: the job function of the evaluation.

The job is plain data (so it crosses process and Ray boundaries); the row it
returns is what ``results.jsonl`` gets, and the episode's trajectories and full
trace (every prompt and answer) go to a JSON file beside it.
"""

from __future__ import annotations

import json
import os
from functools import partial
from pathlib import Path
from typing import Any

from agents import make_agent
from agents.episode import make_env, run_episode
from agents.llm import make_client
from autotamp.eval.run_folder import episode_file, pair_folder
from autotamp.eval.store import plain
from autotamp_envs.registry import load_plugins

ROW_FIELDS = (
    "case_id",
    "success",
    "robustness",
    "violations",
    "task_failures",
    "attempts",
    "llm_calls",
    "input_tokens",
    "output_tokens",
    "cost_usd",
    "planner_calls",
    "planner_time_s",
    "llm_time_s",
    "total_time_s",
    "final_stl",
)


def planner_options(job: dict[str, Any]) -> dict[str, Any]:
    """The planner options a job asks for: a work budget when it names one."""
    budget = job.get("planner_expansions")
    return {} if budget is None else {"max_expansions": int(budget)}


def run_pair(job: dict[str, Any]) -> dict[str, Any]:
    """Runs ``job["method"]`` on case ``job["case"]`` of ``job["scenario"]``; returns the row."""
    load_plugins(list(job.get("plugins") or []))
    llm = None
    if job.get("llm"):
        llm = make_client(
            job["llm"], cache_dir=job.get("cache"), max_retries=job.get("llm_retries")
        )
    agent = make_agent(
        job["method"],
        llm=llm,
        planner_timeout=float(job.get("planner_timeout", 30.0)),
        planner_options=planner_options(job),
        seed=int(job.get("seed", 0)),
    )
    env = make_env(job["scenario"], agent)
    outcome = run_episode(agent, env, case=int(job["case"]), seed=int(job.get("seed", 0)))
    outcome["case_id"] = job.get("case_id")
    row = {k: outcome.get(k) for k in ROW_FIELDS}
    out = job.get("out")
    if out:
        folder = pair_folder(job["method"], job.get("model"))
        relative = episode_file(job["scenario"], folder, int(job["case"]))
        path = Path(out) / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        episode = {
            "job": {k: v for k, v in job.items() if k not in ("out", "cache")},
            "row": row,
            "trajectories": outcome["trajectories"],
            "steps": outcome["steps"],
            "trace": agent.trace,
        }
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(episode, default=partial(plain, lenient=True)))
        os.replace(tmp, path)
        row["episode"] = str(relative)
    return row
