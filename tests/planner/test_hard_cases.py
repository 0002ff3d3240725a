"""Dataset cases the planner once could not solve alone, planned and executed in the env."""

from __future__ import annotations

import pytest

import autotamp_envs
from autotamp_envs import dataset
from planners import STLPlanner

pytestmark = pytest.mark.slow

HARD = [
    "HouseWorld1/i1/t08/p01/s1",  # the kitchen twice, around a 10 s stay in the bedroom
    "HouseWorld2/i1/t10/p08/s2",  # the living room between every two rooms, under a limit
    "Overcooked/i1/t01/p04/s1",  # two robots into the one-robot-wide CookingRoom
]


@pytest.mark.parametrize("case_id", HARD)
def test_planner_alone_solves_and_the_plan_succeeds(case_id: str) -> None:
    case = dataset.get(case_id)
    env = autotamp_envs.parallel_env(case.scenario, instance=None, max_waypoints=256)
    env.reset(options={"case": case_id})
    result = STLPlanner(timeout=30).solve(env.planning_problem(case.reference_stl))
    assert result.solved, result.message
    assert "nlp" not in result.mechanism  # the search's own seed verified
    plan = dict(zip(env.agents, result.waypoints, strict=True))
    _, _, _, _, infos = env.step(plan)
    info = next(iter(infos.values()))
    assert info["success"], (info["violations"], info["task_failures"])
