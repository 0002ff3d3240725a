"""The dataset's satisfiability sweep: plan every case's reference STL, execute it, count.

``autotamp dataset --sweep`` runs on the evaluation's own machinery: the
worker pool (per-case time limit, crashed workers replaced), the results file
(one JSON line per case, resumed by rerunning the same command) and its
progress line. Each row says whether the planner solved the case on its own
or only from one of the case's reference plans as a seed (``seeded``), and
whether the executed plan succeeded in the environment.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from autotamp.eval.progress_bar import Progress
from autotamp.eval.run_folder import results_path
from autotamp.eval.runner import execute
from autotamp.eval.slices import spread
from autotamp.eval.store import ResultStore, settled
from autotamp_envs import dataset, get_scenario
from autotamp_envs.dataset.build import hand_made_plan, reference_plans
from autotamp_envs.env import AutoTAMPParallelEnv
from autotamp_envs.scenario import LIMIT_SPEED_FRACTION
from planners import STLPlanner
from planners.planning.nlp import clear_cache

#: The job function the pool imports in each worker.
JOB_FUNCTION = "autotamp.eval.sweep:sweep_case"
#: The method name sweep rows carry in the results file.
METHOD = "reference-sweep"

_PLANNER: Any = None
_SHAPE: list[Any] = [None]


def _planner(shape: tuple[Any, ...], timeout: float, max_expansions: int | None = None) -> Any:
    """One planner per worker, kept while the task stays the same.

    Built NLPs are cached per formula and grid; a long formula's take gigabytes
    (HouseWorld task 10), so the cache is dropped when the task changes.
    """
    global _PLANNER
    if (
        _PLANNER is None
        or _PLANNER.timeout != timeout
        or _PLANNER.options.max_expansions != max_expansions
        or shape != _SHAPE[0]
    ):
        clear_cache()
        gc.collect()
        _PLANNER = STLPlanner(seed=0, timeout=timeout, max_expansions=max_expansions)
        _SHAPE[0] = shape
    return _PLANNER


def solve_case(
    scenario: str, case_id: str | int, *, timeout: float = 30.0, max_expansions: int | None = None
) -> dict[str, Any]:
    """Plan one case's reference STL under its limit and execute the plan in its env.

    The planner runs first on its own; only if it finds no plan are the case's
    reference plans (its hand-made plan, then the plan behind its limit) handed
    to ``STLPlanner.refine`` as seeds, and the row says so (``seeded``, ``seed``).
    ``max_expansions`` plans on a work budget (the same row on any machine).
    """
    case = dataset.case_for(scenario, case_id)
    planner = _planner((scenario, case.instance, case.task_number), timeout, max_expansions)
    sc = get_scenario(scenario)
    problem = sc.planning_problem(case.reference_stl, case.task)
    t0 = time.perf_counter()
    result = planner.solve(problem)
    row: dict[str, Any] = {
        "id": case.id,
        "status": result.status,
        "robustness": round(float(result.robustness), 5),
        "mechanism": result.mechanism,
        "seeded": False,
    }
    if not result.solved:
        seeded, source = _seeded(planner, scenario, case, problem)
        if seeded is not None:
            row.update(
                seeded=True,
                seed=source,
                first_status=result.status,
                status=seeded.status,
                robustness=round(float(seeded.robustness), 5),
                mechanism=seeded.mechanism,
            )
            result = seeded
        _SHAPE[0] = None  # a long search built many NLPs: drop them before the next case
    row["solve_time"] = round(time.perf_counter() - t0, 3)
    row["success"] = False
    if result.solved:
        env = AutoTAMPParallelEnv(sc)
        env.reset(options={"case": case.index})
        plans = {a: w for a, w in zip(env.possible_agents, result.waypoints, strict=True)}
        _obs, _r, _term, _trunc, infos = env.step(plans)
        info = infos[env.possible_agents[0]]
        row["success"] = bool(info["success"])
        row["env_robustness"] = round(float(info["robustness"]), 5)
        bad = [v for a in env.possible_agents for v in infos[a]["violations"]]
        if bad:
            row["violations"] = bad[:5]
    return row


def _seeded(planner: Any, scenario: str, case: Any, problem: Any) -> tuple[Any, str]:
    """``STLPlanner.refine`` from the case's reference plans: its hand-made plan, then the
    fastest verified ones (the planner at 0.8 vmax and the hand-made plan, shortest
    first). ``(None, "")`` where the case has neither."""
    sc = get_scenario(scenario)
    group = type(sc).group()
    raw = {
        "key": case.id,
        "instance": case.instance,
        "task": case.task_number,
        "draw": case.draw,
        "starts": [list(s) for s in case.starts],
        "goals": None if case.goals is None else [list(g) for g in case.goals],
    }
    out, label = None, ""
    hand = hand_made_plan(group, raw, LIMIT_SPEED_FRACTION * sc.instances[case.instance].vmax)
    if hand is not None:
        out, label = planner.refine(problem, hand[0]), hand[1]
        if out.solved:
            return out, label
    found, _notes = reference_plans(group, raw, case.reference_stl)
    for _duration_s, name, _rho, plans in found[:2]:
        out, label = planner.refine(problem, plans), f"reference plan ({name})"
        if out.solved:
            return out, label
    return out, label


def sweep_case(job: dict[str, Any]) -> dict[str, Any]:
    """The pool's job function: one case of the sweep."""
    return solve_case(job["scenario"], job["case"], timeout=job["planner_timeout"])


def sweep(
    scenarios: Sequence[str],
    *,
    out: str | Path,
    jobs: int = 1,
    limit: int | None = None,
    timeout: float = 30.0,
    case_timeout: float | None = None,
) -> int:
    """Plan and execute every case (or ``limit`` spread-out cases) per scenario; print figures.

    Rows go to ``OUT/results.jsonl``; rerunning resumes. Returns 0 when every
    case succeeded, 1 otherwise (the failures are printed).
    """
    work = []
    for name in scenarios:
        cases = dataset.load(name)
        for k in spread(len(cases), limit):
            work.append(
                {
                    "method": METHOD,
                    "scenario": name,
                    "case": k,
                    "case_id": cases[k].id,
                    "model": None,
                    "planner_timeout": timeout,
                }
            )
    store = ResultStore(results_path(out))
    t0 = time.perf_counter()
    execute(
        work,
        JOB_FUNCTION,
        store,
        workers=jobs,
        timeout=case_timeout,
        progress=Progress(len(work)),
    )
    wanted = {(j["scenario"], j["case"]) for j in work}
    rows = [r for r in settled(store.rows()) if (r.get("scenario"), r.get("case")) in wanted]
    for row in rows:
        if not row.get("success"):
            print(f"FAILED {row.get('case_id')}: {row}", flush=True)
    print(summary(rows, time.perf_counter() - t0))
    return 0 if rows and all(r.get("success") for r in rows) else 1


def summary(rows: list[dict[str, Any]], wall: float | None = None) -> str:
    """A table of sweep figures per scenario (what docs/dataset.md records)."""
    lines = ["scenario        cases  planner alone  with ref. seed  env success  "
             "median s  max s  total s"]  # fmt: skip
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    for name in names:
        rs = [r for r in rows if r["scenario"] == name]
        alone = sum(1 for r in rs if r.get("status") == "solved" and not r.get("seeded"))
        seeded = sum(1 for r in rs if r.get("status") == "solved" and r.get("seeded"))
        ok = sum(1 for r in rs if r.get("success"))
        times = np.array([float(r.get("solve_time", 0.0)) for r in rs])
        lines.append(
            f"{name:<15} {len(rs):>5}  {alone:>13}  {seeded:>14}  {ok:>11}  "
            f"{np.median(times):>8.2f}  {times.max():>5.1f}  {times.sum():>7.0f}"
        )
    if wall is not None:
        lines.append(f"wall clock {wall:.0f} s")
    return "\n".join(lines)
