"""Ids and constructors come from the one table in autotamp_envs."""

from __future__ import annotations

import gymnasium as gym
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


@pytest.mark.parametrize("name", SINGLE)
def test_gym_make_single_agent_ids(name: str) -> None:
    env = gym.make(f"autotamp/{name}-v0")
    assert isinstance(env.unwrapped, AutoTAMPEnv)
    assert env.unwrapped.scenario.name == name
    obs, _info = env.reset(seed=0)
    assert obs in env.observation_space
    # The "module:id" form imports the package itself (Gymnasium 1.x has no plugins).
    env2 = gym.make(f"autotamp_envs:autotamp/{name}-v0")
    assert env2.unwrapped.scenario.name == name


@pytest.mark.parametrize("name", MULTI)
def test_multi_agent_scenarios_have_no_gym_id(name: str) -> None:
    with pytest.raises(gym.error.Error):
        gym.make(f"autotamp/{name}-v0")
    with pytest.raises(ValueError, match="parallel_env"):
        AutoTAMPEnv(name)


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
