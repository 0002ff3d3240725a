"""The two control modes behind one interface: what an action is, how a step executes.

Every mode is a :class:`Control`: ``start(task, world, formula)`` begins an
episode in a world built by :meth:`Scenario.build_world`, ``step(actions,
general, rejected)`` runs one step and returns a :class:`StepResult` (the
checker's :class:`~autotamp_envs.checker.Outcome`, termination, the task parts'
robustness for the reward), and ``trajectories()``, ``positions``,
``velocities()`` and ``progress`` say where the episode stands, for the
observation and the picture. The environment runs the same pipeline for both
modes (read, execute, judge, reward, observe), as MPE2's world step does.

``waypoints`` (:class:`WaypointControl`): an action is one timed-waypoint plan
per robot; a step executes every plan in a fresh pymunk world and judges the
attempt with :func:`autotamp_envs.checker.check`; the episode ends on success
or after ``max_attempts``.

``velocity`` (:class:`VelocityControl`): an action is one velocity command per
robot, held for ``step_dt`` seconds (``substeps`` physics steps of ``dt``); the
world persists over the episode and the trajectory is sampled at the physics
rate, as plans are, so a region crossed within one step still counts. Each
step is judged by :func:`autotamp_envs.checker.judge_velocity`; the task's
robustness comes from one online monitor of its top-level parts
(:class:`planners.stl.PartsMonitor`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces

from autotamp_envs.checker import Outcome, check, judge_velocity, task_failures
from autotamp_envs.plans import PlanError, read_plan, stand_still
from autotamp_envs.scenario import Scenario, Task
from autotamp_envs.sim import World, execute_plans
from autotamp_envs.spaces import WaypointPlan
from autotamp_envs.task_progress import Progress
from autotamp_envs.text import attempt_head, episode_head

CONTROLS = ("waypoints", "velocity")


def max_vmax(scenario: Scenario) -> float:
    return scenario.layout_bounds().vmax


@dataclass
class StepResult:
    """What one step amounts to, before rewards and observations."""

    outcome: Outcome
    terminated: bool
    truncated: bool
    #: the step ends an attempt: ``info`` gets trajectories, plans, violations
    final: bool
    #: each top-level part's robustness so far (velocity; empty for plans)
    parts: list[float] = field(default_factory=list)


class Control(Protocol):
    """One control mode (see the module docstring)."""

    name: str
    space: spaces.Space
    #: robustness of the task so far (-inf before anything ran)
    rho: float
    parts: list[float]
    progress: Progress | None
    #: an episode is many steps of one attempt (velocity), not attempts (plans)
    continuous: bool
    #: attempts made (velocity: 1 once the episode has begun)
    attempt: int
    #: time in the episode (plans: 0, each attempt starts there)
    t: float
    plans: list[np.ndarray] | None

    def start(self, task: Task, world: World, formula: Any) -> None: ...

    def step(
        self, actions: dict[int, Any], general: list[str], rejected: dict[int, str]
    ) -> StepResult: ...

    def trajectories(self) -> list[np.ndarray] | None: ...

    @property
    def positions(self) -> np.ndarray: ...

    def velocities(self) -> np.ndarray: ...

    def feedback_head(self) -> tuple[str, int]: ...


class WaypointControl:
    """One step = one attempt: a whole plan per robot, executed, then checked."""

    name = "waypoints"
    continuous = False

    def __init__(
        self, scenario: Scenario, *, max_waypoints: int, strict: bool, dt: float, max_attempts: int
    ) -> None:
        self.scenario = scenario
        self.max_waypoints = max_waypoints
        self.strict = strict
        self.dt = dt
        self.max_attempts = max_attempts
        self.space = WaypointPlan(
            max_waypoints, scenario.workspace, scenario.horizon, max_vmax(scenario)
        )
        self.rho = -np.inf
        self.parts: list[float] = []
        self.progress: Progress | None = None
        self.attempt = 0
        self.t = 0.0  # plans start at t = 0 every attempt
        self.plans: list[np.ndarray] | None = None
        self._world: World | None = None
        self._trajectories: list[np.ndarray] | None = None

    def start(self, task: Task, world: World, formula: Any) -> None:
        self.task, self.formula, self._world = task, formula, world
        self.attempt, self.rho = 0, -np.inf
        self.plans = self._trajectories = None

    def step(
        self, actions: dict[int, Any], general: list[str], rejected: dict[int, str]
    ) -> StepResult:
        """Read each robot's plan (a rejected one stands still), execute them all, judge."""
        task = self.task
        plans: list[np.ndarray] = []
        for i in range(self.scenario.n_agents):
            plan = None
            if i in actions:
                try:
                    plan = read_plan(
                        actions[i],
                        f"agent_{i}",
                        task.starts[i],
                        max_waypoints=self.max_waypoints,
                        horizon=self.scenario.plan_horizon(task),
                    )
                except PlanError as exc:
                    if self.strict:
                        raise
                    rejected[i] = exc.reason
            plans.append(stand_still(task.starts[i]) if plan is None else plan)
        # the first attempt runs in the episode's world, later ones in fresh ones
        world = self._world or self.scenario.build_world(task, dt=self.dt)
        self._world = None
        trajectories = execute_plans(world, plans)
        outcome = check(
            self.scenario, task, self.formula, plans, trajectories, world.contacts, rejected
        )
        for v in outcome.violations:
            v[:0] = general
        outcome.success = outcome.success and not general
        self.attempt += 1
        self.plans, self._trajectories, self.rho = plans, outcome.trajectories, outcome.robustness
        done = outcome.success or self.attempt >= self.max_attempts
        return StepResult(outcome, done, False, True)

    def trajectories(self) -> list[np.ndarray] | None:
        """The last attempt's executed trajectories (None before the first)."""
        return self._trajectories

    @property
    def positions(self) -> np.ndarray:
        """The starts: a plan begins there every attempt."""
        return np.array(self.task.starts, dtype=float)

    def velocities(self) -> np.ndarray:
        return np.zeros((self.scenario.n_agents, 2))

    def feedback_head(self) -> tuple[str, int]:
        """The feedback's first line and the attempts left."""
        return attempt_head(self.attempt, self.max_attempts), self.max_attempts - self.attempt


class VelocityControl:
    """One step = ``substeps`` physics steps of one velocity command per robot.

    Holds the episode's world, its samples (a growing buffer), the task's
    online robustness and, with ``track_progress``, the task-progress
    features; :meth:`start` begins an episode.
    """

    name = "velocity"
    continuous = True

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
        self.plans = None
        self.attempt = 0  # a velocity episode is one attempt, begun by its first step
        self.t = 0.0
        self.rho = -np.inf
        self._buf = np.zeros((scenario.n_agents, 0, 3))
        self._len = 0
        self._monitor: Any = None
        self.parts: list[float] = []
        self._zero = np.zeros((scenario.n_agents, 2))

    def start(self, task: Task, world: World, formula: Any) -> None:
        """Begin an episode of ``task`` in ``world``, judged against ``formula``."""
        from planners.stl import PartsMonitor, conjuncts

        n = self.scenario.n_agents
        self.task, self.formula, self.world = task, formula, world
        inst = self.scenario.instances[task.instance]
        regions = inst.region_boxes()
        self.t, self.attempt = 0.0, 0
        cap = 1 + self.substeps * 64
        self._buf = np.zeros((n, cap, 3))
        self._buf[:, 0, :2] = task.starts
        self._len = 1
        # One monitor of the top-level parts: the task's robustness is their min (an
        # and-chain's), and the reward's potential their mean.
        self._monitor = PartsMonitor(conjuncts(formula), regions, n_agents=n)
        self._update([self._buf[i, :1] for i in range(n)])
        self.progress = None
        if self.track_progress:
            slots = self.scenario.layout_bounds().regions
            self.progress = Progress(
                list(regions.values()), list(regions), n, formula, self.scenario.horizon, slots
            )
            self.progress.update(self._buf[:, :1, :2].transpose(1, 0, 2), np.zeros(1))

    def trajectories(self) -> list[np.ndarray] | None:
        """The episode so far, one ``(N, 3)`` array of ``(x, y, t)`` per robot (views)."""
        if self.world is None:
            return None
        return [self._buf[i, : self._len] for i in range(self.scenario.n_agents)]

    @property
    def positions(self) -> np.ndarray:
        return self._buf[:, self._len - 1, :2]

    def velocities(self) -> np.ndarray:
        """Mean velocity over the last step (zero at the start)."""
        if self._len < 2:
            return self._zero
        back = min(self.substeps, self._len - 1)
        buf = self._buf
        return (buf[:, self._len - 1, :2] - buf[:, self._len - 1 - back, :2]) / (back * self.dt)

    def read(self, actions: dict[int, Any], rejected: dict[int, str]) -> np.ndarray:
        """The ``(n, 2)`` commands; a bad one raises (strict) or is rejected (robot stays)."""
        vel = np.zeros((self.scenario.n_agents, 2))
        for i, a in actions.items():
            try:
                v = np.asarray(a, dtype=float)
                if v.shape != (2,):
                    raise ValueError(f"a velocity command is (vx, vy), got shape {v.shape}")
                if not np.all(np.isfinite(v)):
                    raise ValueError(f"the velocity command {v.tolist()} is not finite")
            except (TypeError, ValueError) as exc:
                if self.strict:
                    raise ValueError(f"agent_{i}: {exc}") from None
                rejected[i] = str(exc)
                continue
            vel[i] = v
        return vel

    def step(
        self, actions: dict[int, Any], general: list[str], rejected: dict[int, str]
    ) -> StepResult:
        """Read the commands, run the physics, update the monitor, judge."""
        vel = self.read(actions, rejected)
        self.advance(vel)
        self.attempt = 1
        verdict = judge_velocity(
            self.scenario,
            self.task,
            self.rho,
            self.world.contacts,
            self.positions,
            self.t,
            general,
            rejected,
        )
        final = verdict.terminated or verdict.truncated
        outcome = verdict.outcome
        if final:
            self._finish(outcome)
        return StepResult(outcome, verdict.terminated, verdict.truncated, final, self.parts)

    def advance(self, vel: np.ndarray) -> None:
        """Run the physics steps of one command, sampling every ``dt``; update the monitor."""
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
        self._update(list(block))
        if self.progress is not None:
            self.progress.update(xy, times)

    def _update(self, rows: list[np.ndarray]) -> None:
        # rows are views of the buffer, built here: no validation needed
        self.parts = self._monitor.update(rows, check=False)
        self.rho = min(self.parts)

    def _finish(self, out: Outcome) -> None:
        """At the end of an episode: the trajectories, task failures and state sequences."""
        from planners.stl.states import state_sequence

        out.trajectories = [tr.copy() for tr in self.trajectories()]
        inst = self.scenario.instances[self.task.instance]
        regions = inst.region_boxes()
        if not out.robustness > 0:
            out.task_failures = task_failures(self.formula, out.trajectories, regions)
        colors = {r.name: r.color for r in inst.regions}
        out.state_sequences = state_sequence(out.trajectories, regions, colors=colors)

    def feedback_head(self) -> tuple[str, int]:
        return episode_head(self.t), 0
