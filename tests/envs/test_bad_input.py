"""Malformed actions: a ValueError naming the problem (strict), or a failed attempt; no crash."""

from __future__ import annotations

import numpy as np
import pytest

import autotamp_envs

from .helpers import reference_actions


def _start(env) -> tuple[float, float]:
    return env.task.starts[0]


BAD_PLANS = {
    "wrong shape": (lambda s: np.zeros((3, 2)), "shape (3, 2)"),
    "not numbers": (lambda s: [["a", "b", "c"]], "must be numbers"),
    "ragged": (lambda s: [[s[0], s[1], 0.0], [1.0, 2.0]], "must be numbers"),
    "empty": (lambda s: np.zeros((0, 3)), "no waypoints"),
    "nan": (lambda s: np.array([[*s, 0.0], [np.nan, 0.0, 1.0]]), "waypoint 2 has a non-finite x"),
    "inf": (lambda s: np.array([[*s, 0.0], [0.0, 0.0, np.inf]]), "waypoint 2 has a non-finite t"),
    "times not increasing": (
        lambda s: np.array([[*s, 0.0], [s[0], s[1], 2.0], [s[0], s[1], 1.0]]),
        "times must increase: waypoint 3 has t=1, not after waypoint 2 (t=2)",
    ),
    "repeated time": (
        lambda s: np.array([[*s, 0.0], [s[0], s[1], 0.0]]),
        "times must increase: waypoint 2",
    ),
    "first waypoint not at start": (
        lambda s: np.array([[s[0] + 0.5, s[1], 0.0], [s[0], s[1], 1.0]]),
        "is not the start",
    ),
    "negative start time": (lambda s: np.array([[*s, -1.0], [*s, 1.0]]), "times start at 0"),
    "too many waypoints": (
        lambda s: np.column_stack([np.full(65, s[0]), np.full(65, s[1]), np.arange(65.0)]),
        "65 waypoints, more than the maximum 64",
    ),
}


@pytest.mark.parametrize("case", list(BAD_PLANS))
@pytest.mark.parametrize("name", ["ChipsChallenge", "Overcooked"])
def test_strict_bad_plan_raises_and_env_stays_usable(name: str, case: str) -> None:
    make, message = BAD_PLANS[case]
    env = autotamp_envs.parallel_env(name)
    env.reset(seed=1)
    actions = reference_actions(env)
    actions["agent_0"] = make(_start(env))
    with pytest.raises(ValueError, match="agent_0: ") as err:
        env.step(actions)
    assert message in str(err.value)
    *_, infos = env.step(reference_actions(env))  # nothing was executed; the episode goes on
    assert infos["agent_0"]["success"] and infos["agent_0"]["attempt"] == 1


@pytest.mark.parametrize("case", list(BAD_PLANS))
def test_lenient_bad_plan_is_a_failed_attempt(case: str) -> None:
    make, message = BAD_PLANS[case]
    env = autotamp_envs.parallel_env("Wall", strict=False, max_attempts=2)
    env.reset(seed=2)
    actions = reference_actions(env)
    actions["agent_3"] = make(env.task.starts[3])
    obs, _rewards, terms, _truncs, infos = env.step(actions)
    v = infos["agent_3"]["violations"]
    assert len(v) == 1 and v[0].startswith("plan rejected: ") and message in v[0]
    assert not infos["agent_3"]["success"] and not terms["agent_3"]
    assert np.allclose(infos["agent_3"]["trajectory"][:, :2], env.task.starts[3])  # stood still
    assert infos["agent_0"]["violations"] == []  # the others executed their plans
    assert message in obs["agent_3"]["text"]
    *_, infos = env.step(reference_actions(env))
    assert infos["agent_3"]["success"] and infos["agent_3"]["attempt"] == 2


def test_unknown_and_missing_agents() -> None:
    env = autotamp_envs.parallel_env("Rover")
    env.reset(seed=0)
    actions = reference_actions(env)
    with pytest.raises(ValueError, match="unknown agent name 'robot_7'; the agents are agent_0"):
        env.step({**actions, "robot_7": actions["agent_0"]})
    del actions["agent_1"]
    with pytest.raises(ValueError, match="no action given for agent_1"):
        env.step(actions)
    with pytest.raises(ValueError, match="must be a dict"):
        env.step([actions["agent_0"]])
    lenient = autotamp_envs.parallel_env("Rover", strict=False)
    lenient.reset(seed=0)
    good = reference_actions(lenient)
    *_, infos = lenient.step({**good, "robot_7": good["agent_0"]})
    assert all(info["violations"][0].startswith("unknown agent name") for info in infos.values())
    assert not infos["agent_0"]["success"]


def test_implicit_start_row_is_accepted() -> None:
    env = autotamp_envs.parallel_env("HouseWorld1")
    env.reset(seed=3)
    plan = reference_actions(env)["agent_0"]
    *_, infos = env.step({"agent_0": plan[1:]})  # first row left out: t > 0
    assert infos["agent_0"]["success"]
    assert np.allclose(infos["agent_0"]["plan"], plan)


def test_start_tolerance_accepts_the_printed_start() -> None:
    env = autotamp_envs.parallel_env("HouseWorld1")
    env.reset(seed=3)
    plan = reference_actions(env)["agent_0"].copy()
    plan[0, :2] += 0.005  # what an LLM copying a rounded start might write
    *_, infos = env.step({"agent_0": plan})
    assert "plan rejected" not in " ".join(infos["agent_0"]["violations"])


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.zeros(3)])
def test_velocity_bad_command(bad: np.ndarray) -> None:
    env = autotamp_envs.parallel_env("Wall", control="velocity")
    env.reset(seed=0)
    actions = {a: np.zeros(2) for a in env.possible_agents}
    with pytest.raises(ValueError, match="agent_3: "):
        env.step({**actions, "agent_3": bad})
    env.step(actions)  # still usable
    lenient = autotamp_envs.parallel_env("Wall", control="velocity", strict=False)
    lenient.reset(seed=0)
    _, _, terms, _, infos = lenient.step({**actions, "agent_3": bad})
    assert infos["agent_3"]["violations"][0].startswith("command rejected")
    assert terms["agent_3"] and not infos["agent_3"]["success"]


def test_step_after_the_end_needs_reset() -> None:
    env = autotamp_envs.parallel_env("HouseWorld2")
    env.reset(seed=0)
    env.step(reference_actions(env))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(reference_actions(env))
