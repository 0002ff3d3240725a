"""The native vector env equals N single envs step for step and keeps Gymnasium's vector rules."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode

import autotamp_envs
from autotamp_envs.vector import VelocityVectorEnv

from .helpers import ALL

KW = {"control": "velocity", "observation": "array"}


def native(name: str, n: int, **kw: object) -> gym.vector.VectorEnv:
    return gym.make_vec(
        autotamp_envs.env_id(name), num_envs=n, vectorization_mode="vector_entry_point", **KW, **kw
    )


def sync(name: str, n: int, **kw: object) -> gym.vector.VectorEnv:
    return gym.make_vec(
        autotamp_envs.env_id(name), num_envs=n, vectorization_mode="sync", **KW, **kw
    )


def same_infos(a: dict, b: dict) -> None:
    assert set(a) == set(b), set(a) ^ set(b)
    for key in a:
        assert data_equivalence(a[key], b[key], exact=True), (key, a[key], b[key])


@pytest.mark.parametrize("name", ALL)
def test_equals_sync_vector_of_single_envs_step_for_step(name: str) -> None:
    """Random commands (collisions, auto-resets, time limits included): the same
    observations, rewards, flags and infos as a SyncVectorEnv of the gym id."""
    vec, ref = native(name, 3), sync(name, 3)
    assert isinstance(vec.unwrapped, VelocityVectorEnv)
    obs, infos = vec.reset(seed=11)
    obs_ref, infos_ref = ref.reset(seed=11)
    assert np.array_equal(obs, obs_ref)
    same_infos(infos, infos_ref)
    rng = np.random.default_rng(1)
    high = vec.single_action_space.high
    ends = 0
    for _ in range(90):
        action = (rng.uniform(-1, 1, vec.action_space.shape) * high).astype(np.float32)
        got, want = vec.step(action), ref.step(action)
        for g, w in zip(got[:4], want[:4], strict=True):
            assert np.array_equal(g, w)
        same_infos(got[4], want[4])
        ends += int(np.sum(got[2] | got[3]))
    assert ends > 0  # the run covered episode ends and the auto-resets after them
    vec.close()
    ref.close()


def test_auto_reset_is_next_step_and_spaces_are_batched() -> None:
    vec = native("Wall", 4)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vec.observation_space.shape == (4, *vec.single_observation_space.shape)
    assert vec.action_space.shape == (4, *vec.single_action_space.shape)
    obs, _ = vec.reset(seed=0)
    assert obs in vec.observation_space and obs.dtype == np.float32
    zeros = np.zeros(vec.action_space.shape, np.float32)
    steps = 0
    while True:  # standing still until the time limit truncates every episode
        obs, rewards, terms, truncs, infos = vec.step(zeros)
        steps += 1
        assert obs in vec.observation_space
        if truncs.all():
            break
    inner = vec.unwrapped
    limit = inner.scenario.plan_horizon(inner.tasks[0])  # the instance's time limit
    assert steps == round(limit / inner.step_dt) <= inner.max_episode_steps and not terms.any()
    assert infos["_trajectories"].all()  # the last step's entries, for every env
    obs, rewards, terms, truncs, infos = vec.step(zeros)  # the reset step
    assert not (terms.any() or truncs.any()) and np.all(rewards == 0)
    assert infos["_instance"].all() and np.all(infos["attempt"] == 0)
    assert np.array_equal(infos["time"], np.zeros(4))


def test_seeding_and_statistics_wrapper() -> None:
    """Same seed, same rollout; Gymnasium's vector wrappers read its episodes."""
    a, b = native("HouseWorld1", 2), native("HouseWorld1", 2)
    oa, _ = a.reset(seed=5)
    ob, _ = b.reset(seed=5)
    assert np.array_equal(oa, ob)
    oc, _ = native("HouseWorld1", 2).reset(seed=6)
    assert not np.array_equal(oa, oc)
    stats = gym.wrappers.vector.RecordEpisodeStatistics(native("Wall", 2))
    stats.reset(seed=0)
    push = np.tile(np.array([[1.0, 0.0]], np.float32), (2, 4, 1))
    for _ in range(70):
        *_, infos = stats.step(push)
        if "episode" in infos:
            break
    assert "episode" in infos and infos["episode"]["l"][infos["_episode"]].min() >= 1


def test_other_keywords_fall_back_to_sync_and_bad_actions_are_named() -> None:
    env_id = autotamp_envs.env_id("HouseWorld1")
    plain = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(plain, gym.vector.SyncVectorEnv)  # waypoints and the dict observation
    plain.close()
    vec = native("HouseWorld1", 2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match=r"env\(s\) \[1\] are not finite"):
        vec.step(np.array([[0.0, 0.0], [np.nan, 0.0]], np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        native("HouseWorld1", 0)


def test_reset_mask_resets_only_those_envs() -> None:
    vec = native("HouseWorld1", 3)
    vec.reset(seed=2)
    for _ in range(3):
        obs, *_ = vec.step(np.full(vec.action_space.shape, 0.3, np.float32))
    again, infos = vec.reset(options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(again[[0, 2]], obs[[0, 2]])  # the others go on
    assert infos["_instance"].tolist() == [False, True, False]
    assert vec.unwrapped.t.tolist() == [0.3, 0.0, 0.3]
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.array([1, 0, 0])})
