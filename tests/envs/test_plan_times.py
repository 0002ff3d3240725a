"""Plans whose times run far past the limit are refused before any simulation."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

import autotamp_envs
from autotamp_envs.plans import MAX_TIME_FACTOR, PlanError, read_plan


@pytest.mark.parametrize("end", [1e4, 1e7, 1e300])
def test_far_too_long_plans_are_refused_at_once(end):
    env = gym.make("autotamp/HouseWorld1-v0")
    env.reset(seed=0, options={"case": 0})
    x, y = env.unwrapped.task.starts[0]
    start = time.perf_counter()
    with pytest.raises(ValueError, match="far past the time limit"):
        env.step(np.array([[x, y, 0.0], [x, y, end]]))
    assert time.perf_counter() - start < 1.0  # nothing was simulated


def test_lenient_env_counts_it_as_a_failed_attempt():
    env = autotamp_envs.parallel_env("HouseWorld1", strict=False)
    env.reset(seed=0, options={"case": 0})
    x, y = env.task.starts[0]
    _, _, _, _, infos = env.step({"agent_0": np.array([[x, y, 0.0], [x, y, 1e7]])})
    info = infos["agent_0"]
    assert not info["success"]
    assert any("far past the time limit" in v for v in info["violations"])


def test_a_plan_somewhat_late_is_still_executed_and_judged():
    env = autotamp_envs.parallel_env("HouseWorld1", strict=False)
    env.reset(seed=0, options={"case": 0})
    limit = env.scenario.plan_horizon(env.task)
    x, y = env.task.starts[0]
    _, _, _, _, infos = env.step({"agent_0": np.array([[x, y, 0.0], [x, y, 2.0 * limit]])})
    assert not any("far past" in v for v in infos["agent_0"]["violations"])
    assert len(infos["agent_0"]["trajectory"]) > 1


def test_read_plan_bound():
    ok = read_plan([[0, 0, 0], [0, 0, MAX_TIME_FACTOR * 5]], "a", (0, 0), horizon=5)
    assert ok.shape == (2, 3)
    with pytest.raises(PlanError, match="far past"):
        read_plan([[0, 0, 0], [0, 0, MAX_TIME_FACTOR * 5 + 1]], "a", (0, 0), horizon=5)
