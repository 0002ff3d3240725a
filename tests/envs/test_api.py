"""The official Gymnasium and PettingZoo checkers, over the whole registry, both control modes."""

from __future__ import annotations

import importlib.util
import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test
from pettingzoo.utils.conversions import parallel_to_aec

import autotamp_envs

from .helpers import ALL, SINGLE

CONTROLS = ["waypoints", "velocity"]


@pytest.fixture(autouse=True)
def _quiet():
    # The checkers warn about style (Dict observations, unnormalised Box bounds);
    # their assertions are what is tested here.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("control", CONTROLS)
@pytest.mark.parametrize("name", SINGLE)
def test_check_env(name: str, control: str) -> None:
    env = gym.make(autotamp_envs.env_id(name), control=control)
    # rendering needs pygame, an optional dependency
    check_env(env.unwrapped, skip_render_check=importlib.util.find_spec("pygame") is None)
    env.close()


@pytest.mark.parametrize("control", CONTROLS)
@pytest.mark.parametrize("name", ALL)
def test_pettingzoo_checkers(name: str, control: str) -> None:
    parallel_api_test(autotamp_envs.parallel_env(name, control=control), num_cycles=200)
    parallel_seed_test(lambda: autotamp_envs.parallel_env(name, control=control), num_cycles=50)
    api_test(parallel_to_aec(autotamp_envs.parallel_env(name, control=control)), num_cycles=200)
