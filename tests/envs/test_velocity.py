"""control="velocity": one dt of commands per step, reward = change of robustness."""

from __future__ import annotations

import math

import numpy as np
import pytest

import autotamp_envs
from autotamp_envs.sim import reference_position
from planners.stl.robustness import robustness

from .helpers import reference_actions


def _clip(env, rho: float) -> float:
    x0, x1, y0, y1 = env.scenario.workspace
    d = math.hypot(x1 - x0, y1 - y0)
    return min(max(rho, -d), d)


# Slow enough in HouseWorld that the chords of 0.1 s steps still cut into the rooms
# (the reference only grazes them); fast enough in Wall to beat its time limit.
@pytest.mark.parametrize(("name", "fraction"), [("HouseWorld1", 0.2), ("Wall", 0.8)])
def test_following_the_reference_succeeds_and_rewards_telescope(name: str, fraction: float) -> None:
    env = autotamp_envs.parallel_env(name, control="velocity")
    env.reset(seed=1)
    plans = reference_actions(env, speed_fraction=fraction)
    regions = env.instance.region_boxes()
    start = [np.array([[*s, 0.0]]) for s in env.task.starts]
    previous = _clip(env, robustness(env.formula, start, regions))
    t, total, done = 0.0, 0.0, False
    while not done:
        nxt = t + env.step_dt
        actions = {
            a: (reference_position(p, nxt) - reference_position(p, t)) / env.step_dt
            for a, p in plans.items()
        }
        _, rewards, terms, truncs, infos = env.step(actions)
        t = nxt
        rho = infos["agent_0"]["robustness"]
        assert rewards["agent_0"] == pytest.approx(_clip(env, rho) - previous)
        previous = _clip(env, rho)
        total += rewards["agent_0"]
        done = any(terms.values()) or any(truncs.values())
    info = infos["agent_0"]
    assert info["success"] and all(terms.values()) and not any(truncs.values())
    assert info["violations"] == [] and info["state_sequence"]
    assert info["trajectory"][-1, 2] == pytest.approx(t)
    assert total == pytest.approx(previous - _clip(env, robustness(env.formula, start, regions)))


def test_truncated_at_the_time_limit() -> None:
    env = autotamp_envs.parallel_env("HouseWorld2", control="velocity")
    env.reset(seed=0)
    limit = env.task.time_limit
    steps = 0
    while True:
        _, _, terms, truncs, infos = env.step({"agent_0": np.zeros(2)})
        steps += 1
        if terms["agent_0"] or truncs["agent_0"]:
            break
    assert truncs["agent_0"] and not terms["agent_0"]
    assert steps == math.ceil(limit / env.step_dt - 1e-9)
    assert not infos["agent_0"]["success"] and infos["agent_0"]["task_failures"]


def test_collision_ends_the_episode_and_commands_are_capped() -> None:
    env = autotamp_envs.parallel_env("Wall", control="velocity")
    env.reset(seed=0)
    vmax = env.instance.vmax
    _, _, terms, _, infos = env.step({a: np.array([0.0, 100.0]) for a in env.possible_agents})
    moved = infos["agent_0"]["trajectory"][-1, 1] - infos["agent_0"]["trajectory"][0, 1]
    assert moved == pytest.approx(vmax * env.step_dt)  # clipped to vmax
    assert not any(terms.values())
    for _ in range(10):
        _, _, terms, _, infos = env.step({a: np.array([0.0, -vmax]) for a in env.possible_agents})
        if any(terms.values()):
            break
    assert all(terms.values())
    assert infos["agent_0"]["violations"][0].startswith("collided with wall3")
    assert not infos["agent_0"]["success"]
