"""How ``data/dataset.json`` is made, and the sweep that shows every case is solvable.

``autotamp dataset --build`` regenerates the file: it reads the instruction
files, instantiates the reference formulas below, draws every case's starts
(and HouseWorld end points) from one seed, and stores each case's time limit,
derived from a minimum-time reference plan at 0.8 vmax (paper, section IV).
``autotamp dataset --sweep`` plans every case's reference formula with the STL
planner under the stored limit and executes the plan in the environment.
docs/dataset.md explains every choice; the formulas there are these.

Kept apart from :mod:`autotamp_envs.dataset` because it needs the planner and
CasADi, which loading the cases does not.
"""

from __future__ import annotations

import gc
import itertools
import json
import math
import time
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from autotamp_envs.geometry import Box, Point, distance_to_box
from autotamp_envs.scenario import LIMIT_SPEED_FRACTION, Instance, Scenario

#: The one seed every draw comes from (each case gets its own stream of it).
SEED = 20230913
VERSION = 1

#: Group of cases -> (scenario whose geometry the group uses, instruction directory).
GROUP_SCENARIO: dict[str, tuple[str, str]] = {
    "HouseWorld": ("HouseWorld2", "houseworld"),
    "ChipsChallenge": ("ChipsChallenge", "chips_challenge"),
    "Overcooked": ("Overcooked", "overcooked"),
    "Rover": ("Rover", "rover"),
    "Wall": ("Wall", "wall"),
}
#: Scenario names of a group that have a hard time limit (stored per case).
LIMITED: dict[str, tuple[str, ...]] = {
    "HouseWorld": ("HouseWorld2",),
    "ChipsChallenge": (),
    "Overcooked": ("Overcooked",),
    "Rover": ("Rover",),
    "Wall": ("Wall",),
}
#: Part of each case's seed, so a group's draws never depend on another's.
GROUP_CODE = {"HouseWorld": 1, "ChipsChallenge": 2, "Overcooked": 3, "Rover": 4, "Wall": 5}
#: Start/goal draws per (instance, task, paraphrase).
DRAWS = {"HouseWorld": 2, "ChipsChallenge": 5, "Overcooked": 5, "Rover": 5, "Wall": 5}

#: HouseWorld instruction 9's own start and end boxes: (-1.35, -1.1) and (1.15, 1.15),
#: each +-U(0.1) per axis (scenarios.json ``starts_in_source.instruction_9``).
HW_TASK9_START: Box = (-1.45, -1.25, -1.2, -1.0)
HW_TASK9_GOAL: Box = (1.05, 1.25, 1.05, 1.25)
#: A HouseWorld start or end point this close to a room's edge (either side) is redrawn:
#: at the edge, "in the room" flips, and "end outside room X" could not hold with
#: positive robustness (the end range touches RestRoom and MasterBedroom).
HW_EDGE_CLEARANCE = 0.02

# --- reference formulas ------------------------------------------------------------
# One per base task; docs/dataset.md gives each with the reading of every ambiguous
# phrase. Region names are the scenario's; walls are the physics check's, not these.

_HW_ROOMS = (
    "Kitchen",
    "RestRoom2",
    "MasterBedroom",
    "Bedroom",
    "LivingRoom",
    "ExerciseRoom",
    "RestRoom",
    "DiningRoom",
)


def _any(names: Iterable[str]) -> str:
    names = list(names)
    if len(names) == 1:
        return f"enter({names[0]})"
    return "(" + " | ".join(f"enter({n})" for n in names) + ")"


def _hw_task10() -> str:
    """Every room; the living room before the first room and between any two rooms; ER last."""
    others = [r for r in _HW_ROOMS if r != "LivingRoom"]
    parts = [f"F enter({r})" for r in _HW_ROOMS]
    parts.append(f"(!{_any(others)} U enter(LivingRoom))")
    for a in others:
        rest = _any(r for r in others if r != a)
        hub = f"(!{rest} U enter(LivingRoom))"
        if a == "ExerciseRoom":  # the last room: after it, no room at all, or the hub again
            parts.append(f"G (enter({a}) -> (G !{rest} | {hub}))")
        else:
            parts.append(f"G (enter({a}) -> {hub})")
    parts.append(
        f"F (enter(ExerciseRoom) & G !{_any(r for r in _HW_ROOMS if r != 'ExerciseRoom')})"
    )
    return " & ".join(parts)


HOUSEWORLD_REFERENCES: dict[int, str] = {
    # green bedroom = MasterBedroom (green), then yellow bathroom = RestRoom (yellow)
    1: "F (enter(MasterBedroom) & F enter(RestRoom))",
    # yellow RestRoom, then pink Bedroom; Kitchen and DiningRoom in any order; "conclude in"
    # red RestRoom2: every visit to one of the four is followed by RestRoom2, so RestRoom2
    # is the last of the five rooms (equal to "RestRoom2, then none of the four again")
    2: "F (enter(RestRoom) & F enter(Bedroom)) & F enter(Kitchen) & F enter(DiningRoom) & "
    "G (" + _any(["RestRoom", "Bedroom", "Kitchen", "DiningRoom"]) + " -> F enter(RestRoom2))",
    3: "F (enter(MasterBedroom) & F enter(RestRoom)) & G !enter(LivingRoom)",
    # cyan room = Kitchen; "the bedroom" = Bedroom, "the restroom" = RestRoom (by name);
    # true blue = LivingRoom and ExerciseRoom, avoided throughout
    4: "F (enter(Kitchen) & F (G[0,5] enter(Bedroom) & F enter(RestRoom))) & "
    "G !enter(LivingRoom) & G !enter(ExerciseRoom)",
    # near red but not pure red: pink Bedroom and purple DiningRoom; red is not forbidden
    5: "F enter(Bedroom) & F enter(DiningRoom)",
    # every room that is neither pink nor cyan; pink and cyan are not forbidden
    6: " & ".join(f"F enter({r})" for r in _HW_ROOMS if r not in ("Bedroom", "Kitchen")),
    # bathrooms = RestRoom and RestRoom2 (also the yellow and red rooms), both required,
    # neither before Kitchen; blue rooms avoided throughout
    7: "((!enter(RestRoom) & !enter(RestRoom2)) U enter(Kitchen)) & F enter(RestRoom) & "
    "F enter(RestRoom2) & G !enter(LivingRoom) & G !enter(ExerciseRoom)",
    # blue rooms avoided from the kitchen until the 10 s stay in Bedroom begins; the way
    # back to the kitchen goes through LivingRoom (blue, named explicitly)
    8: "F (enter(Kitchen) & ((!enter(LivingRoom) & !enter(ExerciseRoom)) U "
    "(G[0,10] enter(Bedroom) & F (enter(LivingRoom) & F enter(Kitchen)))))",
    # every room; pink Bedroom only after LivingRoom
    9: " & ".join(f"F enter({r})" for r in _HW_ROOMS) + " & (!enter(Bedroom) U enter(LivingRoom))",
    10: _hw_task10(),
}


def _numbered(instance: Instance, prefix: str) -> list[str]:
    names = [r.name for r in instance.regions if r.name.startswith(prefix)]
    return sorted(names, key=lambda n: int(n[len(prefix) :]))


def reference_stl(group: str, instance: Instance, task: int) -> str:
    """The reference formula of ``task`` (from 1) on ``instance`` (infix STL)."""
    if group == "HouseWorld":
        return HOUSEWORLD_REFERENCES[task]
    if group == "ChipsChallenge":
        # every goal; door i not entered before key i was entered
        parts = [f"F enter({g})" for g in _numbered(instance, "goal")]
        parts += [f"(!enter(door{k[3:]}) U enter({k}))" for k in _numbered(instance, "key")]
        return " & ".join(parts)
    if group == "Overcooked":
        # every ingredient entered by some robot; a robot that entered one reaches the
        # CookingRoom afterwards
        ing = _numbered(instance, "ingredient")
        parts = [f"F enter({n})" for n in ing]
        parts.append(f"each_agent(G ({_any(ing)} -> F enter(CookingRoom)))")
        return " & ".join(parts)
    if group == "Rover":
        obs = _numbered(instance, "obs")
        tx = _any(_numbered(instance, "transmitter"))
        ch = _any(_numbered(instance, "charger"))
        parts = [f"F enter({n})" for n in obs]
        parts.append(f"each_agent(G ({_any(obs)} -> F[0,5] {tx}))")
        parts.append(f"each_agent(G (!{ch} -> F[0,10] {ch}))")
        return " & ".join(parts)
    if group == "Wall":
        goals = instance.goal_regions or ()
        return "F (" + " & ".join(f"enter({g}, {i})" for i, g in enumerate(goals)) + ")"
    raise ValueError(f"unknown group {group!r}")


# --- instructions ----------------------------------------------------------------


def paragraphs(relative: str) -> list[str]:
    """Blank-line separated paragraphs of ``data/instructions/<relative>``, one line each."""
    text = (
        resources.files("autotamp_envs")
        .joinpath("data", "instructions", relative)
        .read_text(encoding="utf-8")
    )
    out = []
    for block in text.replace("\r\n", "\n").split("\n\n"):
        line = " ".join(block.split())
        if line:
            out.append(line)
    return out


def instructions(group: str) -> list[tuple[int, str, list[str]]]:
    """``(task, base instruction, paraphrases)`` per task of a group.

    HouseWorld: the paper's 10 instructions per task (the first is the
    hand-written one). Chip's Challenge: the 10 published and the 10 written
    here (the base is the first published). The others: a file's first
    paragraph is the base, the 20 after it the paraphrases.
    """
    folder = GROUP_SCENARIO[group][1]
    if group == "HouseWorld":
        out = []
        for k in range(1, 11):
            p = paragraphs(f"{folder}/task{k:02d}.txt")
            out.append((k, p[0], p))
        return out
    if group == "ChipsChallenge":
        p = paragraphs(f"{folder}/task01.txt") + paragraphs(f"{folder}/task01_more.txt")
        return [(1, p[0], p)]
    p = paragraphs(f"{folder}/task01.txt")
    return [(1, p[0], p[1:])]


# --- start and goal draws -----------------------------------------------------------


def case_rng(
    group: str, instance: int, task: int, paraphrase: int, draw: int
) -> np.random.Generator:
    """The random stream of one case: the seed and the case's coordinates, nothing else."""
    return np.random.default_rng([SEED, GROUP_CODE[group], instance, task, paraphrase, draw])


def _hw_point(sc: Scenario, inst: Instance, box: Box, rng: np.random.Generator) -> Point:
    """A point of ``box`` on the 0.01 grid, clear of the walls and of every room's edge."""
    for _ in range(1000):
        p = (
            round(float(rng.uniform(box[0], box[1])), 2) + 0.0,
            round(float(rng.uniform(box[2], box[3])), 2) + 0.0,
        )
        if any(distance_to_box(o.box, p) <= 1.05 * sc.radius for o in inst.obstacles):
            continue
        if any(_edge_distance(r.box, p) < HW_EDGE_CLEARANCE for r in inst.regions):
            continue
        return p
    raise RuntimeError(f"no clear point in {box}")  # pragma: no cover


def _edge_distance(box: Box, p: Point) -> float:
    """Distance from a point to the boundary of a box (inside or outside)."""
    outside = distance_to_box(box, p)
    if outside > 0:
        return outside
    return min(p[0] - box[0], box[1] - p[0], p[1] - box[2], box[3] - p[1])


def draw_case(
    group: str, sc: Scenario, instance: int, task: int, paraphrase: int, draw: int
) -> tuple[tuple[Point, ...], tuple[Point, ...] | None]:
    """Starts (and HouseWorld end points) of one case, from its own stream."""
    rng = case_rng(group, instance, task, paraphrase, draw)
    inst = sc.instances[instance]
    if group == "HouseWorld":
        if task == 9:
            start_box, goal_box = HW_TASK9_START, HW_TASK9_GOAL
        else:  # draw 1 in the source's first start range, draw 2 in its second
            start_box, goal_box = sc.start_ranges[draw - 1], sc.goal_range
        start = _hw_point(sc, inst, start_box, rng)
        return (start,), (_hw_point(sc, inst, goal_box, rng),)
    return sc.sample_starts(inst, rng), None


# --- reference plans and time limits ------------------------------------------------------

#: Hand-made routes for HouseWorld tasks the planner's search cannot seed (a room visited
#: twice, task 8; the living room between every two rooms, task 10). Per start range
#: (draw 1, draw 2): via points after the start, ``("wait", s)`` to stay put; the goal
#: point follows. Each is verified like any plan before it is used.
_LR = {"se": (0.3, -0.3), "ne": (0.3, 0.3), "n": (0.0, 0.3), "nw": (-0.3, 0.3)}
_T10_EAST = [
    _LR["se"], (0.45, -1.0), _LR["se"],  # RestRoom2
    (1.0, 0.5), _LR["ne"],  # Bedroom
    (0.5, 1.1), _LR["n"],  # MasterBedroom
    (-0.6, 1.1), _LR["nw"],  # RestRoom
]  # fmt: skip
_T10_WEST = [
    (-1.0, -0.95), (-0.4, -0.4),  # Kitchen
    (-0.5, -1.05), (-0.4, -0.4),  # DiningRoom
]  # fmt: skip
_T10_END = [(-0.4, 0.1), (-0.95, 0.2), (-0.6, 0.65), (0.0, 0.65)]  # ExerciseRoom, then out
_T8 = [
    (-1.0, -1.0), (-0.9, -0.6), (0.55, -0.6),  # Kitchen, then below the living room
    (1.0, 0.5), ("wait", 10.1),  # Bedroom, 10 s
    (0.2, 0.0), (-1.0, -1.0),  # LivingRoom, Kitchen
]  # fmt: skip
HOUSEWORLD_ROUTES: dict[int, tuple[list[Any], list[Any]]] = {
    8: (_T8, _T8),
    10: (
        [(1.3, -0.6), *_T10_EAST, (-0.4, -0.4), *_T10_WEST, *_T10_END],
        [(-0.4, -0.3), *_T10_WEST, *_T10_EAST, *_T10_END],
    ),
}


def timed_route(start: Point, items: Sequence[Any], end: Point | None, speed: float) -> np.ndarray:
    """Waypoints along ``start``, ``items`` (points or ``("wait", s)``), ``end`` at ``speed``."""
    rows = [(float(start[0]), float(start[1]), 0.0)]
    for item in [*items, *([] if end is None else [end])]:
        x, y, t = rows[-1]
        if isinstance(item, tuple) and item and item[0] == "wait":
            rows.append((x, y, t + float(item[1])))
            continue
        d = math.hypot(item[0] - x, item[1] - y)
        if d > 1e-9:
            rows.append((float(item[0]), float(item[1]), t + d / speed))
    return np.array(rows, dtype=float)


def route_plan(
    group: str, sc: Scenario, case: dict[str, Any], speed: float
) -> list[np.ndarray] | None:
    """The hand-made reference plan of a case at ``speed``, where there is one."""
    inst = sc.instances[case["instance"]]
    starts = tuple(tuple(p) for p in case["starts"])
    goals = None if case.get("goals") is None else tuple(tuple(p) for p in case["goals"])
    if group == "HouseWorld":
        if case["task"] == 1:  # the default task's formula: the scenario's shortest path
            return sc.reference_plan(inst, starts, goals, speed)
        routes = HOUSEWORLD_ROUTES.get(case["task"])
        if routes is None:
            return None
        return [timed_route(starts[0], routes[case["draw"] - 1], goals[0], speed)]
    if inst.route is None:
        return None
    return sc.reference_plan(inst, starts, goals, speed)


def route_label(group: str, case: dict[str, Any]) -> str:
    """What :func:`route_plan` returns for a case, in words."""
    if group == "HouseWorld" and case["task"] != 1:
        return "hand-made route"
    if group == "HouseWorld":
        return "shortest path (the scenario's reference plan)"
    return "the instance's reference route"


def _trim(plans: list[np.ndarray]) -> list[np.ndarray]:
    """Drop trailing rows that only hold the position (robots hold their last waypoint)."""
    out = []
    for w in plans:
        k = len(w)
        while k > 1 and np.linalg.norm(w[k - 1, :2] - w[k - 2, :2]) < 1e-9:
            k -= 1
        out.append(np.array(w[:k], dtype=float))
    return out


def _retimed(plans: list[np.ndarray], speed: float) -> list[np.ndarray]:
    """Every moving segment at exactly ``speed``; standing still keeps its duration."""
    out = []
    for w in plans:
        rows = [w[0].copy()]
        for a, b in itertools.pairwise(w):
            d = float(np.linalg.norm(b[:2] - a[:2]))
            dt = d / speed if d > 1e-9 else float(b[2] - a[2])
            rows.append(np.array([b[0], b[1], rows[-1][2] + dt]))
        out.append(np.array(rows))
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


def _problem(sc: Scenario, case: dict[str, Any], formula: str, vmax: float, horizon: float) -> Any:
    from planners import PlanningProblem

    inst = sc.instances[case["instance"]]
    return PlanningProblem(
        formula,
        inst.region_boxes(),
        case["starts"],
        obstacles=[list(o.box) for o in inst.obstacles],
        goals=case.get("goals"),
        workspace=list(sc.workspace),
        radius=sc.radius,
        vmax=vmax,
        horizon=horizon,
    )


def reference_plans(
    group: str, case: dict[str, Any], formula: str, *, timeout: float = 20.0
) -> tuple[list[tuple[float, str, float, list[np.ndarray]]], list[str]]:
    """Verified reference plans of a case at 0.8 vmax, shortest first, and notes on misses.

    Candidates: the planner's plan for the problem at 0.8 vmax (seeds at that
    full speed), also shortened by retiming every moving segment to 0.8 vmax
    or by uniform speed-up where that still verifies; and the hand-made route
    where the case has one (with the same variants). Each is checked by the
    planner's verifier (exact robustness on a dense resampling, speed,
    clearances). Items: ``(duration, label, robustness, plans)``.
    """
    from autotamp_envs import get_scenario
    from planners import STLPlanner, verify

    sc = get_scenario(GROUP_SCENARIO[group][0])
    inst = sc.instances[case["instance"]]
    speed = LIMIT_SPEED_FRACTION * inst.vmax
    horizon = max(sc.horizon, 50.0)
    problem = _problem(sc, case, formula, speed, horizon)
    found: list[tuple[float, str, float, list[np.ndarray]]] = []
    notes: list[str] = []

    def consider(plans: list[np.ndarray], label: str) -> None:
        for variant, name in (
            (_retimed(_trim(plans), speed), "retimed"),
            (_compressed(_trim(plans), speed), "sped up"),
            (_trim(plans), ""),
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
    route = route_plan(group, sc, case, speed)
    if route is not None:
        consider(route, route_label(group, case))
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


def time_limit(
    group: str, scenario: str, case: dict[str, Any], ref: dict[str, Any]
) -> dict[str, Any]:
    """The stored limit: the reference duration rounded up to 0.01 s, or the source's if larger."""
    from autotamp_envs import get_scenario

    sc = get_scenario(scenario)
    inst = sc.instances[case["instance"]]
    derived = math.ceil(ref["reference_duration"] * 100 - 1e-9) / 100
    source = inst.time_limit
    limit = derived if source is None else max(derived, float(source))
    return {
        "time_limit": limit,
        "reference_duration": ref["reference_duration"],
        "reference": ref["reference"],
        "source_limit": None if source is None else float(source),
    }


# --- the build ---------------------------------------------------------------------


def _case_key(instance: int, task: int, paraphrase: int, draw: int) -> str:
    return f"i{instance + 1}/t{task:02d}/p{paraphrase:02d}/s{draw}"


def skeleton(group: str) -> dict[str, Any]:
    """Tasks and cases of a group with their draws, before any time limit."""
    from autotamp_envs import get_scenario

    sc = get_scenario(GROUP_SCENARIO[group][0])
    tasks = []
    cases = []
    for number, base, paras in instructions(group):
        tasks.append(
            {
                "task": number,
                "base_instruction": base,
                "paraphrases": paras,
                "reference_stl": {
                    inst.name: reference_stl(group, inst, number) for inst in sc.instances
                },
            }
        )
    for i, _inst in enumerate(sc.instances):
        for number, _base, paras in instructions(group):
            for p in range(1, len(paras) + 1):
                for d in range(1, DRAWS[group] + 1):
                    starts, goals = draw_case(group, sc, i, number, p, d)
                    row: dict[str, Any] = {
                        "key": _case_key(i, number, p, d),
                        "instance": i,
                        "task": number,
                        "paraphrase": p,
                        "draw": d,
                        "starts": [list(s) for s in starts],
                    }
                    if goals is not None:
                        row["goals"] = [list(g) for g in goals]
                    cases.append(row)
    return {"scenario": GROUP_SCENARIO[group][0], "tasks": tasks, "cases": cases}


def _limit_key(group: str, case: dict[str, Any], formula: str) -> str:
    """What a reference duration depends on (the cache key of :func:`build`)."""
    return json.dumps(
        [group, case["instance"], case["task"], case["draw"], case["starts"],
         case.get("goals"), formula, LIMIT_SPEED_FRACTION]
    )  # fmt: skip


def _limit_job(job: tuple[str, dict[str, Any], str]) -> tuple[str, dict[str, Any]]:
    group, case, formula = job
    return _limit_key(group, case, formula), reference_duration(group, case, formula)


def build(
    *,
    jobs: int = 1,
    path: str | Path | None = None,
    groups: Sequence[str] | None = None,
    cache: str | Path | None = None,
) -> Path:
    """Regenerate ``data/dataset.json`` (or ``path``): draws from the seed, limits by planning.

    ``cache``: a JSON-lines file of reference durations already computed (read,
    then appended to), so that a rerun after fixing one case redoes only what
    changed. Nothing is written while any case lacks a verified reference plan:
    those cases are listed and a ``RuntimeError`` raised.
    """
    from autotamp_envs import get_scenario

    out_path = Path(path) if path is not None else _data_path()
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
            "(autotamp_envs/dataset_build.py) from one seed; docs/dataset.md explains every "
            "field, the reference formulas and the time limits. Do not edit by hand."
        ),
        "version": VERSION,
        "seed": SEED,
        "groups": {},
    }
    errors: list[str] = []
    for group in groups or list(GROUP_SCENARIO):
        t0 = time.perf_counter()
        sk = skeleton(group)
        formulas = {t["task"]: t["reference_stl"] for t in sk["tasks"]}
        sc = get_scenario(sk["scenario"])
        keys: dict[str, str] = {}
        todo = []
        if LIMITED[group]:
            for c in sk["cases"]:
                formula = formulas[c["task"]][sc.instances[c["instance"]].name]
                keys[c["key"]] = k = _limit_key(group, c, formula)
                if k not in known:
                    todo.append((group, c, formula))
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
            for scenario in LIMITED[group]:
                ref = known[keys[c["key"]]]
                if "error" in ref:
                    errors.append(f"{group} {c['key']}: {ref['error']}")
                    continue
                limits[scenario] = time_limit(group, scenario, c, ref)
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
    _write(data, out_path)
    print(f"wrote {out_path}")
    return out_path


def _map(fn: Any, items: list[Any], jobs: int) -> Iterator[Any]:
    """``map`` in ``jobs`` worker processes (in order), or in this process for one job."""
    if jobs <= 1 or len(items) <= 1:
        yield from map(fn, items)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        yield from pool.map(fn, items, chunksize=1)


def _data_path() -> Path:
    return Path(str(resources.files("autotamp_envs").joinpath("data", "dataset.json")))


def _write(data: dict[str, Any], path: Path) -> None:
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


# --- the sweep ----------------------------------------------------------------------

_PLANNER: Any = None
_SHAPE: list[Any] = [None]


def solve_case(scenario: str, case_id: str, *, timeout: float = 30.0) -> dict[str, Any]:
    """Plan one case's reference STL under its limit and execute the plan in its env.

    The planner runs first on its own; only if it finds no plan are the case's
    reference plans (its hand-made route, then the plan behind its limit) handed
    to ``STLPlanner.refine`` as seeds, and the row says so (``seeded``, ``seed``).
    """
    global _PLANNER
    from autotamp_envs import dataset, get_scenario
    from autotamp_envs.env import AutoTAMPParallelEnv
    from planners import STLPlanner

    case = dataset.case_for(scenario, case_id)
    shape = (scenario, case.instance, case.task_number)
    if _PLANNER is None or _PLANNER.timeout != timeout or shape != _SHAPE[0]:
        # Built NLPs are cached per formula and grid; a long formula's take gigabytes
        # (HouseWorld task 10), so the cache is kept only while the task stays the same.
        from planners.planning.nlp import clear_cache

        clear_cache()
        gc.collect()
        _PLANNER = STLPlanner(seed=0, timeout=timeout)
        _SHAPE[0] = shape
    sc = get_scenario(scenario)
    problem = sc.planning_problem(case.reference_stl, case.task)
    t0 = time.perf_counter()
    result = _PLANNER.solve(problem)
    row: dict[str, Any] = {
        "id": case.id,
        "status": result.status,
        "robustness": round(float(result.robustness), 5),
        "mechanism": result.mechanism,
        "seeded": False,
    }
    if not result.solved:
        seeded, source = _seeded(scenario, case, problem)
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


def _seeded(scenario: str, case: Any, problem: Any) -> tuple[Any, str]:
    """``STLPlanner.refine`` from the case's reference plans: its route, then the fastest.

    The hand-made route (at 0.8 vmax) is tried first, being cheap; then the
    plan that defined the stored limit (recomputed: the planner at 0.8 vmax and
    the routes, shortest first). ``None`` where the case has neither.
    """
    from autotamp_envs import dataset, get_scenario

    group = dataset.GROUPS[scenario]
    sc = get_scenario(scenario)
    inst = sc.instances[case.instance]
    raw = {
        "key": case.id,
        "instance": case.instance,
        "task": case.task_number,
        "draw": case.draw,
        "starts": [list(s) for s in case.starts],
        "goals": None if case.goals is None else [list(g) for g in case.goals],
    }
    out, label = None, ""
    route = route_plan(group, sc, raw, LIMIT_SPEED_FRACTION * inst.vmax)
    if route is not None:
        out, label = _PLANNER.refine(problem, route), route_label(group, raw)
        if out.solved:
            return out, label
    found, _notes = reference_plans(group, raw, case.reference_stl)
    for _duration_s, name, _rho, plans in found[:2]:
        out, label = _PLANNER.refine(problem, plans), f"reference plan ({name})"
        if out.solved:
            return out, label
    return out, label


def _sweep_job(job: tuple[str, str, float]) -> dict[str, Any]:
    scenario, case_id, timeout = job
    try:
        return {"scenario": scenario, **solve_case(scenario, case_id, timeout=timeout)}
    except Exception as exc:  # a crash is a finding of the sweep, reported per case
        return {"scenario": scenario, "id": case_id, "status": "error", "error": repr(exc),
                "success": False, "seeded": False, "solve_time": 0.0}  # fmt: skip


def sweep(
    scenarios: Sequence[str],
    *,
    jobs: int = 1,
    out: str | None = None,
    limit: int | None = None,
    timeout: float = 30.0,
) -> int:
    """Plan and execute every case (or ``limit`` spread-out cases) per scenario; print figures.

    Returns 0 when every case succeeded, 1 otherwise (the failures are printed).
    """
    from autotamp_envs import dataset

    jobs_list = []
    for name in scenarios:
        cases = dataset.load(name)
        if limit is not None and limit < len(cases):
            picks = np.linspace(0, len(cases) - 1, limit).round().astype(int)
            cases = [cases[int(k)] for k in sorted(set(picks.tolist()))]
        jobs_list += [(name, c.id, timeout) for c in cases]
    rows: list[dict[str, Any]] = []
    if out and Path(out).exists():  # resume: keep the rows of an earlier run
        wanted = {j[1] for j in jobs_list}
        for line in Path(out).read_text(encoding="utf-8").splitlines():
            if line.strip():
                row = json.loads(line)
                if row["id"] in wanted and row.get("status") != "error":
                    rows.append(row)
        done = {r["id"] for r in rows}
        jobs_list = [j for j in jobs_list if j[1] not in done]
    sink = open(out, "a", encoding="utf-8") if out else None  # noqa: SIM115
    t0 = time.perf_counter()
    try:
        for row in _map(_sweep_job, jobs_list, jobs):
            rows.append(row)
            if sink is not None:
                sink.write(json.dumps(row) + "\n")
                sink.flush()
            if not row["success"]:
                print(f"FAILED {row['id']}: {row}", flush=True)
    finally:
        if sink is not None:
            sink.close()
    print(summary(rows, time.perf_counter() - t0))
    return 0 if all(r["success"] for r in rows) else 1


def summary(rows: list[dict[str, Any]], wall: float | None = None) -> str:
    """A table of sweep figures per scenario (what docs/dataset.md records)."""
    lines = ["scenario        cases  planner alone  with ref. seed  env success  "
             "median s  max s  total s"]  # fmt: skip
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    for name in names:
        rs = [r for r in rows if r["scenario"] == name]
        alone = sum(1 for r in rs if r["status"] == "solved" and not r["seeded"])
        seeded = sum(1 for r in rs if r["status"] == "solved" and r["seeded"])
        ok = sum(1 for r in rs if r["success"])
        times = np.array([r["solve_time"] for r in rs])
        lines.append(
            f"{name:<15} {len(rs):>5}  {alone:>13}  {seeded:>14}  {ok:>11}  "
            f"{np.median(times):>8.2f}  {times.max():>5.1f}  {times.sum():>7.0f}"
        )
    if wall is not None:
        lines.append(f"wall clock {wall:.0f} s")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    import sys

    from autotamp_envs.dataset import main

    raise SystemExit(main(["--build", *sys.argv[1:]]))
