"""Recurrences planned as schedules, composed with other goals; the held-out-style generator."""

from __future__ import annotations

import pytest

from autotamp.bench.recurring_problems import generate, rtamt_available, rtamt_robustness
from planners.planning import PlanningProblem, STLPlanner, verify

ROOMS = {"a": [1, 2, 1, 2], "b": [4, 5, 1, 2], "c": [4, 5, 4, 5], "d": [1, 2, 4, 5]}


def _problem(formula: str, starts: list, horizon: float = 40.0) -> PlanningProblem:
    return PlanningProblem(
        formula, ROOMS, starts, workspace=[0, 6, 0, 6], radius=0.1, vmax=2.0, horizon=horizon
    )


@pytest.mark.parametrize(
    "formula",
    [
        # one robot, three recurrences at once: a cyclic tour
        "G[0,20] F[0,8] enter(a) & G[0,20] F[0,8] enter(b) & G[0,20] F[0,8] enter(c)",
        # a recurrence with a one-off visit, an order and a deadline
        "G[0,20] F[0,6] enter(a) & F (enter(b) & F enter(c)) & F[0,10] enter(d)",
    ],
)
def test_one_robot_serves_recurrences_with_other_goals(formula: str) -> None:
    problem = _problem(formula, [(3.0, 3.0)])
    result = STLPlanner(timeout=20).solve(problem)
    assert result.solved, result.message
    assert verify(problem, result.waypoints).ok


def test_each_agent_recurrence_with_team_visits() -> None:
    problem = _problem(
        "each_agent(G[0,16] F[0,7] enter(a)) & F enter(c) & F enter(d)",
        [(3.0, 0.5), (0.5, 3.0)],
    )
    result = STLPlanner(timeout=20).solve(problem)
    assert result.solved, result.message
    assert verify(problem, result.waypoints).ok


def test_a_single_recurrence_without_other_goals_is_one_stay() -> None:
    problem = _problem("G[0,20] F[0,5] enter(b)", [(3.0, 3.0)])
    result = STLPlanner(timeout=10).solve(problem)
    assert result.solved, result.message
    inside = [(4 < x < 5 and 1 < y < 2) for x, y, _t in result.waypoints[0]]
    # the robot goes to b once and stays (no leaving and coming back)
    assert inside.index(True) + sum(inside) == len(inside)


def test_generated_recurring_problems_hold_for_their_witness() -> None:
    problems = list(generate(6, seed=1))
    assert len(problems) == 6
    assert {p.shape for p in problems} >= {"recurrence", "recurrences of one robot"}
    for g in problems:
        assert verify(g.problem, g.witness).ok
        assert "G[" in str(g.problem.formula) and "F[0," in str(g.problem.formula)
        if rtamt_available():
            assert rtamt_robustness(g.problem, g.witness) is True
    again = list(generate(6, seed=1))
    assert [str(p.problem.formula) for p in again] == [str(p.problem.formula) for p in problems]


def test_rtamt_judge_rejects_a_plan_that_stays_home() -> None:
    if not rtamt_available():
        pytest.skip("rtamt is not installed (Python 3.12+)")
    g = next(generate(1, seed=2))
    still = [w[:1].repeat(2, axis=0) for w in g.witness]
    for w in still:
        w[1, 2] = g.problem.horizon
    assert rtamt_robustness(g.problem, still) is False
