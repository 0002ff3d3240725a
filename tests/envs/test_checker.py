"""The hard-coded checker: correct plans pass; walls, speed, time and other robots fail them."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import autotamp_envs
from autotamp_envs.routes import distance_to_box

from .helpers import ALL, INSTANCES, all_violations, reference_actions

COLLISION = re.compile(
    r"collided with (.+?) at t=(\d+\.\d\d) \(x=(-?\d+\.\d\d), y=(-?\d+\.\d\d)\)"
    r"(?:, and \d+ more time\(s\) later)?"
)


@pytest.mark.parametrize(("name", "instance"), INSTANCES)
def test_reference_plan_succeeds(name: str, instance: int) -> None:
    env = autotamp_envs.parallel_env(name, instance=instance)
    env.reset(seed=instance + 7)
    _obs, rewards, terms, truncs, infos = env.step(reference_actions(env))
    assert all_violations(infos) == []
    for a, info in infos.items():
        assert info["success"] is True, info["task_failures"]
        assert info["collided"] is False
        assert info["robustness"] > 0
        assert rewards[a] == 1.0 and terms[a] and not truncs[a]
        assert info["attempt"] == 1
        # the executed trajectory follows the plan: same end point, same end time or later
        plan, traj = info["plan"], info["trajectory"]
        assert np.allclose(traj[-1, :2], plan[-1, :2], atol=1e-6)
        assert traj[-1, 2] >= plan[-1, 2] - 1e-9
        assert info["state_sequence"] and info["state_sequence"][0][1] == 0.0
    assert env.agents == []


@pytest.mark.parametrize("name", ALL)
def test_plan_through_a_wall_reports_that_wall(name: str) -> None:
    env = autotamp_envs.parallel_env(name)
    env.reset(seed=3)
    sc, inst, task = env.scenario, env.instance, env.task
    start = np.array(task.starts[0])
    # Head for the nearest obstacle of agent_0 and on through it.
    nearest = min(inst.obstacles, key=lambda o: distance_to_box(o.box, start))
    q = np.clip(start, [nearest.box[0], nearest.box[2]], [nearest.box[1], nearest.box[3]])
    u = (q - start) / np.linalg.norm(q - start)
    target = q + u * (max(nearest.box[1] - nearest.box[0], nearest.box[3] - nearest.box[2]) + 1)
    speed = 0.5 * inst.vmax
    t_end = float(np.linalg.norm(target - start)) / speed
    actions = {
        a: np.array([[*s, 0.0], [*s, t_end]])
        for a, s in zip(env.possible_agents, task.starts, strict=True)
    }
    actions["agent_0"] = np.array([[*start, 0.0], [*target, t_end]])
    *_, infos = env.step(actions)
    info = infos["agent_0"]
    assert info["success"] is False
    assert info["collided"] is True  # the checker's field, set from the contacts
    hits = [m for m in map(COLLISION.fullmatch, info["violations"]) if m]
    assert hits, info["violations"]
    first = hits[0]
    other, t, x, y = first.group(1), *(float(g) for g in first.groups()[1:])
    assert other == nearest.name
    # the robot stopped at the wall, one radius off its face, when the straight run predicts
    assert distance_to_box(nearest.box, (x, y)) == pytest.approx(sc.radius, abs=0.03)
    expected_t = (np.linalg.norm(q - start) - sc.radius) / speed
    assert t == pytest.approx(expected_t, abs=0.03)
    final = info["trajectory"][-1, :2]
    assert distance_to_box(nearest.box, final) >= sc.radius - 0.03  # it did not pass through


@pytest.mark.parametrize("name", ALL)
def test_too_fast_plan_is_reported(name: str) -> None:
    env = autotamp_envs.parallel_env(name)
    env.reset(seed=5)
    vmax = env.instance.vmax
    actions = reference_actions(env, speed_fraction=2.0)
    *_, infos = env.step(actions)
    fast = [v for v in infos["agent_0"]["violations"] if v.startswith("moved too fast")]
    assert fast and f"above vmax {vmax:g} m/s" in fast[0]
    needed = float(re.search(r"need (\d+\.\d+) m/s", fast[0]).group(1))
    assert needed == pytest.approx(2.0 * vmax, rel=1e-2)
    assert not infos["agent_0"]["success"]
    # the robot itself does not exceed vmax: it lags behind the plan instead (cutting
    # corners it may slide along a wall, where the contact solver adds a little)
    traj = infos["agent_0"]["trajectory"]
    steps = np.hypot(*np.diff(traj[:, :2], axis=0).T) / np.diff(traj[:, 2])
    assert steps.max() <= vmax * 1.01
    assert np.median(steps[steps > 0.5 * vmax]) == pytest.approx(vmax, rel=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_slow_correct_plan_fails_houseworld2_and_passes_houseworld1(seed: int) -> None:
    results = {}
    for name in ("HouseWorld1", "HouseWorld2"):
        env = autotamp_envs.parallel_env(name)
        env.reset(seed=seed)
        results[name] = (env.task, env.step(reference_actions(env, speed_fraction=0.5))[-1])
    (task1, infos1), (task2, infos2) = results["HouseWorld1"], results["HouseWorld2"]
    assert task1.starts == task2.starts and task1.goals == task2.goals  # the same case
    assert task1.time_limit is None and task2.time_limit > 0
    assert infos1["agent_0"]["success"] is True
    v2 = infos2["agent_0"]["violations"]
    assert infos2["agent_0"]["success"] is False
    assert len(v2) == 1 and v2[0].startswith(f"exceeded time limit {task2.time_limit:g} s")
    # ...while the same path at 0.8 vmax, the paper's definition of the limit, fits it
    env = autotamp_envs.parallel_env("HouseWorld2")
    env.reset(seed=seed)
    plan = reference_actions(env, speed_fraction=0.8)["agent_0"]
    assert plan[-1, 2] <= task2.time_limit <= plan[-1, 2] + 0.01


def test_two_robots_through_the_same_point_collide_in_wall() -> None:
    env = autotamp_envs.parallel_env("Wall", instance="wall1")
    env.reset(seed=0)
    starts = env.task.starts
    meet, t_meet = (4.5, 1.2), 1.0
    actions = {
        a: np.array([[*s, 0.0], [*s, 2.0]])
        for a, s in zip(env.possible_agents, starts, strict=True)
    }
    for a in ("agent_1", "agent_2"):
        s = starts[env.possible_agents.index(a)]
        actions[a] = np.array([[*s, 0.0], [*meet, t_meet], [*meet, 2.0]])
    *_, infos = env.step(actions)
    for a, other in (("agent_1", "agent_2"), ("agent_2", "agent_1")):
        hits = [COLLISION.fullmatch(v) for v in infos[a]["violations"]]
        hits = [h for h in hits if h]
        assert hits and hits[0].group(1) == other
        assert float(hits[0].group(2)) < t_meet  # they touch before reaching the point
    assert infos["agent_0"]["violations"] == [] and infos["agent_3"]["violations"] == []
    assert not infos["agent_0"]["success"]  # the team fails together
    # they never overlap by more than one step of travel
    p1, p2 = infos["agent_1"]["trajectory"][:, :2], infos["agent_2"]["trajectory"][:, :2]
    gap = np.min(np.hypot(*(p1 - p2).T))
    r = env.scenario.radius
    assert 2 * r - 0.05 < gap < 2 * r


def test_houseworld_goal_point_is_checked() -> None:
    env = autotamp_envs.parallel_env("HouseWorld1")
    env.reset(seed=4)
    plan = reference_actions(env)["agent_0"][:-1]  # drop the last leg, to the goal
    *_, infos = env.step({"agent_0": plan})
    v = infos["agent_0"]["violations"]
    assert len(v) == 1 and v[0].startswith("did not end at its goal")
    assert infos["agent_0"]["robustness"] > 0  # the rooms were visited: only the goal failed


def test_task_failure_without_physical_violations() -> None:
    env = autotamp_envs.parallel_env("ChipsChallenge", max_attempts=2, feedback="full")
    obs, _ = env.reset(seed=0)
    start = env.task.starts[0]
    obs, rewards, terms, _truncs, infos = env.step(
        {"agent_0": np.array([[*start, 0.0], [*start, 1.0]])}
    )
    info = infos["agent_0"]
    assert info["violations"] == [] and info["success"] is False and info["robustness"] < 0
    failed = info["task_failures"]
    assert any("goal1" in f for f in failed) and all(
        f.startswith("not accomplished") for f in failed
    )
    # standing still keeps every door closed, so no key-before-door part fails... except that
    # strong until needs each key to be reached eventually
    assert any("key1" in f for f in failed)
    assert not terms["agent_0"] and rewards["agent_0"] == 0.0
    assert "task part not accomplished" in obs["agent_0"]["text"]
    assert math.isfinite(info["robustness"])


def test_repeated_contacts_are_counted_not_listed() -> None:
    from autotamp_envs.checker import contact_violations
    from autotamp_envs.sim import Contact

    contacts = [
        Contact(0.5, 0, "wall2", 1.0, 2.0),
        Contact(0.6, 1, "agent_0", 3.0, 2.0),
        Contact(0.7, 0, "wall2", 1.1, 2.0),
        Contact(0.9, 0, "wall2", 1.2, 2.0),
        Contact(1.0, 0, "agent_1", 1.3, 2.0),
    ]
    assert contact_violations(contacts, 0) == [
        "collided with wall2 at t=0.50 (x=1.00, y=2.00), and 2 more time(s) later",
        "collided with agent_1 at t=1.00 (x=1.30, y=2.00)",
    ]


def test_velocity_judging_reports_contacts_in_collided() -> None:
    """judge_velocity: a contact is a violation, ends the episode and sets ``collided``."""
    from autotamp_envs.checker import judge_velocity
    from autotamp_envs.sim import Contact

    env = autotamp_envs.parallel_env("HouseWorld1", control="velocity")
    env.reset(seed=0)
    sc, task = env.scenario, env.task
    pos = np.array(task.starts, dtype=float)
    quiet = judge_velocity(sc, task, -1.0, [], pos, 0.1, [], {})
    assert not quiet.outcome.collided and not quiet.terminated and not quiet.truncated
    hit = judge_velocity(sc, task, -1.0, [Contact(0.1, 0, "wall3", 1.0, 2.0)], pos, 0.1, [], {})
    assert hit.outcome.collided and hit.terminated
    assert hit.outcome.violations[0][0].startswith("collided with wall3")
    late = judge_velocity(sc, task, -1.0, [], pos, sc.plan_horizon(task), [], {})
    assert late.truncated and not late.outcome.collided
