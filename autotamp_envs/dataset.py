"""The benchmark's 1,400 test cases: instruction, reference STL, starts, goals, time limit.

The cases are data (``data/dataset.json``), generated once from one seed by
:mod:`autotamp_envs.dataset_build` and committed, so every machine runs the
same benchmark and no run recomputes a time limit. This module only reads
that file; docs/dataset.md documents every reference formula and how each
ambiguous phrase was read.

>>> from autotamp_envs import dataset
>>> cases = dataset.load("Wall")            # 300 cases
>>> cases[0].id, cases[0].time_limit
('Wall/i1/t01/p01/s1', 5.0)
>>> env.reset(options={"case": "Wall/i1/t01/p01/s1"})   # or {"case": 0}
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

from autotamp_envs.geometry import Point
from autotamp_envs.scenario import Task, load_data

#: The file the cases are read from (under ``autotamp_envs/data``).
DATA_FILE = "dataset.json"

#: Scenario name -> group of ``dataset.json`` (HouseWorld1 and HouseWorld2 share cases).
GROUPS: dict[str, str] = {
    "HouseWorld1": "HouseWorld",
    "HouseWorld2": "HouseWorld",
    "ChipsChallenge": "ChipsChallenge",
    "Overcooked": "Overcooked",
    "Rover": "Rover",
    "Wall": "Wall",
}
SCENARIOS: tuple[str, ...] = tuple(GROUPS)

#: The paper's counts (section IV): what :func:`load` must return.
COUNTS: dict[str, int] = {
    "HouseWorld1": 200,
    "HouseWorld2": 200,
    "ChipsChallenge": 300,
    "Overcooked": 300,
    "Rover": 300,
    "Wall": 300,
}


@dataclass(frozen=True)
class Case:
    """One test case; ``task`` is the :class:`~autotamp_envs.scenario.Task` an env runs.

    ``id`` is stable (``"ChipsChallenge/i1/t01/p07/s3"``: instance, task,
    paraphrase and start draw, all counted from 1); ``index`` is the position
    in :func:`load`'s list, what ``reset(options={"case": index})`` takes.
    ``instance`` is the 0-based instance index (as ``Task.instance`` and the
    envs' ``instance=`` keyword), ``instance_name`` its name.
    ``time_limit`` is the stored hard limit (``None`` without one);
    ``limit_info`` says where it came from (reference duration at 0.8 vmax,
    the source's limit, which reference plan gave the duration).
    """

    id: str
    scenario: str
    index: int
    instance: int
    instance_name: str
    task_number: int
    paraphrase: int
    draw: int
    instruction: str
    base_instruction: str
    reference_stl: str
    starts: tuple[Point, ...]
    goals: tuple[Point, ...] | None
    goal_regions: tuple[str, ...] | None
    time_limit: float | None
    limit_info: dict[str, Any] | None
    task: Task


def _points(raw: Sequence[Sequence[float]] | None) -> tuple[Point, ...] | None:
    if raw is None:
        return None
    return tuple((float(p[0]), float(p[1])) for p in raw)


@cache
def _cases(scenario: str) -> tuple[Case, ...]:
    if scenario not in GROUPS:
        raise ValueError(f"unknown scenario {scenario!r}; scenarios: {', '.join(SCENARIOS)}")
    from autotamp_envs import get_scenario

    sc = get_scenario(scenario)
    group = load_data(DATA_FILE)["groups"][GROUPS[scenario]]
    tasks = {t["task"]: t for t in group["tasks"]}
    out: list[Case] = []
    for index, raw in enumerate(group["cases"]):
        t = tasks[raw["task"]]
        inst = sc.instances[raw["instance"]]
        limit = raw.get("limits", {}).get(scenario)
        time_limit = None if limit is None else float(limit["time_limit"])
        cid = f"{scenario}/{raw['key']}"
        instruction = t["paraphrases"][raw["paraphrase"] - 1]
        formula = t["reference_stl"][inst.name]
        starts = _points(raw["starts"]) or ()
        goals = _points(raw.get("goals"))
        task = Task(
            instruction=instruction,
            formula=formula,
            starts=starts,
            instance=raw["instance"],
            goals=goals,
            goal_regions=inst.goal_regions,
            time_limit=time_limit,
            case=index,
            extra={"id": cid},
        )
        out.append(
            Case(
                id=cid,
                scenario=scenario,
                index=index,
                instance=raw["instance"],
                instance_name=inst.name,
                task_number=raw["task"],
                paraphrase=raw["paraphrase"],
                draw=raw["draw"],
                instruction=instruction,
                base_instruction=t["base_instruction"],
                reference_stl=formula,
                starts=starts,
                goals=goals,
                goal_regions=inst.goal_regions,
                time_limit=time_limit,
                limit_info=None if limit is None else dict(limit),
                task=task,
            )
        )
    return tuple(out)


def load(scenario: str) -> list[Case]:
    """The cases of one scenario, in index order (a fresh list; the cases are immutable)."""
    return list(_cases(scenario))


@cache
def _ids(scenario: str) -> dict[str, int]:
    return {c.id: c.index for c in _cases(scenario)}


def get(case: str) -> Case:
    """The case with this id, in any scenario (the id starts with the scenario's name)."""
    scenario = case.split("/", 1)[0]
    if scenario not in GROUPS:
        raise ValueError(
            f"no dataset case {case!r}: an id starts with a scenario name "
            f"({', '.join(SCENARIOS)}), e.g. 'Wall/i1/t01/p01/s1'"
        )
    return case_for(scenario, case)


def case_for(scenario: str, key: int | str) -> Case:
    """A case of ``scenario`` by index (``int`` or digits) or by id; ``ValueError`` otherwise.

    This is what ``reset(options={"case": key})`` calls.
    """
    cases = _cases(scenario)
    if isinstance(key, str) and not key.strip().isdigit():
        idx = _ids(scenario).get(key.strip())
        if idx is None:
            raise ValueError(
                f"{scenario} has no dataset case {key!r}; ids look like "
                f"{cases[0].id!r} (instance, task, paraphrase, start draw, from 1)"
            )
        return cases[idx]
    try:
        if isinstance(key, bool):
            raise TypeError
        idx = int(key)
    except (TypeError, ValueError):
        raise ValueError(
            f"a dataset case is an index 0..{len(cases) - 1} or an id, got {key!r}"
        ) from None
    if not 0 <= idx < len(cases):
        raise ValueError(f"{scenario} has dataset cases 0..{len(cases) - 1}, got {key!r}")
    return cases[idx]


def counts() -> dict[str, int]:
    """Number of cases per scenario."""
    return {name: len(_cases(name)) for name in SCENARIOS}


def total() -> int:
    """Number of distinct cases: 1,400 (HouseWorld1 and HouseWorld2 share their 200)."""
    seen: dict[str, int] = {}
    for name in SCENARIOS:
        seen[GROUPS[name]] = len(_cases(name))
    return sum(seen.values())


# --- command line -----------------------------------------------------------------


def _limit_text(case: Case) -> str:
    if case.time_limit is None:
        return "none (no hard limit)"
    info = case.limit_info or {}
    parts = []
    if info.get("reference_duration") is not None:
        parts.append(
            f"reference plan ({info.get('reference', '?')}) lasts "
            f"{info['reference_duration']:g} s at 0.8 vmax"
        )
    if info.get("source_limit") is not None:
        parts.append(f"source limit {info['source_limit']:g} s")
    tail = f" ({'; '.join(parts)}; the larger is kept)" if parts else ""
    return f"{case.time_limit:g} s{tail}"


def describe_case(case: Case) -> str:
    """The text ``autotamp dataset --case ID`` prints."""

    def pts(ps: Sequence[Point] | None) -> str:
        return "none" if ps is None else ", ".join(f"({p[0]:g}, {p[1]:g})" for p in ps)

    lines = [
        f"case {case.id} (index {case.index} of {case.scenario})",
        f"instance: {case.instance_name}; task {case.task_number}, paraphrase "
        f"{case.paraphrase}, start draw {case.draw}",
        f"instruction: {case.instruction}",
        f"base instruction: {case.base_instruction}",
        f"reference STL: {case.reference_stl}",
        f"starts: {pts(case.starts)}",
        f"goals: {pts(case.goals)}",
    ]
    if case.goal_regions is not None:
        lines.append("goal regions: " + ", ".join(case.goal_regions))
    lines.append(f"time limit: {_limit_text(case)}")
    return "\n".join(lines)


def _table() -> str:
    rows = [("scenario", "cases", "time limits (s)")]
    for name in SCENARIOS:
        cases = _cases(name)
        limits = [c.time_limit for c in cases if c.time_limit is not None]
        text = "none" if not limits else f"{min(limits):g} to {max(limits):g}"
        rows.append((name, str(len(cases)), text))
    rows.append(("total", str(total()), "distinct cases (HouseWorld1 and 2 share theirs)"))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b:>{w1}}  {c}".rstrip() for a, b, c in rows)


def main(argv: Sequence[str] | None = None) -> int:
    """``autotamp dataset``: counts per scenario, one case (``--case ID``), or regeneration."""
    parser = argparse.ArgumentParser(
        prog="autotamp dataset",
        description="The benchmark's test cases (docs/dataset.md). Without options: the "
        "number of cases per scenario.",
    )
    parser.add_argument(
        "--case", metavar="ID", help="show one case (an id, e.g. Wall/i1/t01/p01/s1)"
    )
    parser.add_argument(
        "--scenario", choices=SCENARIOS, help="with --ids: list this scenario's case ids"
    )
    parser.add_argument("--ids", action="store_true", help="list case ids (index and id)")
    parser.add_argument(
        "--build",
        action="store_true",
        help="regenerate data/dataset.json (draws and time limits; slow: plans every case)",
    )
    parser.add_argument(
        "--sweep",
        action="store_true",
        help="plan every case's reference STL and execute it in its environment (slow)",
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes for --build/--sweep")
    parser.add_argument("--out", help="--sweep: write one JSON line per case here")
    parser.add_argument(
        "--cache", help="--build: JSON-lines file of reference durations to reuse and extend"
    )
    parser.add_argument(
        "--limit", type=int, help="--sweep: at most this many cases per scenario (spread out)"
    )
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--"]:  # `autotamp dataset -- --case ID` (see agents/cli.py)
        argv = argv[1:]
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.build or args.sweep:
        from autotamp_envs import dataset_build

        if args.build:
            dataset_build.build(jobs=args.jobs, cache=args.cache)
            return 0
        scenarios = [args.scenario] if args.scenario else list(SCENARIOS)
        return dataset_build.sweep(scenarios, jobs=args.jobs, out=args.out, limit=args.limit)
    if args.case:
        try:
            case = get(args.case)
        except ValueError as exc:
            print(f"autotamp dataset: {exc}", file=sys.stderr)
            return 2
        print(describe_case(case))
        return 0
    if args.ids:
        for name in [args.scenario] if args.scenario else SCENARIOS:
            for c in _cases(name):
                print(f"{c.index}\t{c.id}")
        return 0
    print(_table())
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
