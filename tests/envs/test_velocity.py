"""control="velocity": one step_dt of commands per step; rewards, truncation, collisions."""

from __future__ import annotations

import math

import numpy as np
import pytest

import autotamp_envs
from autotamp_envs.reward import goal_margin, potential
from autotamp_envs.sim import reference_position
from planners.stl import conjuncts
from planners.stl.robustness import robustness

from .helpers import reference_actions


def follow(env, plans: dict, until: float | None = None):
    """Drive every robot along its plan at step rate; yields each step's results."""
    t = 0.0
    while env.agents and (until is None or t < until - 1e-9):
        nxt = t + env.step_dt
        actions = {
            a: (reference_position(p, nxt) - reference_position(p, t)) / env.step_dt
            for a, p in plans.items()
        }
        t = nxt
        yield env.step(actions)


# Slow enough in HouseWorld that the chords of 0.1 s steps still cut into the rooms
# (the reference only grazes them); fast enough in Wall to beat its time limit.
@pytest.mark.parametrize(("name", "fraction"), [("HouseWorld1", 0.2), ("Wall", 0.8)])
def test_following_the_reference_succeeds_and_shaping_telescopes(
    name: str, fraction: float
) -> None:
    env = autotamp_envs.parallel_env(name, control="velocity")
    env.reset(seed=1)
    plans = reference_actions(env, speed_fraction=fraction)
    regions = env.instance.region_boxes()
    start = [np.array([[*s, 0.0]]) for s in env.task.starts]
    tol, ws = env.scenario.goal_tolerance, env.scenario.workspace

    def phi(trajectories) -> float:
        parts = [robustness(p, trajectories, regions) for p in conjuncts(env.formula)]
        ends = np.array([tr[-1, :2] for tr in trajectories])
        return potential(parts, goal_margin(ends, env.task.goals, tol), ws)

    shaping = 0.0
    for step in follow(env, plans):
        rewards, infos = step[1], step[4]
        parts = infos["agent_0"]["reward_terms"]
        assert rewards["agent_0"] == pytest.approx(sum(parts.values()))
        shaping += parts["shaping"]
    _, _, terms, truncs, infos = step
    info = infos["agent_0"]
    assert info["success"] and all(terms.values()) and not any(truncs.values())
    assert info["violations"] == [] and info["state_sequence"]
    assert info["reward_terms"]["success"] == 1.0
    trajectories = [infos[a]["trajectory"] for a in env.possible_agents]
    assert info["trajectory"][-1, 2] == pytest.approx(info["time"])
    assert shaping == pytest.approx(phi(trajectories) - phi(start))
    assert info["robustness"] == pytest.approx(robustness(env.formula, trajectories, regions))


def test_per_step_info_has_fixed_shapes_and_the_final_step_the_record() -> None:
    env = autotamp_envs.parallel_env("HouseWorld2", control="velocity")
    env.reset(seed=0)
    keys = None
    while env.agents:
        *_, infos = env.step({"agent_0": np.zeros(2)})
        info = infos["agent_0"]
        if env.agents:
            assert all(np.ndim(v) == 0 for k, v in info.items() if k != "reward_terms")
            keys = keys or set(info)
            assert set(info) == keys
    assert {"trajectory", "state_sequence", "violations", "task_failures"} <= set(info)


def test_truncated_at_the_time_limit() -> None:
    env = autotamp_envs.parallel_env("HouseWorld2", control="velocity")
    env.reset(seed=0)
    limit = env.task.time_limit
    steps, total = 0, 0.0
    while True:
        _, rewards, terms, truncs, infos = env.step({"agent_0": np.zeros(2)})
        steps += 1
        total += rewards["agent_0"]
        if terms["agent_0"] or truncs["agent_0"]:
            break
    assert truncs["agent_0"] and not terms["agent_0"]
    assert steps == math.ceil(limit / env.step_dt - 1e-9)
    assert not infos["agent_0"]["success"] and infos["agent_0"]["task_failures"]
    assert total == pytest.approx(0.0, abs=1e-12)  # standing still: the potential never moved


def test_sparse_reward_is_one_on_success_only() -> None:
    env = autotamp_envs.parallel_env("Wall", control="velocity", reward="sparse")
    env.reset(seed=1)
    rewards = [r["agent_0"] for _, r, *_ in follow(env, reference_actions(env))]
    assert rewards[-1] == 1.0 and set(rewards[:-1]) == {0.0}


def test_collision_ends_the_episode_and_commands_are_capped() -> None:
    env = autotamp_envs.parallel_env("Wall", control="velocity")
    env.reset(seed=0)
    vmax = env.instance.vmax
    y0 = env.task.starts[0][1]
    _, _, terms, _, infos = env.step({a: np.array([0.0, 100.0]) for a in env.possible_agents})
    assert env.positions[0, 1] - y0 == pytest.approx(vmax * env.step_dt)
    assert not any(terms.values())
    for _ in range(10):
        _, rewards, terms, _, infos = env.step(
            {a: np.array([0.0, -vmax]) for a in env.possible_agents}
        )
        if any(terms.values()):
            break
    assert all(terms.values())
    info = infos["agent_0"]
    assert info["violations"][0].startswith("collided with wall3")
    assert not info["success"] and info["collided"]
    assert info["reward_terms"]["collision"] == -1.0 and rewards["agent_0"] < 0
