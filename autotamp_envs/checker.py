"""The hard-coded checker of the paper: did the executed plan succeed, and if not, why.

Success = no collision, vmax respected, the time limit (or the horizon)
respected, waypoints inside the workspace, goal points reached where the task
has them, and the reference STL satisfied with positive robustness on the
*executed* trajectory. Violations are plain-language strings per agent, fit
to paste into a re-prompt; ``task_failures`` says which top-level parts of the
task failed (shown to the agent only with ``feedback="full"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from autotamp_envs.plans import bounds_violations, speed_violations
from autotamp_envs.scenario import Scenario, Task
from autotamp_envs.sim import Contact
from autotamp_envs.text import formula_words, num
from planners.stl import conjuncts
from planners.stl.robustness import robustness
from planners.stl.states import state_sequence

#: Obstacles/robots whose contacts are listed per agent before the rest are summarised.
MAX_CONTACTS_LISTED = 5


def _f2(x: float) -> str:
    return f"{float(x):.2f}"


@dataclass
class Outcome:
    """What one executed attempt amounts to; the env copies it into ``info``."""

    success: bool
    robustness: float
    violations: list[list[str]]
    task_failures: list[str]
    trajectories: list[np.ndarray]
    state_sequences: list[Any] = field(default_factory=list)
    #: a robot touched a wall, the boundary or another robot
    collided: bool = False


def contact_violations(contacts: Sequence[Contact], agent: int) -> list[str]:
    """``collided with wall3 at t=1.20 (x=1.49, y=0.31)``: the first contact with each thing.

    Contacts that begin again with the same obstacle or robot (a robot sliding
    along a wall can touch, part and touch) are counted, not listed.
    """
    first: dict[str, Contact] = {}
    again: dict[str, int] = {}
    for c in contacts:
        if c.agent != agent:
            continue
        if c.other in first:
            again[c.other] = again.get(c.other, 0) + 1
        else:
            first[c.other] = c
    out = []
    for other, c in list(first.items())[:MAX_CONTACTS_LISTED]:
        text = f"collided with {other} at t={_f2(c.t)} (x={_f2(c.x)}, y={_f2(c.y)})"
        if again.get(other):
            text += f", and {again[other]} more time(s) later"
        out.append(text)
    rest = list(first)[MAX_CONTACTS_LISTED:]
    if rest:
        out.append(f"also collided with {', '.join(rest)}")
    return out


def plan_violations(scenario: Scenario, task: Task, plan: np.ndarray, vmax: float) -> list[str]:
    """Speed, time and bounds problems of one robot's plan, before any simulation."""
    out = speed_violations(plan, vmax)
    end = float(plan[-1, 2])
    if task.time_limit is not None:
        if end > task.time_limit + 1e-9:
            out.append(
                f"exceeded time limit {num(task.time_limit)} s: the plan ends at t={_f2(end)} s"
            )
    elif end > scenario.horizon + 1e-9:
        out.append(
            f"the plan lasts {_f2(end)} s, longer than the {num(scenario.horizon)} s allowed"
        )
    out += bounds_violations(plan, scenario.workspace)
    return out


def goal_violation(
    scenario: Scenario, goal: Sequence[float] | None, trajectory: np.ndarray
) -> list[str]:
    """Where the task has an end point: the robot must finish within the tolerance of it."""
    if goal is None:
        return []
    x, y = trajectory[-1, 0], trajectory[-1, 1]
    d = math.hypot(x - goal[0], y - goal[1])
    if d <= scenario.goal_tolerance:
        return []
    return [
        f"did not end at its goal ({_f2(goal[0])}, {_f2(goal[1])}): it ended at "
        f"({_f2(x)}, {_f2(y)}), {_f2(d)} m away (tolerance {num(scenario.goal_tolerance)} m)"
    ]


def task_failures(formula: Any, trajectories: list[np.ndarray], regions: dict) -> list[str]:
    """Each top-level part of the task that the trajectory violates, in words."""
    out = []
    for part in conjuncts(formula):
        rho = robustness(part, trajectories, regions)
        if not rho > 0:
            out.append(f"not accomplished: {formula_words(part)} (robustness {_rho(rho)})")
    return out


def _rho(x: float) -> str:
    return "-inf" if x == -math.inf else ("inf" if x == math.inf else f"{x:.3f}")


def is_success(robustness: float, violations: Sequence[Sequence[str]]) -> bool:
    """The success rule: positive robustness of the task and no violation for any robot.

    Both control modes judge with it; ``violations`` are per robot and include
    the goal-point check where the task has end points.
    """
    return robustness > 0 and not any(violations)


def check(
    scenario: Scenario,
    task: Task,
    formula: Any,
    plans: Sequence[np.ndarray],
    trajectories: list[np.ndarray],
    contacts: Sequence[Contact],
    rejected: dict[int, str] | None = None,
    *,
    with_states: bool = True,
) -> Outcome:
    """Judge one executed attempt (``rejected``: agent index -> why its plan was refused)."""

    inst = scenario.instances[task.instance]
    rejected = rejected or {}
    violations: list[list[str]] = []
    for i, plan in enumerate(plans):
        v: list[str] = []
        if i in rejected:
            v.append(f"plan rejected: {rejected[i]}")
        else:
            v += plan_violations(scenario, task, plan, inst.vmax)
        v += contact_violations(contacts, i)
        goal = None if task.goals is None else task.goals[i]
        v += goal_violation(scenario, goal, trajectories[i])
        violations.append(v)
    regions = inst.region_boxes()
    rho = float(robustness(formula, trajectories, regions))
    failures = [] if rho > 0 else task_failures(formula, trajectories, regions)
    states: list[Any] = []
    if with_states:
        colors = {r.name: r.color for r in inst.regions}
        states = state_sequence(trajectories, regions, colors=colors)
    return Outcome(
        is_success(rho, violations),
        rho,
        violations,
        failures,
        trajectories,
        states,
        collided=bool(contacts),
    )


@dataclass
class Verdict:
    """One velocity step judged: the outcome so far and whether the episode ends."""

    outcome: Outcome
    terminated: bool
    truncated: bool


def judge_velocity(
    scenario: Scenario,
    task: Task,
    robustness: float,
    contacts: Sequence[Contact],
    positions: np.ndarray,
    t: float,
    general: Sequence[str],
    rejected: dict[int, str],
) -> Verdict:
    """The checker's rules on a velocity episode so far.

    Contacts (and rejected commands) are violations and end the episode;
    success is :func:`is_success` with the goal points checked at
    ``positions``; at the time limit the episode is truncated, and the goal
    misses then count as violations.
    """
    n = len(positions)
    violations = []
    for i in range(n):
        v = list(general)
        if i in rejected:
            v.append(f"command rejected: {rejected[i]}")
        if contacts:
            v += contact_violations(contacts, i)
        violations.append(v)
    tol = scenario.goal_tolerance
    goals = task.goals or [None] * n
    missed = [  # the goal test in numbers; its wording only where it is reported
        g is not None and math.hypot(p[0] - g[0], p[1] - g[1]) > tol
        for p, g in zip(positions, goals, strict=True)
    ]
    success = robustness > 0 and not any(violations) and not any(missed)
    failed = any(violations)
    truncated = not (success or failed) and t >= scenario.plan_horizon(task) - 1e-9
    if (failed or truncated) and not success:
        for i, v in enumerate(violations):
            if missed[i]:
                v += goal_violation(scenario, goals[i], positions[i : i + 1])
    outcome = Outcome(success, robustness, violations, [], [], collided=bool(contacts))
    return Verdict(outcome, success or failed, truncated)
