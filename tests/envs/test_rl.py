"""What an RL user does: check, vectorise, flatten and reward every id; the task progress."""

from __future__ import annotations

import importlib.util
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils.conversions import parallel_to_aec

import autotamp_envs
from autotamp_envs.task_progress import Progress
from planners.stl import parse
from planners.stl.robustness import robustness

from .helpers import ALL, MULTI, reference_actions
from .test_velocity import follow

RL = {"control": "velocity", "observation": "array"}


@pytest.fixture(autouse=True)
def _quiet():
    # The checkers warn about style (unnormalised Box bounds, Dict observations).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("observation", ["dict", "array"])
@pytest.mark.parametrize("control", ["waypoints", "velocity"])
@pytest.mark.parametrize("name", ALL)
def test_check_env_every_id(name: str, control: str, observation: str) -> None:
    env = gym.make(autotamp_envs.env_id(name), control=control, observation=observation)
    check_env(env.unwrapped, skip_render_check=importlib.util.find_spec("pygame") is None)


@pytest.mark.parametrize("control", ["waypoints", "velocity"])
@pytest.mark.parametrize("name", MULTI)
def test_pettingzoo_checkers_with_array_observations(name: str, control: str) -> None:
    parallel_api_test(
        autotamp_envs.parallel_env(name, control=control, observation="array"), num_cycles=100
    )
    api_test(
        parallel_to_aec(autotamp_envs.parallel_env(name, control=control, observation="array")),
        num_cycles=100,
    )


def _run_vector(envs: gym.vector.VectorEnv, steps: int) -> int:
    envs.reset(seed=0)
    envs.action_space.seed(0)
    ends = 0
    for _ in range(steps):
        _, rewards, terms, truncs, infos = envs.step(envs.action_space.sample())
        assert np.all(np.isfinite(rewards)) and infos["success"].dtype == bool
        ends += int(np.sum(terms | truncs))
    envs.close()
    return ends


@pytest.mark.slow
@pytest.mark.parametrize("name", ALL)
def test_vector_envs_every_id(name: str) -> None:
    env_id = autotamp_envs.env_id(name)
    # Half-second steps (10 physics steps of 0.05 s): every episode ends at its time limit
    # within 100 steps, so a few hundred steps see episodes end and reset.
    coarse = {**RL, "step_dt": 0.5, "dt": 0.05}
    assert gym.make(env_id, **coarse).unwrapped.max_steps <= 100
    make = [lambda: gym.make(env_id, **coarse)] * 2
    assert _run_vector(gym.vector.SyncVectorEnv(make), 220) > 0  # episodes ended and reset
    assert _run_vector(gym.vector.AsyncVectorEnv(make), 120) > 0
    for mode in ("sync", "async"):
        _run_vector(gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, **coarse), 60)
    # The defaults: waypoint plans and the dict observation, one attempt per episode;
    # every other vector step is the autoreset of the episode before.
    assert _run_vector(gym.vector.SyncVectorEnv([lambda: gym.make(env_id)] * 2), 20) == 20


@pytest.mark.parametrize("name", ["HouseWorld1", "Rover"])
def test_flattening(name: str) -> None:
    env_id = autotamp_envs.env_id(name)
    flat = gym.wrappers.FlattenObservation(gym.make(env_id, **RL))
    obs, _ = flat.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == flat.observation_space.shape
    numeric = gym.make(env_id, control="velocity")  # the dict observation without its text
    keys = [k for k in numeric.observation_space.spaces if k != "text"]
    small = gym.wrappers.FlattenObservation(gym.wrappers.FilterObservation(numeric, keys))
    obs, _ = small.reset(seed=0)
    assert obs.shape == small.observation_space.shape and obs.size < 500


@pytest.mark.extras("supersuit")
def test_supersuit_vectorises_the_parallel_env() -> None:
    import supersuit as ss

    env = autotamp_envs.parallel_env("Wall", **RL)
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, base_class="gymnasium")
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (8, env.observation_space("agent_0").shape[0])  # 2 copies x 4 robots
    for _ in range(200):
        obs, rewards, *_ = venv.step(np.stack([venv.action_space.sample() for _ in range(8)]))
        assert obs.shape[0] == 8 and np.all(np.isfinite(rewards))
    venv.close()


# --- rewards: full task > half task > standing still > collision ----------------------------

#: Speed (fraction of vmax) and step length at which following the reference at step rate
#: succeeds: slow in HouseWorld1 so the chords still cut into the rooms, short steps in
#: HouseWorld2 to meet its tight limit.
FOLLOW = {
    "HouseWorld1": (0.2, 0.1),
    "HouseWorld2": (0.8, 0.02),
    "ChipsChallenge": (0.8, 0.1),
    "Overcooked": (0.8, 0.1),
    "Rover": (0.8, 0.1),
    "Wall": (0.8, 0.1),
}


def _episode(name: str, seed: int, policy: str) -> tuple[float, list[float], dict]:
    fraction, step_dt = FOLLOW[name]
    env = autotamp_envs.parallel_env(name, control="velocity", step_dt=step_dt)
    env.reset(seed=seed)
    plans = reference_actions(env, speed_fraction=fraction)
    end = max(float(p[-1, 2]) for p in plans.values())
    rewards: list[float] = []
    if policy in ("full", "half"):
        for step in follow(env, plans, until=end if policy == "full" else end / 2):
            rewards.append(step[1]["agent_0"])
            info = step[4]["agent_0"]
    vmax = env.instance.vmax
    while env.agents:  # the rest: stand still, or drive into the nearest obstacle
        actions = {}
        for i, a in enumerate(env.agents):
            v = np.zeros(2)
            if policy == "collide":
                p = env.positions[i]
                inst = env.instance
                near = min(
                    (
                        np.clip(p, [o.box[0], o.box[2]], [o.box[1], o.box[3]])
                        for o in inst.obstacles
                    ),
                    key=lambda q: np.linalg.norm(q - p),
                )
                v = (near - p) / max(np.linalg.norm(near - p), 1e-9) * vmax
            actions[a] = v
        _, r, _, _, infos = env.step(actions)
        rewards.append(r["agent_0"])
        info = infos["agent_0"]
    return float(sum(rewards)), rewards, info


@pytest.mark.parametrize("name", ALL)
def test_reward_ordering_on_the_default_task(name: str) -> None:
    full, rewards, info = _episode(name, 1, "full")
    assert info["success"]
    half, _, half_info = _episode(name, 1, "half")
    assert not half_info["success"]
    still, _, _ = _episode(name, 1, "still")
    crash, _, crash_info = _episode(name, 1, "collide")
    assert crash_info["collided"]
    assert full > half > still > crash, (full, half, still, crash)
    assert still == pytest.approx(0.0, abs=1e-9)
    # The final phase (the last leg of the reference, to the goal where there is one) pays.
    fraction, step_dt = FOLLOW[name]
    env = autotamp_envs.parallel_env(name, control="velocity", step_dt=step_dt)
    env.reset(seed=1)
    plans = reference_actions(env, speed_fraction=fraction)
    last_leg = max(float(p[-1, 2] - p[-2, 2]) for p in plans.values())
    tail = rewards[-max(1, int(last_leg / step_dt)) :]
    assert rewards[-1] > 0 and sum(tail) > 0


# --- online robustness and task progress -----------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_online_robustness_equals_offline_at_every_step(name: str) -> None:
    env = autotamp_envs.parallel_env(name, control="velocity", instance=None)
    rng = np.random.default_rng(7)
    env.reset(seed=3)
    regions = env.instance.region_boxes()
    vmax = env.instance.vmax
    for _ in range(150):
        if not env.agents:
            env.reset()
            regions = env.instance.region_boxes()
        actions = {a: rng.uniform(-vmax, vmax, 2) for a in env.agents}
        *_, infos = env.step(actions)
        offline = robustness(env.formula, env.trajectories(), regions)
        assert infos["agent_0"]["robustness"] == pytest.approx(offline, abs=1e-9)


def _progress(formula: str, path: list[tuple[float, float]], regions: dict) -> np.ndarray:
    f = parse(formula, regions)
    prog = Progress(list(regions.values()), list(regions), 1, f, horizon=10.0)
    xy = np.array(path, dtype=float)[:, None, :]
    times = np.arange(len(path)) * 0.5
    prog.update(xy[:1], times[:1])
    prog.update(xy[1:], times[1:])
    return prog.features()[0]


REGIONS = {"A": [0, 1, 0, 1], "B": [2, 3, 0, 1], "C": [4, 5, 0, 1]}


def test_progress_tells_the_visit_order() -> None:
    """``F (A & F B)`` holds after A then B, not after B then A: the features differ."""
    a_then_b = _progress("F (enter(A) & F enter(B))", [(0.5, 0.5), (2.5, 0.5), (6, 3)], REGIONS)
    b_then_a = _progress("F (enter(A) & F enter(B))", [(2.5, 0.5), (0.5, 0.5), (6, 3)], REGIONS)
    # per region: inside, visited, since_first, since_last, stay
    fa, fb = a_then_b[0:5], a_then_b[5:10]
    assert fa[1] == fb[1] == 1 and fa[2] > fb[2]  # A first entered earlier than B
    ga, gb = b_then_a[0:5], b_then_a[5:10]
    assert ga[1] == gb[1] == 1 and ga[2] < gb[2]


def test_progress_stay_and_obligation_age() -> None:
    formula = "G (enter(A) -> F[0,2] enter(C)) & F enter(B)"
    stay = _progress(formula, [(5, 3), (2.5, 0.5), (2.5, 0.6), (2.5, 0.7)], REGIONS)
    assert stay[5] == 1 and stay[9] == pytest.approx(1.0 / 10.0)  # in B for 1 s of 10
    pending = _progress(formula, [(0.5, 0.5), (6, 3), (6, 3)], REGIONS)
    obligation = pending[15:17]  # after 3 regions x 5 features: age, pending
    assert obligation[1] == 1 and obligation[0] == pytest.approx(1.0 / 2.0)  # 1 s of 2
    answered = _progress(formula, [(0.5, 0.5), (4.5, 0.5), (6, 3)], REGIONS)
    assert answered[16] == 0 and answered[15] == 0


@pytest.mark.parametrize("observation", ["dict", "array"])
def test_step_time_does_not_grow_with_the_episode(observation: str) -> None:
    """ChipsChallenge's task settles as it goes: the last 50 steps of a 500-step episode
    cost about what the first 50 did (docs/rl.md: 1.5x at most; the best of 3 episodes)."""
    import time

    env = autotamp_envs.parallel_env("ChipsChallenge", control="velocity", observation=observation)
    ratios = []
    for _ in range(3):
        env.reset(seed=0)
        times = []
        while env.agents:
            t0 = time.perf_counter()
            env.step({"agent_0": np.zeros(2)})
            times.append(time.perf_counter() - t0)
        assert len(times) == 500
        ratios.append(np.median(times[-50:]) / np.median(times[:50]))
    assert min(ratios) < 1.5, ratios
