"""The package data: the facts as shipped, this project's instances, and their consistency."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

import autotamp_envs
from autotamp_envs.routes import boxes_overlap, distance_to_box
from autotamp_envs.scenario import load_data
from planners.stl import parse

from .helpers import ALL, INSTANCES

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data" / "scenarios.json"


@pytest.mark.skipif(not SHARED.exists(), reason="the shared facts file is not beside this checkout")
def test_scenarios_json_is_the_shared_facts_unchanged() -> None:
    assert load_data("scenarios.json") == json.loads(SHARED.read_text())


def test_instance_counts_and_new_ones_are_marked() -> None:
    counts = {n: len(autotamp_envs.get_scenario(n).instances) for n in ALL}
    assert counts == {
        "HouseWorld1": 1,
        "HouseWorld2": 1,
        "ChipsChallenge": 3,
        "Overcooked": 3,
        "Rover": 3,
        "Wall": 3,
    }
    for name in ("Overcooked", "Rover", "Wall"):
        insts = autotamp_envs.get_scenario(name).instances
        # the source gives one (Overcooked) or two (Rover, Wall) instances; the rest are new
        assert [i.new for i in insts] == (
            [False] + [True] * 2 if name == "Overcooked" else [False, False, True]
        )
        assert all("new" in i.source for i in insts if i.new)


@pytest.mark.parametrize(("name", "instance"), INSTANCES)
def test_instance_geometry_is_consistent(name: str, instance: int) -> None:
    sc = autotamp_envs.get_scenario(name)
    inst = sc.instances[instance]
    assert len(inst.starts) == sc.n_agents
    assert sc.starts_clear(inst, inst.starts)
    x0, x1, y0, y1 = sc.workspace
    names = [r.name for r in inst.regions]
    assert len(set(names)) == len(names)
    for r in inst.regions:
        assert x0 <= r.box[0] < r.box[1] <= x1 and y0 <= r.box[2] < r.box[3] <= y1, r.name
    _instruction, formula = sc.default_spec(inst)
    parsed = parse(formula, inst.region_boxes(), n_agents=sc.n_agents)
    assert parsed.regions() <= set(names)
    for region in parsed.regions():  # every region the task needs can hold a robot
        box = inst.region(region).box
        assert not any(
            o.kind == "inadmissible" and boxes_overlap(o.box, box) for o in inst.obstacles
        )
    if inst.goal_regions is not None:
        assert set(inst.goal_regions) <= set(names)
    if inst.route is not None:
        for via in inst.route:
            for p in via:
                assert all(distance_to_box(o.box, p) > sc.radius for o in inst.obstacles), p


def test_default_task_draws_are_clear_and_rounded() -> None:
    rng = np.random.default_rng(0)
    for name in ALL:
        sc = autotamp_envs.get_scenario(name)
        for k, inst in enumerate(sc.instances):
            for _ in range(20):
                task = sc.default_task(k, rng)
                assert sc.starts_clear(inst, task.starts)
                assert all(round(v, 2) == v for p in task.starts for v in p)
                if sc.hard_time_limit:
                    assert task.time_limit and task.time_limit <= sc.horizon


@pytest.mark.skipif(
    importlib.util.find_spec("planners.planning") is None,
    reason="the planner's PlanningProblem is not available yet",
)
@pytest.mark.parametrize("name", ALL)
def test_planning_problem_carries_the_geometry(name: str) -> None:
    env = autotamp_envs.parallel_env(name)
    env.reset(seed=0)
    problem = env.planning_problem(env.task.formula)
    assert problem.radius == env.scenario.radius and problem.vmax == env.instance.vmax
    assert len(problem.obstacles) == len(env.instance.obstacles)
    np.testing.assert_allclose(problem.starts, env.task.starts)
    assert problem.horizon == env.scenario.plan_horizon(env.task)
    assert (problem.goals is None) == (env.task.goals is None)
