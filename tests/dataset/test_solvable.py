"""A sample of cases per scenario: the reference is planned and the plan succeeds in the env.

The full sweep over all 1,400 cases is ``autotamp dataset --sweep`` (figures in
docs/dataset.md); this sample keeps CI short.
"""

from __future__ import annotations

import numpy as np
import pytest

import autotamp_envs
from autotamp.eval.sweep import solve_case
from autotamp_envs import dataset
from tests.budget import SAFETY_TIMEOUT, WORK

#: (scenario, case id): quick ones, spread over instances, tasks and start ranges.
SAMPLE = [
    ("HouseWorld1", "HouseWorld1/i1/t02/p05/s1"),
    ("HouseWorld1", "HouseWorld1/i1/t07/p03/s2"),
    ("HouseWorld2", "HouseWorld2/i1/t04/p02/s1"),
    ("HouseWorld2", "HouseWorld2/i1/t06/p08/s2"),
    ("HouseWorld2", "HouseWorld2/i1/t09/p06/s2"),
    ("ChipsChallenge", "ChipsChallenge/i1/t01/p02/s4"),
    ("ChipsChallenge", "ChipsChallenge/i2/t01/p11/s2"),
    ("Overcooked", "Overcooked/i1/t01/p15/s3"),
    ("Overcooked", "Overcooked/i3/t01/p04/s1"),
    pytest.param(
        "Rover",
        "Rover/i1/t01/p08/s2",
        marks=pytest.mark.xfail(
            strict=True,
            reason="known regression (docs/planner.md, 'Known regressions'): the planner no "
            "longer finds this case's plan on its own since recurrences are scheduled",
        ),
    ),
    ("Rover", "Rover/i3/t01/p17/s5"),
    ("Wall", "Wall/i2/t01/p09/s4"),
    ("Wall", "Wall/i3/t01/p20/s1"),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "case_id"), SAMPLE)
def test_reference_is_planned_and_succeeds(name: str, case_id: str) -> None:
    row = solve_case(name, case_id, timeout=SAFETY_TIMEOUT, max_expansions=WORK["max_expansions"])
    assert row["status"] == "solved" and not row["seeded"], row
    assert row["robustness"] > 0
    assert row["success"], row
    assert row["env_robustness"] > 0


@pytest.mark.parametrize(
    "case_id", [f"HouseWorld2/i1/t{t:02d}/p01/s{d}" for t in (8, 10) for d in (1, 2)]
)
def test_hand_made_routes_of_tasks_8_and_10_succeed(case_id: str) -> None:
    """The two tasks the planner's search cannot seed are satisfiable: their routes succeed."""
    case = dataset.get(case_id)
    sc = autotamp_envs.get_scenario("HouseWorld2")
    hand = sc.case_reference_plan(
        0, case.task_number, case.draw, case.starts, case.goals, sc.instances[0].vmax
    )  # at full speed
    assert hand is not None and hand[1] == "hand-made route"
    (plan,) = hand[0]
    env = autotamp_envs.parallel_env("HouseWorld2")
    env.reset(options={"case": case_id})
    *_, infos = env.step({"agent_0": plan})
    assert infos["agent_0"]["success"], infos["agent_0"]["violations"]
    assert infos["agent_0"]["robustness"] > 0


@pytest.mark.parametrize("name", autotamp_envs.scenario_names("fixed"))
def test_reset_by_index_and_by_id(name: str) -> None:
    env = autotamp_envs.parallel_env(name)
    case = dataset.load(name)[7]
    obs, infos = env.reset(options={"case": 7})
    assert env.task == case.task and env.task.formula == case.reference_stl
    assert infos["agent_0"]["case"] == 7
    assert infos["agent_0"]["time_limit"] == case.time_limit
    text = obs["agent_0"]["text"]
    assert case.instruction in text and case.reference_stl not in text
    assert env.instance.name == case.instance_name
    obs2, _ = env.reset(options={"case": case.id})
    assert env.task == case.task and obs2["agent_0"]["text"] == text
    assert np.allclose(obs2["agent_0"]["positions"], case.starts)
    with pytest.raises(ValueError, match="no dataset case"):
        env.reset(options={"case": f"{name}/i9/t01/p01/s1"})
    with pytest.raises(ValueError, match="dataset cases 0"):
        env.reset(options={"case": len(dataset.load(name))})


def test_gymnasium_reset_by_id() -> None:
    import gymnasium as gym

    env = gym.make("autotamp/HouseWorld2-v0")
    case = dataset.load("HouseWorld2")[42]
    obs, info = env.reset(options={"case": case.id})
    assert info["case"] == 42 and info["time_limit"] == case.time_limit
    assert f"Time limit: {case.time_limit:g} s" in obs["text"]
    env.close()
