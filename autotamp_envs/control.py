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
from dataclasses import dataclass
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
from autotamp_envs.task_progress import Progress

CONTROLS = ("waypoints", "velocity")

#: Builds the pymunk world of the current episode (a fresh one per call).
WorldFactory = Callable[[], World]


def max_vmax(scenario: Scenario) -> float:
    return scenario.layout_bounds().vmax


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
                        actions[i],
                        name,
                        task.starts[i],
                        max_waypoints=self.max_waypoints,
                        horizon=self.scenario.plan_horizon(task),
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


class _Recompute:
    """Robustness of the whole trajectory so far, recomputed (until an online monitor is there)."""

    def __init__(self, formula: Any, regions: dict[str, list[float]], source: Any) -> None:
        self.formula, self.regions, self.source = formula, regions, source

    def update(self, samples: Any) -> float:
        from planners.stl.robustness import robustness

        return float(robustness(self.formula, self.source(), self.regions))


def task_monitor(formula: Any, regions: dict[str, list[float]], n_agents: int, source: Any) -> Any:
    """An object whose ``update(new rows per robot)`` returns the robustness so far.

    ``planners.stl.OnlineMonitor`` where it exists (cost per step independent
    of the episode's length); else the offline robustness of ``source()``.
    """
    try:
        from planners.stl import OnlineMonitor
    except ImportError:
        return _Recompute(formula, regions, source)
    return OnlineMonitor(formula, regions, n_agents=n_agents)


@dataclass
class VelocityStep:
    """What one velocity step amounts to, before rewards and observations."""

    robustness: float
    success: bool
    violations: list[list[str]]
    collided: bool
    terminated: bool
    truncated: bool


class VelocityControl:
    """One step = ``substeps`` physics steps of one velocity command per robot.

    Holds the episode's world, its samples (a growing buffer), the task's
    online robustness and, with ``track_progress``, the task-progress
    features; :meth:`start` begins an episode.
    """

    name = "velocity"

    def __init__(
        self,
        scenario: Scenario,
        *,
        strict: bool,
        dt: float,
        substeps: int,
        track_progress: bool = False,
    ) -> None:
        self.scenario = scenario
        self.strict = strict
        self.dt = dt
        self.substeps = substeps
        self.step_dt = substeps * dt
        self.track_progress = track_progress
        vmax = max_vmax(scenario)
        self.space = spaces.Box(-vmax, vmax, shape=(2,), dtype=np.float32)
        self.world: World | None = None
        self.progress: Progress | None = None
        self.t = 0.0
        self.rho = -np.inf
        self._buf = np.zeros((scenario.n_agents, 0, 3))
        self._len = 0
        self._monitors: list[Any] = []
        self.parts: list[float] = []

    def start(
        self, task: Task, world: World, formula: Any, regions: dict[str, list[float]]
    ) -> None:
        """Begin an episode of ``task`` in ``world``, judged against ``formula``."""
        n = self.scenario.n_agents
        self.world = world
        self.t = 0.0
        cap = 1 + self.substeps * 64
        self._buf = np.zeros((n, cap, 3))
        self._buf[:, 0, :2] = task.starts
        self._len = 1
        # One monitor per top-level part: the task's robustness is their min (an
        # and-chain's), and the reward's potential their mean.
        from planners.stl import conjuncts

        self._monitors = [
            task_monitor(part, regions, n, self.trajectories) for part in conjuncts(formula)
        ]
        self._update([self._buf[i, :1] for i in range(n)])
        self.progress = None
        if self.track_progress:
            slots = self.scenario.layout_bounds().regions
            self.progress = Progress(
                list(regions.values()), list(regions), n, formula, self.scenario.horizon, slots
            )
            self.progress.update(self._buf[:, :1, :2].transpose(1, 0, 2), np.zeros(1))

    def trajectories(self) -> list[np.ndarray]:
        """The episode so far, one ``(N, 3)`` array of ``(x, y, t)`` per robot (views)."""
        return [self._buf[i, : self._len] for i in range(self.scenario.n_agents)]

    @property
    def positions(self) -> np.ndarray:
        return self._buf[:, self._len - 1, :2]

    def velocities(self) -> np.ndarray:
        """Mean velocity over the last step (zero at the start)."""
        if self._len < 2:
            return np.zeros((self.scenario.n_agents, 2))
        back = min(self.substeps, self._len - 1)
        buf = self._buf
        return (buf[:, self._len - 1, :2] - buf[:, self._len - 1 - back, :2]) / (back * self.dt)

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
        """Run the physics steps of one command, sampling every ``dt``; update the monitors."""
        k, n0 = self.substeps, self._len
        xy = self.world.advance(vel, k)  # (k, n, 2)
        times = np.round((n0 + np.arange(k)) * self.dt, 9)
        if n0 + k > self._buf.shape[1]:
            grown = np.zeros((self._buf.shape[0], 2 * (n0 + k), 3))
            grown[:, :n0] = self._buf[:, :n0]
            self._buf = grown
        block = self._buf[:, n0 : n0 + k]
        block[:, :, :2] = xy.transpose(1, 0, 2)
        block[:, :, 2] = times
        self._len = n0 + k
        self.t = round(self.t + self.step_dt, 9)
        self._update([block[i] for i in range(len(block))])
        if self.progress is not None:
            self.progress.update(xy, times)

    def _update(self, rows: list[np.ndarray]) -> None:
        # Views of the buffer: rows already written are never changed.
        self.parts = [float(m.update(rows)) for m in self._monitors]
        self.rho = min(self.parts)

    def judge(self, task: Task, general: list[str], rejected: dict[int, str]) -> VelocityStep:
        """The checker's rules on the episode so far: contacts end it, success needs the goals."""
        n = self.scenario.n_agents
        contacts = self.world.contacts
        violations = []
        for i in range(n):
            v = list(general)
            if i in rejected:
                v.append(f"command rejected: {rejected[i]}")
            if contacts:
                v += contact_violations(contacts, i)
            violations.append(v)
        last = self._buf[:, self._len - 1 : self._len]
        goal_misses = [
            goal_violation(self.scenario, None if task.goals is None else task.goals[i], last[i])
            for i in range(n)
        ]
        success = is_success(
            self.rho, [v + g for v, g in zip(violations, goal_misses, strict=True)]
        )
        failed = any(violations)
        truncated = not (success or failed) and self.t >= self.scenario.plan_horizon(task) - 1e-9
        if (failed or truncated) and not success:
            for v, g in zip(violations, goal_misses, strict=True):
                v += g
        return VelocityStep(
            self.rho, success, violations, bool(contacts), success or failed, truncated
        )

    def outcome(self, step: VelocityStep, formula: Any, task: Task, final: bool) -> Outcome:
        """The step as an :class:`Outcome`; at the end of an episode with task failures and
        state sequences, as for plans."""
        trajectories = [tr.copy() for tr in self.trajectories()] if final else []
        out = Outcome(step.success, step.robustness, step.violations, [], trajectories)
        if not final:
            return out
        from planners.stl.states import state_sequence

        inst = self.scenario.instances[task.instance]
        regions = inst.region_boxes()
        if not out.robustness > 0:
            out.task_failures = task_failures(formula, trajectories, regions)
        colors = {r.name: r.color for r in inst.regions}
        out.state_sequences = state_sequence(trajectories, regions, colors=colors)
        return out
