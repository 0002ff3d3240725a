"""A work budget (``max_expansions``) makes the planner's answer independent of the clock."""

from __future__ import annotations

import math
import multiprocessing
import sys

import numpy as np
import pytest

from autotamp_envs import dataset, get_scenario
from planners import PlanningProblem, STLPlanner
from planners.planning import seeding
from planners.planning.nlp import clear_cache
from planners.planning.reading import read_task
from tests.budget import SAFETY_TIMEOUT, WORK

#: Planner-heavy: two robots through the space-time conflict search, then (``polish``) an
#: NLP that runs to its iteration limit (``max_iter``: seconds of IPOPT on a loaded machine).
CASE = "Wall/i3/t01/p20/s1"


def _spin() -> None:
    while True:
        pass


def _problem(case_id: str):
    case = dataset.get(case_id)
    return get_scenario(case_id.split("/")[0]).planning_problem(case.reference_stl, case.task)


def _plan(problem):
    clear_cache()  # both runs build their NLPs: the builds' timing is part of what may vary
    return STLPlanner(seed=0, timeout=SAFETY_TIMEOUT, polish=True, max_iter=60, **WORK).solve(
        problem
    )


@pytest.mark.slow
def test_same_plan_on_an_idle_and_a_loaded_machine() -> None:
    problem = _problem(CASE)
    idle = _plan(problem)
    context = multiprocessing.get_context("fork" if sys.platform == "linux" else "spawn")
    busy = [context.Process(target=_spin, daemon=True) for _ in range(2)]
    for proc in busy:
        proc.start()
    try:
        loaded = _plan(problem)
        assert all(proc.is_alive() for proc in busy)  # the load lasted the whole run
    finally:
        for proc in busy:
            proc.terminate()
            proc.join()
    assert idle.status == loaded.status == "solved", (idle.message, loaded.message)
    assert loaded.robustness == idle.robustness
    assert loaded.mechanism == idle.mechanism and "nlp" in idle.mechanism
    assert len(loaded.waypoints) == len(idle.waypoints) == problem.n_agents
    for a, b in zip(idle.waypoints, loaded.waypoints, strict=True):
        assert np.array_equal(a, b)
    for key in ("search_evaluations", "nlp_solves", "nlp_iterations"):
        assert loaded.stats[key] == idle.stats[key], key


def _search_evaluations(max_expansions: int | None) -> int:
    """States the search evaluates (the root included) on three rooms in any order."""
    ws, rooms = [0.0, 10.0, 0.0, 10.0], {"A": [7, 9, 7, 9], "B": [1, 3, 7, 9], "C": [4, 6, 4, 6]}
    problem = PlanningProblem(
        "F enter(A) & F enter(B) & F enter(C)", rooms, [(1, 1)], workspace=ws, horizon=40
    )
    builder = seeding.SeedBuilder(
        problem, read_task(problem.formula, 1), clearance=0.3, speed=0.9, avoid_margin=0.2
    )
    calls = []
    evaluate = builder.evaluate
    builder.evaluate = lambda state, source: calls.append(state) or evaluate(state, source)
    found = seeding.beam_search(
        builder,
        width=4,
        max_depth=6,
        deadline=math.inf,
        max_solutions=100,
        max_expansions=max_expansions,
    )
    assert list(found)
    return len(calls)


def test_the_budget_bounds_the_search() -> None:
    # the root and the few complete candidates (a fixed number, judged before the first
    # level) are not expansions; each unit of budget is one more evaluated child state
    fixed = _search_evaluations(1) - 1
    assert 1 <= fixed <= 3
    assert _search_evaluations(2) == fixed + 2
    assert _search_evaluations(5) == fixed + 5
    unbounded = _search_evaluations(None)
    assert unbounded > 1 + 5
    assert _search_evaluations(10**6) == unbounded  # a budget above the need changes nothing


@pytest.mark.parametrize("bad", [0, -3, 2.5, "many"])
def test_a_bad_budget_is_refused(bad) -> None:
    with pytest.raises(ValueError, match="max_expansions must be a positive integer"):
        STLPlanner(max_expansions=bad)
