"""Problems without a solution are never reported solved; malformed ones are refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.planning import STATUSES, PlanningProblem, STLPlanner
from tests.planner.checks import assert_valid

WS = [0.0, 10.0, 0.0, 10.0]
A = [7.0, 9.0, 7.0, 9.0]


def not_solved(problem: PlanningProblem, timeout: float = 3.0) -> object:
    r = STLPlanner(timeout=timeout).solve(problem)
    assert r.status in STATUSES
    assert r.status != "solved"
    assert r.message
    return r


def test_goal_inside_an_obstacle() -> None:
    p = PlanningProblem(
        "F enter(A)",
        {"A": A},
        [(1, 1)],
        goals=[(5, 5)],
        obstacles=[[4, 6, 4, 6]],
        workspace=WS,
        horizon=30,
    )
    r = not_solved(p)
    assert r.status == "infeasible"
    assert "inside obstacle" in r.message


def test_time_too_short_for_vmax() -> None:
    p = PlanningProblem(
        "F enter(A)", {"A": A}, [(1, 1)], goals=[(8, 8)], workspace=WS, vmax=1.0, horizon=5.0
    )
    r = not_solved(p)
    assert r.status == "infeasible"
    assert "in time" in r.message


def test_region_out_of_reach_in_time() -> None:
    # no goal point to prove it cheaply: the planner must search and still say no
    p = PlanningProblem("F enter(A)", {"A": A}, [(1, 1)], workspace=WS, vmax=1.0, horizon=4.0)
    r = not_solved(p)
    assert r.status in ("failed", "timeout")
    # the best plan it reports either misses A or overruns the limit, and says so
    assert r.robustness <= 0 or any("limit" in v for v in r.violations)


def test_contradictory_formula() -> None:
    p = PlanningProblem("F enter(A) & G !enter(A)", {"A": A}, [(1, 1)], workspace=WS, horizon=20)
    r = not_solved(p)
    assert r.robustness <= 0


def test_region_walled_in() -> None:
    walls = [[6.5, 9.5, 6.5, 6.7], [6.5, 9.5, 9.3, 9.5], [6.5, 6.7, 6.5, 9.5], [9.3, 9.5, 6.5, 9.5]]
    p = PlanningProblem(
        "F enter(A)", {"A": A}, [(1, 1)], obstacles=walls, workspace=WS, radius=0.1, horizon=30
    )
    not_solved(p)


def test_goals_closer_than_two_radii() -> None:
    p = PlanningProblem(
        "F enter(A)",
        {"A": A},
        [(1, 1), (3, 1)],
        goals=[(8, 8), (8.2, 8)],
        workspace=WS,
        radius=0.3,
        horizon=30,
    )
    r = not_solved(p)
    assert r.status == "infeasible"


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"formula": "F enter(Nowhere)"}, "Nowhere"),
        ({"starts": [(5.0, 5.0)], "obstacles": [[4, 6, 4, 6]]}, "inside obstacle"),
        ({"starts": [(math.nan, 1.0)]}, "non-finite"),
        ({"goals": [(1.0, 1.0), (2.0, 2.0)]}, "goal"),
        ({"vmax": -1.0}, "vmax"),
        ({"horizon": 0.0}, "horizon"),
        ({"radius": math.inf}, "radius"),
        ({"regions": {"A": [1, 0, 0, 1]}}, "x_min > x_max"),
        ({"regions": {"A": [0, 1, 0, math.nan]}}, "non-finite"),
        ({"formula": "F enter(A, 3)"}, "agent"),
        ({"starts": [(20.0, 1.0)]}, "outside the workspace"),
        ({"starts": [(1.0, 1.0), (1.1, 1.0)], "radius": 0.2}, "overlap"),
        ({"formula": "F enter(A) &"}, "expected a formula"),
    ],
)
def test_malformed_problems_raise(kwargs: dict, words: str) -> None:
    args = {"formula": "F enter(A)", "regions": {"A": A}, "starts": [(1.0, 1.0)]}
    opts = {"workspace": WS}
    for k, v in kwargs.items():
        (args if k in args else opts)[k] = v
    with pytest.raises(ValueError, match=words):
        PlanningProblem(args["formula"], args["regions"], args["starts"], **opts)


def test_unknown_planner_option() -> None:
    with pytest.raises(TypeError, match="unknown planner option"):
        STLPlanner(sharpnes=3)


def test_refine_rejects_a_malformed_plan() -> None:
    p = PlanningProblem("F enter(A)", {"A": A}, [(1, 1)], workspace=WS, horizon=20)
    with pytest.raises(ValueError, match="shape"):
        STLPlanner().refine(p, [np.zeros((3, 2))])


def test_budget_is_kept() -> None:
    p = PlanningProblem("F enter(A) & G !enter(A)", {"A": A}, [(1, 1)], workspace=WS, horizon=20)
    r = STLPlanner(timeout=0.3).solve(p)
    assert r.status in ("timeout", "failed")
    assert r.solve_time < 0.3 + 3.0  # at most one IPOPT call past the budget


TEMPLATES = [
    "F enter({a}) & F enter({b})",
    "F (enter({a}) & F enter({b}))",
    "F enter({a}) & G !enter({b})",
    "(!enter({b}) U enter({a})) & F enter({b})",
    "F G[0,2] enter({a})",
    "each_agent(F enter({a}))",
    "G (enter({a}) -> F[0,3] enter({b})) & F enter({a})",
    "F enter({a}) & G !enter({a})",
]


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(TEMPLATES), st.integers(1, 3))
def test_random_problems_never_raise_and_solved_means_valid(
    seed: int, template: str, n: int
) -> None:
    rng = np.random.default_rng(seed)

    def box(size_lo: float, size_hi: float) -> list[float]:
        c, s = rng.uniform(1, 9, 2), rng.uniform(size_lo, size_hi)
        return [c[0] - s, c[0] + s, c[1] - s, c[1] + s]

    regions = {k: box(0.4, 1.2) for k in "AB"}
    obstacles = [box(0.2, 0.8) for _ in range(int(rng.integers(0, 3)))]
    starts: list[np.ndarray] = []
    for _ in range(200):
        if len(starts) == n:
            break
        s = rng.uniform(0.5, 9.5, 2)
        clear = all(
            not (b[0] - 0.3 < s[0] < b[1] + 0.3 and b[2] - 0.3 < s[1] < b[3] + 0.3)
            for b in obstacles
        )
        if clear and all(np.linalg.norm(s - q) > 0.6 for q in starts):
            starts.append(s)
    if len(starts) < n:
        return
    p = PlanningProblem(
        template.format(a="A", b="B"),
        regions,
        starts,
        obstacles=obstacles,
        workspace=WS,
        radius=0.2,
        vmax=2.0,
        horizon=float(rng.uniform(5, 30)),
    )
    r = STLPlanner(timeout=2.0, seed=seed).solve(p)
    assert r.status in STATUSES
    if r.solved:
        assert assert_valid(p, r.waypoints) > 0
    if template.startswith("F enter({a}) & G !enter({a})"):
        assert not r.solved
