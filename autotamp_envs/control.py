"""The two control modes: what an action is, and how one step executes and is judged.

``waypoints`` (:class:`WaypointControl`): an action is one timed-waypoint plan
per robot; a step executes every plan in a fresh pymunk world and judges the
attempt with :func:`autotamp_envs.checker.check`.

``velocity`` (:class:`VelocityControl`): an action is one velocity command per
robot, held for ``step_dt`` seconds (``substeps`` physics steps of ``dt``); the
world persists over the episode and the trajectory is sampled at the physics
rate, as plans are, so a region crossed within one step still counts. Each
step is judged by the checker's rules: contacts are violations, and success
is :func:`~autotamp_envs.checker.is_success` with the goal points checked.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces

from autotamp_envs.checker import (
    Outcome,
    check,
    contact_violations,
    goal_violation,
    is_success,
    task_failures,
)
from autotamp_envs.plans import PlanError, read_plan, stand_still
from autotamp_envs.scenario import Scenario, Task
from autotamp_envs.sim import World, execute_plans
from autotamp_envs.spaces import WaypointPlan

CONTROLS = ("waypoints", "velocity")

#: Builds the pymunk world of the current episode (a fresh one per call).
WorldFactory = Callable[[], World]


def max_vmax(scenario: Scenario) -> float:
    return max(i.vmax for i in scenario.instances)


class WaypointControl:
    """One step = one attempt: a whole plan per robot, executed, then checked."""

    name = "waypoints"

    def __init__(self, scenario: Scenario, *, max_waypoints: int, strict: bool) -> None:
        self.scenario = scenario
        self.max_waypoints = max_waypoints
        self.strict = strict
        self.space = WaypointPlan(
            max_waypoints, scenario.workspace, scenario.horizon, max_vmax(scenario)
        )

    def run(
        self,
        task: Task,
        formula: Any,
        agent_names: list[str],
        actions: dict[int, Any],
        rejected: dict[int, str],
        new_world: WorldFactory,
    ) -> tuple[list[np.ndarray], Outcome]:
        """Read each robot's plan (a rejected one stands still), execute them all, judge."""
        plans: list[np.ndarray] = []
        for i, name in enumerate(agent_names):
            plan = None
            if i in actions:
                try:
                    plan = read_plan(
                        actions[i], name, task.starts[i], max_waypoints=self.max_waypoints
                    )
                except PlanError as exc:
                    if self.strict:
                        raise
                    rejected[i] = exc.reason
            plans.append(stand_still(task.starts[i]) if plan is None else plan)
        world = new_world()
        trajectories = execute_plans(world, plans)
        outcome = check(self.scenario, task, formula, plans, trajectories, world.contacts, rejected)
        return plans, outcome


class VelocityControl:
    """One step = ``substeps`` physics steps of one velocity command per robot.

    Holds the episode's world and samples; :meth:`start` begins an episode.
    """

    name = "velocity"

    def __init__(self, scenario: Scenario, *, strict: bool, dt: float, substeps: int) -> None:
        self.scenario = scenario
        self.strict = strict
        self.dt = dt
        self.substeps = substeps
        self.step_dt = substeps * dt
        vmax = max_vmax(scenario)
        self.space = spaces.Box(-vmax, vmax, shape=(2,), dtype=np.float32)
        self.world: World | None = None
        self.t = 0.0
        self._samples: list[list[tuple[float, float, float]]] = []
        self._formula: Any = None
        self._regions: dict[str, list[float]] = {}

    def start(
        self, task: Task, world: World, formula: Any, regions: dict[str, list[float]]
    ) -> None:
        """Begin an episode of ``task`` in ``world``, judged against ``formula``."""
        self.world = world
        self.t = 0.0
        self._samples = [[(float(x), float(y), 0.0)] for x, y in task.starts]
        self._formula, self._regions = formula, regions

    def robustness(self) -> float:
        """The task's robustness on the trajectory so far."""
        from planners.stl.robustness import robustness

        return float(robustness(self._formula, self.trajectories(), self._regions))

    def trajectories(self) -> list[np.ndarray]:
        """The episode so far, one ``(N, 3)`` array of ``(x, y, t)`` per robot."""
        return [np.array(s) for s in self._samples]

    def read(
        self, agent_names: list[str], actions: dict[int, Any], rejected: dict[int, str]
    ) -> np.ndarray:
        """The ``(n, 2)`` commands; a bad one raises (strict) or is rejected (robot stays)."""
        vel = np.zeros((self.scenario.n_agents, 2))
        for i, name in enumerate(agent_names):
            if i not in actions:
                continue
            try:
                v = np.asarray(actions[i], dtype=float)
                if v.shape != (2,):
                    raise ValueError(f"a velocity command is (vx, vy), got shape {v.shape}")
                if not np.all(np.isfinite(v)):
                    raise ValueError(f"the velocity command {v.tolist()} is not finite")
            except (TypeError, ValueError) as exc:
                if self.strict:
                    raise ValueError(f"{name}: {exc}") from None
                rejected[i] = str(exc)
                continue
            vel[i] = v
        return vel

    def advance(self, vel: np.ndarray) -> None:
        """Run the physics steps of one command, sampling every ``dt``."""
        world = self.world
        n0 = len(self._samples[0])
        for k in range(self.substeps):
            world.step(vel)
            t = round((n0 + k) * self.dt, 9)
            for i, (x, y) in enumerate(world.positions):
                self._samples[i].append((float(x), float(y), t))
        self.t = round(self.t + self.step_dt, 9)

    def judge(
        self,
        task: Task,
        rho: float,
        general: list[str],
        rejected: dict[int, str],
    ) -> tuple[Outcome, bool, bool]:
        """The step's outcome, whether it ended the episode (success or a violation), truncated.

        ``rho`` is the task's robustness on the trajectory so far.
        """
        trajectories = self.trajectories()
        n = self.scenario.n_agents
        violations = []
        for i in range(n):
            v = list(general)
            if i in rejected:
                v.append(f"command rejected: {rejected[i]}")
            v += contact_violations(self.world.contacts, i)
            violations.append(v)
        goal_misses = [
            goal_violation(self.scenario, None if task.goals is None else task.goals[i], tr)
            for i, tr in enumerate(trajectories)
        ]
        success = is_success(rho, [v + g for v, g in zip(violations, goal_misses, strict=True)])
        failed = any(violations)
        horizon = self.scenario.plan_horizon(task)
        truncated = not (success or failed) and self.t >= horizon - 1e-9
        if (failed or truncated) and not success:
            for v, g in zip(violations, goal_misses, strict=True):
                v += g
        return Outcome(success, rho, violations, [], trajectories), success or failed, truncated

    def finish(self, outcome: Outcome, formula: Any, task: Task) -> Outcome:
        """At the end of an episode: failed task parts and state sequences, as for plans."""
        from planners.stl.states import state_sequence

        inst = self.scenario.instances[task.instance]
        regions = inst.region_boxes()
        if not outcome.robustness > 0:
            outcome.task_failures = task_failures(formula, outcome.trajectories, regions)
        colors = {r.name: r.color for r in inst.regions}
        outcome.state_sequences = state_sequence(outcome.trajectories, regions, colors=colors)
        return outcome
