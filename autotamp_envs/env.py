"""The API layer: one PettingZoo ``ParallelEnv`` core, and a Gymnasium ``Env`` for one robot.

Everything scenario-specific comes from a :class:`~autotamp_envs.scenario.Scenario`;
physics from :mod:`autotamp_envs.sim`, judging from :mod:`autotamp_envs.checker`,
the text from :mod:`autotamp_envs.text`, pictures from :mod:`autotamp_envs.render`.
See docs/environments.md for the observation, the two control modes, the
checker and the feedback.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from autotamp_envs.checker import Outcome, check, contact_violations, goal_violation
from autotamp_envs.plans import MAX_WAYPOINTS, PlanError, read_plan, stand_still
from autotamp_envs.scenario import Instance, Scenario, Task
from autotamp_envs.sim import World, execute_plans
from autotamp_envs.spaces import WaypointPlan
from autotamp_envs.text import CHARSET, MAX_TEXT_LENGTH, describe

CONTROLS = ("waypoints", "velocity")
FEEDBACKS = ("physical", "full")
RENDER_MODES = ("rgb_array", "human")


def _scenario(scenario: str | Scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    from autotamp_envs import get_scenario

    return get_scenario(scenario)


class AutoTAMPParallelEnv(ParallelEnv):
    """An AutoTAMP scenario as a PettingZoo ``ParallelEnv`` (all six scenarios).

    Description
        The robots of a scenario (1 to 4 discs) must carry out a task given in
        natural language in a 2D map of named box regions and walls. See
        docs/environments.md.

    Action Space
        ``control="waypoints"``: per agent a :class:`~autotamp_envs.spaces.WaypointPlan`,
        an ``(N, 3)`` array of ``(x, y, t)`` rows; one step executes the whole plan.
        ``control="velocity"``: per agent ``Box(-vmax, vmax, (2,))``, a velocity
        command (clipped to speed vmax) held for ``step_dt`` seconds.

    Observation
        ``Dict`` with ``"text"`` (the description an LLM reads, with feedback
        after a failed attempt) and numeric parts: ``positions``, ``goals``,
        ``goal_mask``, ``regions``, ``region_mask``, ``obstacles``,
        ``obstacle_mask``, ``time``, ``agent``.

    Rewards
        Waypoints: 1 on success, else 0. Velocity: the change of the task's
        robustness over the step (clipped to +-the workspace diagonal).

    Termination
        Waypoints: on success, or when ``max_attempts`` attempts failed.
        Velocity: on success or a collision; truncated at the time limit (or
        the horizon where there is none).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "autotamp_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: str | Scenario,
        *,
        instance: int | str | None = 0,
        control: str = "waypoints",
        max_attempts: int = 1,
        feedback: str = "physical",
        render_mode: str | None = None,
        strict: bool = True,
        max_waypoints: int = MAX_WAYPOINTS,
        dt: float = 0.01,
        step_dt: float = 0.1,
    ) -> None:
        self.scenario = _scenario(scenario)
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {CONTROLS}, got {control!r}")
        if feedback not in FEEDBACKS:
            raise ValueError(f"feedback must be one of {FEEDBACKS}, got {feedback!r}")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}"
            )
        if int(max_attempts) < 1:
            raise ValueError(f"max_attempts must be at least 1, got {max_attempts!r}")
        if not (int(max_waypoints) >= 1):
            raise ValueError(f"max_waypoints must be at least 1, got {max_waypoints!r}")
        if not (dt > 0 and step_dt >= dt):
            raise ValueError(f"need 0 < dt <= step_dt, got dt={dt!r}, step_dt={step_dt!r}")
        self.instance_choice = None if instance is None else self.scenario.instance_index(instance)
        self.control = control
        self.max_attempts = int(max_attempts)
        self.feedback = feedback
        self.render_mode = render_mode
        self.strict = bool(strict)
        self.max_waypoints = int(max_waypoints)
        self.dt = float(dt)
        self.substeps = max(1, round(float(step_dt) / self.dt))
        self.step_dt = self.substeps * self.dt
        n = self.scenario.n_agents
        self.possible_agents = [f"agent_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._obs_spaces = {a: self._make_obs_space() for a in self.possible_agents}
        self._act_spaces = {a: self._make_action_space() for a in self.possible_agents}
        self._rng: np.random.Generator | None = None
        self.task: Task | None = None
        self.formula: Any = None
        self._window: Any = None
        self._clear_episode()

    # --- spaces ---------------------------------------------------------------

    def _bounds(self) -> tuple[float, float]:
        x0, x1, y0, y1 = self.scenario.workspace
        return min(x0, y0) - 1.0, max(x1, y1) + 1.0

    def _make_obs_space(self) -> spaces.Dict:
        lo, hi = self._bounds()
        n = self.scenario.n_agents
        n_regions = max(len(i.regions) for i in self.scenario.instances)
        n_obstacles = max(len(i.obstacles) for i in self.scenario.instances)

        def boxes(k: int, cols: int) -> spaces.Box:
            return spaces.Box(lo, hi, shape=(k, cols), dtype=np.float32)

        return spaces.Dict(
            {
                "text": spaces.Text(MAX_TEXT_LENGTH, min_length=0, charset=CHARSET),
                "positions": boxes(n, 2),
                "goals": boxes(n, 2),
                "goal_mask": spaces.MultiBinary(n),
                "regions": boxes(n_regions, 4),
                "region_mask": spaces.MultiBinary(n_regions),
                "obstacles": boxes(n_obstacles, 4),
                "obstacle_mask": spaces.MultiBinary(n_obstacles),
                "time": spaces.Box(0.0, self.scenario.horizon, shape=(1,), dtype=np.float32),
                "agent": spaces.Discrete(n),
            }
        )

    def _make_action_space(self) -> spaces.Space:
        vmax = max(i.vmax for i in self.scenario.instances)
        if self.control == "velocity":
            return spaces.Box(-vmax, vmax, shape=(2,), dtype=np.float32)
        return WaypointPlan(
            self.max_waypoints, self.scenario.workspace, self.scenario.horizon, vmax
        )

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_spaces[agent]

    # --- episode state --------------------------------------------------------

    def _clear_episode(self) -> None:
        self._attempt = 0
        self._feedback_lines: list[str] = []
        self._plans: list[np.ndarray] | None = None
        self._trajectories: list[np.ndarray] | None = None
        self._outcome: Outcome | None = None
        self._world: World | None = None
        self._samples: list[list[tuple[float, float, float]]] = []
        self._t = 0.0
        self._rho = 0.0
        self._done = False

    @property
    def instance(self) -> Instance:
        """The geometry of the current episode."""
        if self.task is None:
            raise RuntimeError("call reset() first")
        return self.scenario.instances[self.task.instance]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
        """Start an episode: dataset case ``options["case"]``, else a default task from the seed."""
        if seed is not None or self._rng is None:
            self._rng, _ = seeding.np_random(seed)
        return self.reset_with(self._rng, options)

    def reset_with(
        self, rng: np.random.Generator, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
        """:meth:`reset` drawing from ``rng`` (the Gymnasium wrapper passes its ``np_random``)."""
        case = (options or {}).get("case")
        if case is not None:
            task = self._case_task(case)
        else:
            idx = self.instance_choice
            if idx is None:
                idx = int(rng.integers(len(self.scenario.instances)))
            task = self.scenario.default_task(idx, rng)
        self._start(task)
        infos = {
            a: {
                "attempt": 0,
                "instance": self.instance.name,
                "case": task.case,
                "time_limit": task.time_limit,
            }
            for a in self.agents
        }
        obs = self._observations()
        if self.render_mode == "human":
            self.render()
        return obs, infos

    def _case_task(self, case: Any) -> Task:
        if importlib.util.find_spec("autotamp_envs.dataset") is None:
            raise RuntimeError(
                f"reset(options={{'case': {case!r}}}) needs the dataset module "
                "autotamp_envs.dataset, which is not part of this installation yet; "
                "reset without a case to get the scenario's default task"
            )
        from autotamp_envs import dataset

        item = dataset.case_for(self.scenario.name, case)  # an index or a case id
        task = item if isinstance(item, Task) else getattr(item, "task", None)
        if not isinstance(task, Task):
            raise TypeError(f"dataset case {case!r} is not (and has no .task that is) a Task")
        return task

    def _start(self, task: Task) -> None:
        from planners.stl import parse

        if len(task.starts) != self.scenario.n_agents:
            raise ValueError(
                f"task has {len(task.starts)} starts for {self.scenario.n_agents} robot(s)"
            )
        self.scenario.instance_index(task.instance)
        inst = self.scenario.instances[task.instance]
        self.task = task
        self.formula = parse(task.formula, inst.region_boxes(), n_agents=self.scenario.n_agents)
        self.agents = self.possible_agents[:]
        self._clear_episode()
        if self.control == "velocity":
            self._world = self._new_world()
            self._samples = [[(x, y, 0.0)] for x, y in task.starts]
            self._rho = self._clipped(self._velocity_robustness())

    def _new_world(self) -> World:
        inst = self.instance
        return World(
            self.scenario.workspace,
            [(o.name, o.box) for o in inst.obstacles],
            self.scenario.radius,
            self.task.starts,
            vmax=inst.vmax,
            dt=self.dt,
            agent_names=self.possible_agents,
        )

    # --- stepping -------------------------------------------------------------

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Execute one plan per robot (waypoints) or one ``step_dt`` of velocities."""
        if self.task is None or self._done:
            raise RuntimeError("the episode is over (or never started): call reset()")
        if self.control == "waypoints":
            return self._step_waypoints(actions)
        return self._step_velocity(actions)

    def _sort_actions(self, actions: Any) -> tuple[dict[int, Any], list[str], dict[int, str]]:
        """Actions by agent index; general problems (unknown names); missing agents."""
        if not isinstance(actions, Mapping):
            raise ValueError(
                f"actions must be a dict from agent name ({', '.join(self.possible_agents)}) "
                f"to its action, got {type(actions).__name__}"
            )
        general, by_index, missing = [], {}, {}
        for name, action in actions.items():
            if name not in self.possible_agents:
                msg = (
                    f"unknown agent name {name!r}; the agents are {', '.join(self.possible_agents)}"
                )
                if self.strict:
                    raise ValueError(msg)
                general.append(msg)
            else:
                by_index[self.possible_agents.index(name)] = action
        for i, name in enumerate(self.possible_agents):
            if i not in by_index:
                if self.strict:
                    raise ValueError(f"no action given for {name}")
                missing[i] = "no action was given"
        return by_index, general, missing

    def _step_waypoints(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        task = self.task
        by_index, general, rejected = self._sort_actions(actions)
        plans: list[np.ndarray] = []
        for i, name in enumerate(self.possible_agents):
            plan = None
            if i in by_index:
                try:
                    plan = read_plan(
                        by_index[i],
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
        world = self._new_world()
        trajectories = execute_plans(world, plans)
        outcome = check(
            self.scenario, task, self.formula, plans, trajectories, world.contacts, rejected
        )
        for v in outcome.violations:
            v[:0] = general
        outcome.success = outcome.success and not general
        self._attempt += 1
        self._plans, self._trajectories, self._outcome = plans, trajectories, outcome
        done = outcome.success or self._attempt >= self.max_attempts
        self._feedback_lines = [] if outcome.success else self._feedback_text(outcome)
        return self._finish_step(outcome, 1.0 if outcome.success else 0.0, done, False)

    def _read_velocities(self, by_index: dict[int, Any], rejected: dict[int, str]) -> np.ndarray:
        vel = np.zeros((self.scenario.n_agents, 2))
        for i, name in enumerate(self.possible_agents):
            if i not in by_index:
                continue
            try:
                v = np.asarray(by_index[i], dtype=float)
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

    def _step_velocity(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        task, world = self.task, self._world
        by_index, general, rejected = self._sort_actions(actions)
        vel = self._read_velocities(by_index, rejected)
        # Sampled at the physics rate, as plans are: a region crossed within one
        # step still shows in the robustness.
        n0 = len(self._samples[0])
        for k in range(self.substeps):
            world.step(vel)
            t = round((n0 + k) * self.dt, 9)
            for i, (x, y) in enumerate(world.positions):
                self._samples[i].append((float(x), float(y), t))
        self._t = round(self._t + self.step_dt, 9)
        trajectories = [np.array(s) for s in self._samples]
        violations = []
        for i in range(self.scenario.n_agents):
            v = list(general)
            if i in rejected:
                v.append(f"command rejected: {rejected[i]}")
            v += contact_violations(world.contacts, i)
            violations.append(v)
        rho = self._velocity_robustness(trajectories)
        at_goals = all(
            not goal_violation(self.scenario, None if task.goals is None else task.goals[i], tr)
            for i, tr in enumerate(trajectories)
        )
        success = rho > 0 and at_goals and not any(violations)
        failed = any(violations)
        truncated = not (success or failed) and self._t >= self.scenario.plan_horizon(task) - 1e-9
        done = success or failed or truncated
        if done and not success:
            for i, tr in enumerate(trajectories):
                goal = None if task.goals is None else task.goals[i]
                violations[i] += goal_violation(self.scenario, goal, tr)
        outcome = Outcome(success, rho, violations, [], trajectories)
        if done:
            outcome = self._final_velocity_outcome(outcome)
        reward = self._clipped(rho) - self._rho
        self._rho = self._clipped(rho)
        self._trajectories, self._outcome = trajectories, outcome
        self._attempt = 1  # a velocity episode is one attempt
        self._feedback_lines = self._feedback_text(outcome) if done and not success else []
        return self._finish_step(outcome, float(reward), success or failed, truncated)

    def _final_velocity_outcome(self, outcome: Outcome) -> Outcome:
        """At the end of a velocity episode: task failures and state sequences, as for plans."""
        from autotamp_envs.checker import task_failures
        from planners.stl.states import state_sequence

        inst = self.instance
        regions = inst.region_boxes()
        if not outcome.robustness > 0:
            outcome.task_failures = task_failures(self.formula, outcome.trajectories, regions)
        colors = {r.name: r.color for r in inst.regions}
        outcome.state_sequences = state_sequence(outcome.trajectories, regions, colors=colors)
        return outcome

    def _velocity_robustness(self, trajectories: list[np.ndarray] | None = None) -> float:
        from planners.stl.robustness import robustness

        if trajectories is None:
            trajectories = [np.array(s) for s in self._samples]
        return float(robustness(self.formula, trajectories, self.instance.region_boxes()))

    def _clipped(self, rho: float) -> float:
        x0, x1, y0, y1 = self.scenario.workspace
        diag = math.hypot(x1 - x0, y1 - y0)
        return float(np.clip(rho, -diag, diag))

    def _finish_step(
        self, outcome: Outcome, reward: float, terminated: bool, truncated: bool
    ) -> tuple[dict, dict, dict, dict, dict]:
        agents = self.agents[:]
        done = terminated or truncated
        infos = {}
        for i, a in enumerate(agents):
            infos[a] = {
                "success": bool(outcome.success),
                "robustness": float(outcome.robustness),
                "violations": list(outcome.violations[i]),
                "task_failures": list(outcome.task_failures),
                "trajectory": outcome.trajectories[i].copy(),
                "state_sequence": (
                    [list(s) for s in outcome.state_sequences[i]] if outcome.state_sequences else []
                ),
                "attempt": self._attempt,
                "plan": None if self._plans is None else self._plans[i].copy(),
            }
        obs = self._observations()
        rewards = {a: reward for a in agents}
        terms = {a: bool(terminated) for a in agents}
        truncs = {a: bool(truncated) for a in agents}
        if done:
            self._done = True
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terms, truncs, infos

    # --- feedback and observations -----------------------------------------------

    def _feedback_text(self, outcome: Outcome) -> list[str]:
        """The lines the next observation shows about a failed attempt."""
        if self.control == "waypoints":
            head = f"Feedback: attempt {self._attempt} of {self.max_attempts} failed."
        else:
            head = f"Feedback: the episode failed at t = {self._t:g} s."
        lines = [head]
        for name, v in zip(self.possible_agents, outcome.violations, strict=True):
            lines += [f"  {name} {item}" for item in v]
        if self.feedback == "full":
            lines += [f"  task part {item}" for item in outcome.task_failures]
        elif not any(outcome.violations):
            lines.append(
                "  The plan was executed without collisions or limit violations, "
                "but the task was not accomplished."
            )
        left = self.max_attempts - self._attempt
        if self.control == "waypoints" and left > 0:
            lines.append(f"Attempts left: {left}.")
        return lines

    def _positions(self) -> np.ndarray:
        if self._world is not None:
            return self._world.positions
        return np.array(self.task.starts, dtype=float)

    def _observations(self) -> dict[str, dict[str, Any]]:
        task, inst = self.task, self.instance
        text = describe(
            self.scenario,
            task,
            self.possible_agents,
            max_waypoints=self.max_waypoints,
            feedback=self._feedback_lines,
        )
        space = self._obs_spaces[self.possible_agents[0]]
        n_regions = space["regions"].shape[0]
        n_obstacles = space["obstacles"].shape[0]
        n = self.scenario.n_agents
        positions = self._positions()
        goals = np.array(task.starts, dtype=float)  # a robot without a goal: its start
        goal_mask = np.zeros(n, dtype=np.int8)
        for i in range(n):
            if task.goals is not None and task.goals[i] is not None:
                goals[i], goal_mask[i] = task.goals[i], 1
            elif task.goal_regions is not None and task.goal_regions[i] is not None:
                b = inst.region(task.goal_regions[i]).box
                goals[i], goal_mask[i] = ((b[0] + b[1]) / 2, (b[2] + b[3]) / 2), 1
        regions = np.zeros((n_regions, 4), dtype=np.float32)
        regions[: len(inst.regions)] = [r.box for r in inst.regions]
        obstacles = np.zeros((n_obstacles, 4), dtype=np.float32)
        obstacles[: len(inst.obstacles)] = [o.box for o in inst.obstacles]
        lo, hi = self._bounds()
        out = {}
        for i, a in enumerate(self.possible_agents):
            out[a] = {
                "text": text,
                "positions": np.clip(positions, lo, hi).astype(np.float32),
                "goals": np.clip(goals, lo, hi).astype(np.float32),
                "goal_mask": goal_mask.copy(),
                "regions": regions.copy(),
                "region_mask": (np.arange(n_regions) < len(inst.regions)).astype(np.int8),
                "obstacles": obstacles.copy(),
                "obstacle_mask": (np.arange(n_obstacles) < len(inst.obstacles)).astype(np.int8),
                "time": np.array([min(self._t, self.scenario.horizon)], dtype=np.float32),
                "agent": np.int64(i),
            }
        return out

    def observe_text(self) -> str:
        """The current text observation (what an LLM would be shown now)."""
        return describe(
            self.scenario,
            self.task,
            self.possible_agents,
            max_waypoints=self.max_waypoints,
            feedback=self._feedback_lines,
        )

    # --- helpers for methods ----------------------------------------------------

    def planning_problem(self, formula: Any) -> Any:
        """A ``planners.PlanningProblem`` for ``formula`` in the current episode."""
        if self.task is None:
            raise RuntimeError("call reset() first")
        return self.scenario.planning_problem(formula, self.task)

    # --- rendering --------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """An RGB image of the map, plans and executed trajectories (``rgb_array``), or a window."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; nothing to draw")
            return None
        if self.task is None:
            raise RuntimeError("call reset() before render()")
        from autotamp_envs.render import draw_frame

        trajectories = self._trajectories
        if self.control == "velocity" and self._samples:
            trajectories = [np.array(s) for s in self._samples]
        status = (
            None if self._outcome is None else ("success" if self._outcome.success else "failed")
        )
        positions = self._positions()
        if trajectories is not None:  # show where the robots got to
            positions = np.array([tr[-1, :2] for tr in trajectories])
        frame = draw_frame(
            self.scenario,
            self.task,
            plans=self._plans,
            trajectories=trajectories,
            positions=positions,
            status=status,
            attempt=self._attempt,
        )
        if self.render_mode == "rgb_array":
            return frame
        from autotamp_envs.render import Window

        if self._window is None:
            self._window = Window(f"autotamp {self.scenario.name}")
        self._window.show(frame)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None


class AutoTAMPEnv(gym.Env):
    """A single-robot AutoTAMP scenario (HouseWorld1/2, ChipsChallenge) as a Gymnasium ``Env``.

    Same observation, actions, rewards and termination as
    :class:`AutoTAMPParallelEnv` for its one agent, ``agent_0``; ``info`` is that
    agent's info. Keyword arguments are the parallel env's.
    """

    metadata = AutoTAMPParallelEnv.metadata

    def __init__(self, scenario: str | Scenario, **kwargs: Any) -> None:
        core = AutoTAMPParallelEnv(scenario, **kwargs)
        if core.scenario.n_agents != 1:
            raise ValueError(
                f"{core.scenario.name} has {core.scenario.n_agents} robots: use "
                f"autotamp_envs.parallel_env({core.scenario.name!r})"
            )
        self.core = core
        self.agent = core.possible_agents[0]
        self.observation_space = core.observation_space(self.agent)
        self.action_space = core.action_space(self.agent)
        self.render_mode = core.render_mode

    @property
    def scenario(self) -> Scenario:
        return self.core.scenario

    @property
    def task(self) -> Task | None:
        return self.core.task

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        obs, infos = self.core.reset_with(self.np_random, options)
        return obs[self.agent], infos[self.agent]

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        obs, rewards, terms, truncs, infos = self.core.step({self.agent: action})
        a = self.agent
        return obs[a], float(rewards[a]), terms[a], truncs[a], infos[a]

    def render(self) -> np.ndarray | None:
        return self.core.render()

    def close(self) -> None:
        self.core.close()

    def planning_problem(self, formula: Any) -> Any:
        """A ``planners.PlanningProblem`` for ``formula`` in the current episode."""
        return self.core.planning_problem(formula)
