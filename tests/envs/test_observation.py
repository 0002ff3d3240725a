"""The text observation says what an LLM needs and hides the reference STL; resets reproduce."""

from __future__ import annotations

import re

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import autotamp_envs
from autotamp_envs.text import box_text, num, point_text

from .helpers import ALL, INSTANCES, reference_actions


@pytest.mark.parametrize(("name", "instance"), INSTANCES)
def test_text_describes_everything_and_hides_the_stl(name: str, instance: int) -> None:
    env = autotamp_envs.parallel_env(name, instance=instance)
    obs, _ = env.reset(seed=11)
    task, inst, sc = env.task, env.instance, env.scenario
    text = obs["agent_0"]["text"]
    assert all(o["text"] == text for o in obs.values())
    assert text in env.observation_space("agent_0")["text"]
    for r in inst.regions:
        assert f"  {r.name}: {r.color}, {r.function}, {box_text(r.box)}" in text
    for o in inst.obstacles:
        assert f"  {o.name}: {o.kind}, {box_text(o.box)}" in text
    for agent, start in zip(env.possible_agents, task.starts, strict=True):
        assert f"  {agent}: start {point_text(start)}" in text
    if task.goals is not None:
        assert f"goal: end at {point_text(task.goals[0])}" in text
    if task.goal_regions is not None:
        assert all(f"goal region: {g}" in text for g in task.goal_regions)
    assert f"vmax = {num(inst.vmax)} m/s" in text
    assert f"radius {num(sc.radius)} m" in text
    if task.time_limit is None:
        assert "Time limit: none" in text
    else:
        assert f"Time limit: {num(task.time_limit)} s (hard" in text
    assert f"Instruction: {task.instruction}" in text
    # never the reference STL, nor any piece of STL syntax
    assert task.formula not in text
    assert not re.search(r"enter\(|each_agent|F\[|G\[| U |->", text)
    assert "Feedback" not in text


@pytest.mark.parametrize("name", ALL)
def test_numeric_parts(name: str) -> None:
    env = autotamp_envs.parallel_env(name)
    obs, _ = env.reset(seed=2)
    inst, task = env.instance, env.task
    for i, agent in enumerate(env.possible_agents):
        o = obs[agent]
        assert o in env.observation_space(agent)
        assert int(o["agent"]) == i
        np.testing.assert_allclose(o["positions"], task.starts, atol=1e-6)
        k = len(inst.regions)
        np.testing.assert_allclose(o["regions"][:k], [r.box for r in inst.regions], atol=1e-6)
        assert o["region_mask"].sum() == k and not o["regions"][k:].any()
        assert o["obstacle_mask"].sum() == len(inst.obstacles)
        has_goal = task.goals is not None or task.goal_regions is not None
        assert o["goal_mask"].tolist() == [int(has_goal)] * len(task.starts)


@pytest.mark.parametrize("name", ALL)
def test_reset_is_reproducible(name: str) -> None:
    a, b = autotamp_envs.parallel_env(name), autotamp_envs.parallel_env(name)
    obs_a, info_a = a.reset(seed=42)
    obs_b, info_b = b.reset(seed=42)
    assert data_equivalence(obs_a, obs_b, exact=True) and info_a == info_b
    drawn = set()
    for seed in range(6):
        env = autotamp_envs.parallel_env(name)
        env.reset(seed=seed)
        drawn.add(env.task.starts)
    assert len(drawn) > 1  # the seed draws the start


def test_instance_none_draws_instances() -> None:
    env = autotamp_envs.parallel_env("Wall", instance=None)
    seen = set()
    for seed in range(12):
        env.reset(seed=seed)
        seen.add(env.instance.name)
        assert env.observation_space("agent_0").contains(env._observations()["agent_0"])
    assert seen == {"wall1", "wall2", "wall3"}


def test_feedback_goes_into_the_next_observation() -> None:
    env = autotamp_envs.parallel_env("Wall", max_attempts=2)
    env.reset(seed=0)
    plans = reference_actions(env, speed_fraction=2.0)  # too fast for vmax
    obs, _, terms, truncs, infos = env.step(plans)
    text = obs["agent_1"]["text"]
    assert "Feedback: attempt 1 of 2 failed." in text and "Attempts left: 1." in text
    for agent, info in infos.items():
        for v in info["violations"]:
            assert f"  {agent} {v}" in text
    assert "task part" not in text  # physical feedback only
    assert not any(terms.values()) and not any(truncs.values())
    obs, _rewards, terms, truncs, infos = env.step(plans)
    assert all(terms.values()) and infos["agent_0"]["attempt"] == 2
    assert "Feedback: attempt 2 of 2 failed." in obs["agent_0"]["text"]
    assert env.agents == []


def test_full_feedback_names_the_failed_task_parts() -> None:
    env = autotamp_envs.parallel_env("Rover", max_attempts=2, feedback="full")
    env.reset(seed=0)
    actions = reference_actions(env)
    actions["agent_2"] = actions["agent_2"][:3]  # stops before obs3 and transmitting
    obs, *_, infos = env.step(actions)
    failures = infos["agent_0"]["task_failures"]
    assert failures and any("obs3" in f for f in failures)
    text = obs["agent_0"]["text"]
    assert all(f"  task part {f}" in text for f in failures)
    assert "enter(" not in text


def test_observe_text_matches_the_observation() -> None:
    env = autotamp_envs.parallel_env("Overcooked", max_attempts=3)
    env.reset(seed=0)
    obs, *_ = env.step(
        {
            a: np.array([[*s, 0.0], [*s, 1.0]])
            for a, s in zip(env.possible_agents, env.task.starts, strict=True)
        }
    )
    assert env.observe_text() == obs["agent_0"]["text"]


def test_bad_case_is_a_clear_error() -> None:
    env = autotamp_envs.parallel_env("HouseWorld1")
    with pytest.raises((ValueError, KeyError), match="HouseWorld1"):
        env.reset(seed=0, options={"case": 10_000})
    env.reset(seed=0, options={"unrelated": 1})  # other options are ignored
