"""Bad reset options are a clear ValueError, and a failed reset or step leaves the env usable."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import autotamp_envs


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ("case=3", "must be a dict"),
        (["case", 3], "must be a dict"),
        ({"case": 1.5}, "an integer"),
        ({"case": 2.0}, "an integer"),
        ({"case": True}, "an integer"),
        ({"case": [3]}, "an integer"),
        ({"case": 10_000}, "dataset cases 0.."),
        ({"case": "Wall/nope"}, "no dataset case"),
    ],
)
def test_bad_reset_options_are_value_errors(options, message: str) -> None:
    env = autotamp_envs.parallel_env("Wall")
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)


def test_integer_case_types_are_accepted() -> None:
    env = autotamp_envs.parallel_env("Wall")
    env.reset(options={"case": np.int64(3)})
    assert env.task.case == 3
    env.reset(options={"case": "3"})
    assert env.task.case == 3


def test_failed_reset_keeps_the_episode_in_progress() -> None:
    env = autotamp_envs.parallel_env("HouseWorld1", control="velocity")
    env.reset(seed=0)
    env.step({"agent_0": np.array([0.1, 0.0])})
    task = env.task
    with pytest.raises(ValueError):
        env.reset(options={"case": 1.5})
    assert env.task is task
    *_, infos = env.step({"agent_0": np.array([0.1, 0.0])})
    assert infos["agent_0"]["time"] == pytest.approx(2 * env.step_dt)


@pytest.mark.parametrize("control", ["waypoints", "velocity"])
def test_gym_make_env_after_a_failed_first_reset(control: str) -> None:
    env = gym.make("autotamp/HouseWorld1-v0", control=control)  # with the passive checker
    with pytest.raises(ValueError, match="must be a dict"):
        env.reset(options="case=3")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    out = env.step(env.action_space.sample())
    assert len(out) == 5


def test_gym_make_env_after_a_failed_reset_and_step() -> None:
    env = gym.make("autotamp/HouseWorld1-v0", control="velocity")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="an integer"):
        env.reset(options={"case": 1.5})
    with pytest.raises(ValueError, match="not finite"):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))
    _, reward, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
    assert np.isfinite(reward) and not terminated and not truncated
