"""The benchmark's 1,400 test cases: instruction, reference STL, starts, goals, time limit.

The cases are data (``data/dataset.json``), generated once from one seed by
:mod:`autotamp_envs.dataset.build` and committed, so every machine runs the
same benchmark and no run recomputes a time limit. This module only reads
that file; docs/dataset.md documents every reference formula and how each
ambiguous phrase was read.

>>> from autotamp_envs import dataset
>>> cases = dataset.load("Wall")            # 300 cases
>>> cases[0].id, cases[0].time_limit
('Wall/i1/t01/p01/s1', 5.0)
>>> env.reset(options={"case": "Wall/i1/t01/p01/s1"})   # or {"case": 0}

Scenarios of one dataset group (``Scenario.dataset_group``: HouseWorld1 and
HouseWorld2) share their cases. A registered scenario whose group is not in
the package's file reads its own (``Scenario.dataset_file``); without one,
and without a hard time limit (nothing to plan), its cases are built in
memory from its instruction files and start draws.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from autotamp_envs.dataset.build import skeleton
from autotamp_envs.dataset.grouping import group_scenario, groups
from autotamp_envs.registry import get_scenario, on_unregister, scenario_class, scenario_names
from autotamp_envs.routes import Point
from autotamp_envs.scenario import Scenario, Task, load_data

#: The file the built-in cases are read from (under ``autotamp_envs/data``).
DATA_FILE = "dataset.json"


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


_GROUP_DATA: dict[str, dict[str, Any]] = {}
_CASES: dict[str, tuple[Case, ...]] = {}
_IDS: dict[str, dict[str, int]] = {}


class MissingCases(ValueError):
    """A group's cases need building first; the message names the command that builds them."""


def plugin_reference(cls: type[Scenario]) -> str:
    """What ``--plugin`` takes to import the module defining ``cls``: its file for a
    top-level module (found from any folder), else its dotted name."""
    module = sys.modules.get(cls.__module__)
    where = getattr(module, "__file__", None)
    if "." not in cls.__module__ and where and cls.__module__ != "__main__":
        return str(Path(where).resolve())
    return "YOUR_MODULE" if cls.__module__ == "__main__" else cls.__module__


def build_command(cls: type[Scenario], path: Path) -> str:
    """The exact ``autotamp dataset --build`` command that writes a group's cases to ``path``."""
    plugin = "" if cls.built_in() else f" --plugin {plugin_reference(cls)}"
    return f"autotamp dataset --build{plugin} --scenario {cls.name} --path {path}"


def _own_file(group: str) -> type[Scenario] | None:
    """The group's member that names its own cases file (``dataset_file``), if one does."""
    return next(
        (scenario_class(n) for n in groups()[group] if scenario_class(n).dataset_file), None
    )


def group_data(group: str) -> dict[str, Any]:
    """The stored (or, where nothing needs planning, freshly drawn) tasks and cases of a group.

    A group that needs planning (a hard time limit) and has no stored cases is a
    :class:`MissingCases` error naming the command that builds them.
    """
    if group in _GROUP_DATA:
        return _GROUP_DATA[group]
    sc = group_scenario(group)
    cls = type(sc)
    owner = _own_file(group)
    path = owner.cases_path() if owner is not None else None
    if path is not None and not path.exists():
        if sc.hard_time_limit:
            raise MissingCases(
                f"the cases of {group} are not built yet ({path} does not exist): build them "
                f"with `{build_command(cls, path)}`"
            )
        stored: dict[str, Any] = {}
    elif path is not None:
        stored = json.loads(path.read_text(encoding="utf-8"))["groups"]
    else:
        stored = load_data(DATA_FILE)["groups"]
    if group in stored:
        data = stored[group]
    elif sc.hard_time_limit:
        if path is None:
            path = cls.own_path(f"{cls.name.lower()}_cases.json")
            tail = f", then set {cls.__name__}.dataset_file = {path.name!r}"
        else:
            tail = ""
        raise MissingCases(
            f"no stored cases for {group}: its time limits need planning; build them with "
            f"`{build_command(cls, path)}`{tail}"
        )
    else:
        data = skeleton(group)
    _GROUP_DATA[group] = data
    return data


def forget(scenario: str) -> None:
    """Drop what was read or drawn for a scenario (it was unregistered or redefined)."""
    _CASES.pop(scenario, None)
    _IDS.pop(scenario, None)
    _GROUP_DATA.clear()


on_unregister(forget)


def _cases(scenario: str) -> tuple[Case, ...]:
    if scenario in _CASES:
        return _CASES[scenario]
    sc = get_scenario(scenario)
    group = group_data(type(sc).group())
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
    _CASES[scenario] = tuple(out)
    return _CASES[scenario]


def load(scenario: str) -> list[Case]:
    """The cases of one scenario, in index order (a fresh list; the cases are immutable)."""
    return list(_cases(scenario))


def _ids(scenario: str) -> dict[str, int]:
    if scenario not in _IDS:
        _IDS[scenario] = {c.id: c.index for c in _cases(scenario)}
    return _IDS[scenario]


def get(case: str) -> Case:
    """The case with this id, in any scenario (the id starts with the scenario's name)."""
    scenario = case.split("/", 1)[0]
    if scenario not in scenario_names():
        raise ValueError(
            f"no dataset case {case!r}: an id starts with a scenario name "
            f"({', '.join(scenario_names())}), e.g. 'Wall/i1/t01/p01/s1'"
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
    return {name: len(_cases(name)) for name in scenario_names()}


def total() -> int:
    """Number of distinct cases: 1,400 (HouseWorld1 and HouseWorld2 share their 200)."""
    return sum(len(_cases(members[0])) for members in groups().values())


def _limit_text(case: Case) -> str:
    """The limit and where it came from; the paper's rule is named only where it gave it."""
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
    if not parts:
        return f"{case.time_limit:g} s"
    sc = get_scenario(case.scenario)
    paper = Scenario.time_limit(sc, sc.instances[case.instance], info.get("reference_duration"))
    if paper is None or abs(paper - case.time_limit) > 1e-9:
        rule = f"{type(sc).__name__}.time_limit, the scenario's own rule, gives this limit"
    elif len(parts) == 2:
        rule = "the larger is kept"
    else:
        rule = "rounded up to 0.01 s" if info.get("reference_duration") is not None else ""
    return f"{case.time_limit:g} s ({'; '.join(parts + ([rule] if rule else []))})"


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
