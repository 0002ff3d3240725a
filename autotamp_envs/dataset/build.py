"""How ``data/dataset.json`` is made: instructions, start draws, reference plans, time limits.

``autotamp dataset --build`` regenerates the file. Per dataset group it reads
the group scenario's instruction files and task formulas, draws every case's
starts (and end points) from one seed with the scenario's own draw rule, and,
for scenarios with a hard limit, stores each case's limit from the scenario's
rule applied to a verified minimum-time reference plan at 0.8 vmax (paper,
section IV). Everything scenario-specific is a hook of
:class:`~autotamp_envs.scenario.Scenario`; this module only runs the pipeline
and writes the file. docs/dataset.md explains every choice.

Kept apart from :mod:`autotamp_envs.dataset` because it needs the planner and
CasADi, which loading the cases does not.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from autotamp_envs.dataset.grouping import group_scenario, limited_members
from autotamp_envs.dataset.grouping import groups as all_groups
from autotamp_envs.registry import get_scenario
from autotamp_envs.scenario import LIMIT_SPEED_FRACTION, Task

#: The one seed every draw comes from (each case gets its own stream of it).
SEED = 20230913
VERSION = 1


def case_rng(
    group: str, instance: int, task: int, paraphrase: int, draw: int
) -> np.random.Generator:
    """The random stream of one case: the seed and the case's coordinates, nothing else."""
    code = type(group_scenario(group)).case_seed_code()
    return np.random.default_rng([SEED, code, instance, task, paraphrase, draw])


# --- reference plans and time limits ------------------------------------------------------


def _trim(plans: list[np.ndarray]) -> list[np.ndarray]:
    """Drop trailing rows that only hold the position (robots hold their last waypoint)."""
    out = []
    for w in plans:
        k = len(w)
        while k > 1 and np.linalg.norm(w[k - 1, :2] - w[k - 2, :2]) < 1e-9:
            k -= 1
        out.append(np.array(w[:k], dtype=float))
    return out


def _compressed(plans: list[np.ndarray], speed: float) -> list[np.ndarray]:
    """The plan sped up uniformly until its fastest segment runs at ``speed``."""
    fastest = 0.0
    for w in plans:
        if len(w) > 1:
            v = np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1) / np.diff(w[:, 2])
            fastest = max(fastest, float(v.max()))
    if fastest <= 0:
        return plans
    factor = min(1.0, fastest / speed)
    return [np.column_stack([w[:, :2], w[:, 2] * factor]) for w in plans]


def _duration(plans: list[np.ndarray]) -> float:
    return max(float(w[-1, 2]) for w in plans)


def _task(case: dict[str, Any], formula: str) -> Task:
    goals = case.get("goals")
    return Task(
        instruction="",
        formula=formula,
        starts=tuple(tuple(p) for p in case["starts"]),
        instance=case["instance"],
        goals=None if goals is None else tuple(tuple(p) for p in goals),
    )


def hand_made_plan(
    group: str, case: dict[str, Any], speed: float
) -> tuple[list[np.ndarray], str] | None:
    """The scenario's hand-made plan of a case at ``speed`` and its label, where it has one."""
    sc = group_scenario(group)
    task = _task(case, "")
    return sc.case_reference_plan(
        case["instance"], case["task"], case["draw"], task.starts, task.goals, speed
    )


def reference_plans(
    group: str, case: dict[str, Any], formula: str, *, timeout: float = 20.0
) -> tuple[list[tuple[float, str, float, list[np.ndarray]]], list[str]]:
    """Verified reference plans of a case at 0.8 vmax, shortest first, and notes on misses.

    Candidates: the planner's plan for the problem at 0.8 vmax (seeds at that
    full speed), also shortened by retiming every moving segment to 0.8 vmax
    or by uniform speed-up where that still verifies; and the scenario's
    hand-made plan where the case has one (with the same variants). Each is
    checked by the planner's verifier (exact robustness on a dense resampling,
    speed, clearances). Items: ``(duration, label, robustness, plans)``.
    """
    from planners import STLPlanner, verify
    from planners.planning.verify import retime_segments

    sc = group_scenario(group)
    inst = sc.instances[case["instance"]]
    speed = LIMIT_SPEED_FRACTION * inst.vmax
    problem = sc.planning_problem(
        formula, _task(case, formula), vmax=speed, horizon=max(sc.horizon, 50.0)
    )
    found: list[tuple[float, str, float, list[np.ndarray]]] = []
    notes: list[str] = []

    def consider(plans: list[np.ndarray], label: str) -> None:
        trimmed = _trim(plans)
        for variant, name in (
            ([retime_segments(w, speed, exact=True) for w in trimmed], "retimed"),
            (_compressed(trimmed, speed), "sped up"),
            (trimmed, ""),
        ):
            ver = verify(problem, variant)
            if ver.ok:
                how = f"{label}, {name}" if name else label
                found.append((_duration(variant), how, ver.robustness, variant))

    result = STLPlanner(seed=0, timeout=timeout, speed_fraction=1.0).solve(problem)
    if result.solved:
        consider(result.waypoints, "planner")
    else:
        notes.append(f"planner at 0.8 vmax: {result.status} ({result.message[:80]})")
    hand = hand_made_plan(group, case, speed)
    if hand is not None:
        consider(*hand)
    found.sort(key=lambda item: item[:3])
    return found, notes


def reference_duration(
    group: str, case: dict[str, Any], formula: str, *, timeout: float = 20.0
) -> dict[str, Any]:
    """Duration of the fastest verified reference plan at 0.8 vmax, and which plan it was."""
    t0 = time.perf_counter()
    found, notes = reference_plans(group, case, formula, timeout=timeout)
    if not found:
        return {"error": "no verified reference plan at 0.8 vmax; " + "; ".join(notes)}
    duration, label, rho, _plans = found[0]
    return {
        "reference_duration": round(duration, 4),
        "reference": label,
        "reference_robustness": round(rho, 4),
        "seconds": round(time.perf_counter() - t0, 2),
    }


def limit_record(scenario: str, case: dict[str, Any], ref: dict[str, Any]) -> dict[str, Any]:
    """What a case stores about its limit: the scenario's rule applied to the reference."""
    sc = get_scenario(scenario)
    inst = sc.instances[case["instance"]]
    source = inst.time_limit
    return {
        "time_limit": sc.time_limit(inst, ref["reference_duration"]),
        "reference_duration": ref["reference_duration"],
        "reference": ref["reference"],
        "source_limit": None if source is None else float(source),
    }


# --- the build ---------------------------------------------------------------------


def case_key(instance: int, task: int, paraphrase: int, draw: int) -> str:
    """``i1/t01/p01/s1``: a case's id within its scenario (all counted from 1)."""
    return f"i{instance + 1}/t{task:02d}/p{paraphrase:02d}/s{draw}"


def skeleton(group: str) -> dict[str, Any]:
    """Tasks and cases of a group with their draws, before any time limit."""
    sc = group_scenario(group)
    tasks = []
    cases = []
    instructions = sc.instructions()
    for number, base, paras in instructions:
        tasks.append(
            {
                "task": number,
                "base_instruction": base,
                "paraphrases": paras,
                "reference_stl": {
                    inst.name: sc.task_formula(inst, number) for inst in sc.instances
                },
            }
        )
    for i, _inst in enumerate(sc.instances):
        for number, _base, paras in instructions:
            for p in range(1, len(paras) + 1):
                for d in range(1, sc.draws + 1):
                    rng = case_rng(group, i, number, p, d)
                    starts, goals = sc.draw_case(i, number, p, d, rng)
                    row: dict[str, Any] = {
                        "key": case_key(i, number, p, d),
                        "instance": i,
                        "task": number,
                        "paraphrase": p,
                        "draw": d,
                        "starts": [list(s) for s in starts],
                    }
                    if goals is not None:
                        row["goals"] = [list(g) for g in goals]
                    cases.append(row)
    return {"scenario": sc.name, "tasks": tasks, "cases": cases}


def limit_key(group: str, case: dict[str, Any], formula: str) -> str:
    """What a reference duration depends on (the cache key of :func:`build`)."""
    return json.dumps(
        [group, case["instance"], case["task"], case["draw"], case["starts"],
         case.get("goals"), formula, LIMIT_SPEED_FRACTION]
    )  # fmt: skip


Durations = Callable[[str, dict[str, Any], str], dict[str, Any]]


def _limit_job(job: tuple[str, dict[str, Any], str, Durations]) -> tuple[str, dict[str, Any]]:
    group, case, formula, durations = job
    return limit_key(group, case, formula), durations(group, case, formula)


def build(
    *,
    jobs: int = 1,
    path: str | Path | None = None,
    groups: Sequence[str] | None = None,
    cache: str | Path | None = None,
    durations: Durations | None = None,
) -> Path:
    """Regenerate ``data/dataset.json`` (or ``path``): draws from the seed, limits by planning.

    ``cache``: a JSON-lines file of reference durations already computed (read,
    then appended to), so that a rerun after fixing one case redoes only what
    changed. ``durations`` replaces :func:`reference_duration` (a picklable
    function, for tests and for reusing durations from elsewhere). Nothing is
    written while any case lacks a verified reference plan: those cases are
    listed and a ``RuntimeError`` raised.
    """
    durations = durations or reference_duration
    out_path = Path(path) if path is not None else data_path()
    known: dict[str, dict[str, Any]] = {}
    if cache is not None and Path(cache).exists():
        for line in Path(cache).read_text(encoding="utf-8").splitlines():
            if line.strip():
                key, value = json.loads(line)
                if "error" not in value:
                    known[key] = value
    data: dict[str, Any] = {
        "_about": (
            "The AutoTAMP benchmark's test cases, generated by `autotamp dataset --build` "
            "(autotamp_envs/dataset/build.py) from one seed; docs/dataset.md explains every "
            "field, the reference formulas and the time limits. Do not edit by hand."
        ),
        "version": VERSION,
        "seed": SEED,
        "groups": {},
    }
    errors: list[str] = []
    for group in groups or list(all_groups()):
        t0 = time.perf_counter()
        sk = skeleton(group)
        formulas = {t["task"]: t["reference_stl"] for t in sk["tasks"]}
        sc = group_scenario(group)
        limited = limited_members(group)
        keys: dict[str, str] = {}
        todo = []
        if limited:
            for c in sk["cases"]:
                formula = formulas[c["task"]][sc.instances[c["instance"]].name]
                keys[c["key"]] = k = limit_key(group, c, formula)
                if k not in known:
                    todo.append((group, c, formula, durations))
        sink = open(cache, "a", encoding="utf-8") if cache is not None else None  # noqa: SIM115
        try:
            for k, value in _map(_limit_job, todo, jobs):
                known[k] = value
                if sink is not None:
                    sink.write(json.dumps([k, value]) + "\n")
                    sink.flush()
        finally:
            if sink is not None:
                sink.close()
        for c in sk["cases"]:
            limits = {}
            for scenario in limited:
                ref = known[keys[c["key"]]]
                if "error" in ref:
                    errors.append(f"{group} {c['key']}: {ref['error']}")
                    continue
                limits[scenario] = limit_record(scenario, c, ref)
            if limits:
                c["limits"] = limits
        data["groups"][group] = sk
        print(
            f"{group}: {len(sk['cases'])} cases, {len(todo)} limits computed in "
            f"{time.perf_counter() - t0:.0f} s",
            flush=True,
        )
    if errors:
        raise RuntimeError(
            f"{len(errors)} case(s) without a verified reference plan:\n" + "\n".join(errors)
        )
    write(data, out_path)
    print(f"wrote {out_path}")
    return out_path


def _map(fn: Any, items: list[Any], jobs: int) -> Iterator[Any]:
    """``map`` in ``jobs`` worker processes (in order), or in this process for one job."""
    if jobs <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        yield from pool.map(fn, items, chunksize=1)


def data_path() -> Path:
    """The package's ``dataset.json``."""
    return Path(str(resources.files("autotamp_envs").joinpath("data", "dataset.json")))


def write(data: dict[str, Any], path: Path) -> None:
    """JSON with one case per line, so a diff of a regenerated file reads case by case."""
    lines = ["{"]
    top = [k for k in data if k != "groups"]
    for k in top:
        lines.append(f"  {json.dumps(k)}: {json.dumps(data[k])},")
    lines.append('  "groups": {')
    groups = list(data["groups"].items())
    for gi, (name, g) in enumerate(groups):
        lines.append(f"    {json.dumps(name)}: {{")
        lines.append(f'      "scenario": {json.dumps(g["scenario"])},')
        lines.append('      "tasks": [')
        for ti, t in enumerate(g["tasks"]):
            body = json.dumps(t, indent=2).replace("\n", "\n        ")
            lines.append("        " + body + ("," if ti < len(g["tasks"]) - 1 else ""))
        lines.append("      ],")
        lines.append('      "cases": [')
        for ci, c in enumerate(g["cases"]):
            lines.append("        " + json.dumps(c) + ("," if ci < len(g["cases"]) - 1 else ""))
        lines.append("      ]")
        lines.append("    }" + ("," if gi < len(groups) - 1 else ""))
    lines.append("  }")
    lines.append("}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
