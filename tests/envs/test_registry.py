"""Ids and constructors come from the one table in autotamp_envs."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pettingzoo
import pytest

import autotamp_envs
from autotamp_envs import AutoTAMPEnv, AutoTAMPParallelEnv

from .helpers import ALL, MULTI, SINGLE


def test_table_names_the_six_scenarios() -> None:
    assert set(ALL) == {
        "HouseWorld1",
        "HouseWorld2",
        "ChipsChallenge",
        "Overcooked",
        "Rover",
        "Wall",
    }
    assert set(SINGLE) <= set(ALL)


@pytest.mark.parametrize("name", ALL)
def test_gym_make_every_id(name: str) -> None:
    env = gym.make(f"autotamp/{name}-v0")
    assert isinstance(env.unwrapped, AutoTAMPEnv)
    assert env.unwrapped.scenario.name == name
    obs, _info = env.reset(seed=0)
    assert obs in env.observation_space
    # The "module:id" form imports the package itself (Gymnasium 1.x has no plugins).
    env2 = gym.make(f"autotamp_envs:autotamp/{name}-v0")
    assert env2.unwrapped.scenario.name == name


@pytest.mark.parametrize("name", ALL)
def test_spec_steps_match_the_envs_own_truncation(name: str) -> None:
    """The TimeLimit of the spec never cuts an episode the env would let run on."""
    env = gym.make(f"autotamp/{name}-v0", control="velocity", observation="array")
    core = env.unwrapped.core
    assert env.spec.max_episode_steps == core.max_steps
    env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        steps += 1
        done = terminated or truncated
        assert steps <= core.max_steps
    limit = core.scenario.plan_horizon(core.task)
    assert truncated and steps == math.ceil(limit / core.step_dt - 1e-9)


@pytest.mark.parametrize("name", MULTI)
def test_multi_robot_ids_are_centrally_controlled(name: str) -> None:
    env = gym.make(f"autotamp/{name}-v0", control="velocity")
    n = autotamp_envs.get_scenario(name).n_agents
    assert env.action_space.shape == (n, 2)
    env.reset(seed=0)
    *_, info = env.step(np.zeros((n, 2), np.float32))
    assert set(info) >= {"success", "robustness", "collided", "reward_terms"}
    with pytest.raises(ValueError, match="one entry per robot"):
        env.step(np.zeros((n - 1, 2), np.float32))
    plans = gym.make(f"autotamp/{name}-v0")
    assert len(plans.action_space) == n
    plans.reset(seed=0)
    *_, info = plans.step(plans.action_space.sample())
    assert len(info["trajectories"]) == n and all("agent_" in v for v in info["violations"])


@pytest.mark.parametrize("name", ALL)
def test_parallel_env_and_pettingzoo_registry(name: str) -> None:
    env = autotamp_envs.parallel_env(name, instance=0, control="velocity", max_attempts=2)
    assert isinstance(env, AutoTAMPParallelEnv)
    assert len(env.possible_agents) == autotamp_envs.get_scenario(name).n_agents
    made = pettingzoo.make("parallel", f"autotamp/{name}-v0", control="velocity")
    assert made.scenario.name == name and made.control == "velocity"
    aec = pettingzoo.make("aec", f"autotamp/{name}-v0")
    aec.reset(seed=0)
    assert aec.agent_selection == "agent_0"


def test_gym_kwargs_reach_the_env() -> None:
    env = gym.make("autotamp/ChipsChallenge-v0", instance="env3", max_attempts=3, feedback="full")
    core = env.unwrapped.core
    assert (core.instance_choice, core.max_attempts, core.feedback) == (2, 3, "full")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"control": "torque"}, "control"),
        ({"feedback": "some"}, "feedback"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"max_attempts": 0}, "max_attempts"),
        ({"instance": 7}, "instances"),
        ({"instance": "nope"}, "no instance"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        autotamp_envs.parallel_env("Wall", **kwargs)


def test_unknown_scenario_name() -> None:
    with pytest.raises(ValueError, match="unknown scenario"):
        autotamp_envs.parallel_env("Kitchen")
