"""The API layer: one PettingZoo ``ParallelEnv`` core, and a Gymnasium ``Env`` for one robot.

Glue only: everything scenario-specific comes from a
:class:`~autotamp_envs.scenario.Scenario`; the action and its execution from
:mod:`autotamp_envs.control`, the observation from
:mod:`autotamp_envs.observation`, the reward from :mod:`autotamp_envs.reward`,
judging from :mod:`autotamp_envs.checker`, the text and feedback wording from
:mod:`autotamp_envs.text`, pictures from :mod:`autotamp_envs.render`.
See docs/environments.md for the observation, the two control modes, the
checker and the feedback.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.wrappers import PassiveEnvChecker
from pettingzoo import ParallelEnv

from autotamp_envs.checker import Outcome
from autotamp_envs.control import CONTROLS, Control, StepResult, VelocityControl, WaypointControl
from autotamp_envs.observation import OBSERVATIONS, ArrayObservation, DictObservation
from autotamp_envs.plans import MAX_WAYPOINTS
from autotamp_envs.registry import get_scenario
from autotamp_envs.reward import REWARDS, step_reward, task_potential
from autotamp_envs.scenario import Instance, Scenario, Task, max_velocity_steps
from autotamp_envs.sim import World
from autotamp_envs.text import describe, feedback_lines

FEEDBACKS = ("physical", "full")
RENDER_MODES = ("rgb_array", "human")


def _scenario(scenario: str | Scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    return get_scenario(scenario)


def _case_key(options: Any) -> int | str | None:
    """The dataset case asked for in ``reset(options=...)``, checked; ``None`` for none.

    Other keys are left alone (wrappers and test suites pass their own).
    """
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise ValueError(
            "reset options must be a dict such as {'case': 3} or {'case': 'Wall/i1/t01/p01/s1'}, "
            f"got {type(options).__name__} {options!r}"
        )
    case = options.get("case")
    if case is None or isinstance(case, str):
        return case
    if isinstance(case, (int, np.integer)) and not isinstance(case, (bool, np.bool_)):
        return int(case)
    raise ValueError(
        "reset option 'case' is a dataset index (an integer) or a case id (a string), "
        f"got {type(case).__name__} {case!r}"
    )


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
        observation: str = "dict",
        reward: str | None = None,
    ) -> None:
        self.scenario = _scenario(scenario)
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {CONTROLS}, got {control!r}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
        if reward is not None and reward not in REWARDS:
            raise ValueError(f"reward must be None or one of {REWARDS}, got {reward!r}")
        if control == "waypoints" and reward == "robustness":
            raise ValueError(
                "reward='robustness' is for control='velocity'; a waypoints attempt is "
                "rewarded 1 on success (reward='sparse')"
            )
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
        self.observation = observation
        self.reward = reward or ("robustness" if control == "velocity" else "sparse")
        self._observer: DictObservation | ArrayObservation = (
            DictObservation(self.scenario)
            if observation == "dict"
            else ArrayObservation(self.scenario, per_agent=True)
        )
        if control == "velocity":
            self._control: Control = VelocityControl(
                self.scenario,
                strict=self.strict,
                dt=self.dt,
                substeps=self.substeps,
                track_progress=observation == "array",
            )
        else:
            self._control = WaypointControl(
                self.scenario,
                max_waypoints=self.max_waypoints,
                strict=self.strict,
                dt=self.dt,
                max_attempts=self.max_attempts,
            )
        # One space object per agent, so that seeding one leaves the others alone.
        self._obs_spaces = {a: copy.deepcopy(self._observer.space) for a in self.possible_agents}
        self._act_spaces = {a: copy.deepcopy(self._control.space) for a in self.possible_agents}
        self._rng: np.random.Generator | None = None
        self.task: Task | None = None
        self.formula: Any = None
        self._window: Any = None
        self._text_key: Any = None
        self._text = ""
        self._static: Any = None
        self._clear_episode()

    @property
    def max_steps(self) -> int:
        """The most steps an episode can last with these settings (any instance or task).

        Waypoints: ``max_attempts``. Velocity: the longest time allowed (the
        scenario's horizon, or its instances' fixed time limits where every
        instance has one) over ``step_dt``; a task with a shorter limit is
        truncated earlier by the env itself.
        """
        if self.control == "waypoints":
            return self.max_attempts
        return max_velocity_steps(self.scenario, self.step_dt)

    def _use_joint_observation(self) -> None:
        """One observation for the whole team (the Gymnasium form): no per-robot index."""
        if isinstance(self._observer, ArrayObservation):
            self._observer = ArrayObservation(self.scenario, per_agent=False)
            self._obs_spaces = {
                a: copy.deepcopy(self._observer.space) for a in self.possible_agents
            }

    # --- spaces ---------------------------------------------------------------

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
        self._t = 0.0
        self._potential = 0.0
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
        """:meth:`reset` drawing from ``rng`` (the Gymnasium wrapper passes its ``np_random``).

        A reset that fails (bad options, unknown case) raises ``ValueError`` and
        leaves the env as it was: an episode in progress goes on.
        """
        task = self.draw_task(rng, options)
        self._start(task)
        # The fixed-shape entries of every step's info, so vector envs see the same keys.
        rho = self._control.rho
        infos = {
            a: {
                "success": False,
                "robustness": float(rho),
                "attempt": 0,
                "time": 0.0,
                "collided": False,
                "reward_terms": {"shaping": 0.0, "success": 0.0, "collision": 0.0},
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

    def draw_task(self, rng: np.random.Generator, options: dict[str, Any] | None) -> Task:
        """The task of a reset: dataset case ``options["case"]``, else a default task
        drawn from ``rng`` (on the fixed instance, or one drawn first)."""
        case = _case_key(options)
        if case is not None:
            return self._case_task(case)
        idx = self.instance_choice
        if idx is None:
            idx = int(rng.integers(len(self.scenario.instances)))
        return self.scenario.default_task(idx, rng)

    def _case_task(self, case: int | str) -> Task:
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
        inst = self.scenario.instances[self.scenario.instance_index(task.instance)]
        formula = parse(task.formula, inst.region_boxes(), n_agents=self.scenario.n_agents)
        self.task, self.formula = task, formula
        self.agents = self.possible_agents[:]
        self._clear_episode()
        self._static = self._observer.static_part(task)
        self._control.start(task, self._new_world(), formula)
        self._potential = self._current_potential()

    def _new_world(self) -> World:
        return self.scenario.build_world(self.task, dt=self.dt, agent_names=self.possible_agents)

    # --- stepping -------------------------------------------------------------

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Execute one plan per robot (waypoints) or one ``step_dt`` of velocities.

        A bad action raises ``ValueError`` (``strict=True``) before anything
        runs, so the episode can go on with a corrected one.
        """
        if self.task is None or self._done:
            raise RuntimeError("the episode is over (or never started): call reset()")
        ctl = self._control
        by_index, general, rejected = self._sort_actions(actions)
        result = ctl.step(by_index, general, rejected)
        outcome = result.outcome
        self._t, self._attempt = ctl.t, ctl.attempt
        self._plans = ctl.plans
        self._outcome = outcome
        if result.final:
            self._trajectories = outcome.trajectories
        before, self._potential = self._potential, self._current_potential()
        reward, terms = step_reward(
            self.reward, ctl.continuous, before, self._potential, outcome.success, outcome.collided
        )
        self._feedback_lines = self._feedback_text(outcome) if result.final else []
        return self._finish_step(result, reward, terms)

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

    def _current_potential(self) -> float:
        ctl = self._control
        return task_potential(self.scenario, self.task, ctl.parts, ctl.positions)

    def _finish_step(
        self, result: StepResult, reward: float, terms: dict[str, float]
    ) -> tuple[dict, dict, dict, dict, dict]:
        """Per-robot results. ``info`` always has fixed-shape entries; a step that ends an
        attempt (``final``) adds the trajectory, plan, violations, failed task parts and
        state sequence."""
        agents = self.agents[:]
        outcome, final = result.outcome, result.final
        terminated, truncated = result.terminated, result.truncated
        done = terminated or truncated
        collided = outcome.collided
        infos = {}
        for i, a in enumerate(agents):
            info: dict[str, Any] = {
                "success": bool(outcome.success),
                "robustness": float(outcome.robustness),
                "attempt": self._attempt,
                "time": float(self._t),
                "collided": bool(collided),
                "reward_terms": dict(terms),
            }
            if final:
                info["violations"] = list(outcome.violations[i])
                info["task_failures"] = list(outcome.task_failures)
                info["trajectory"] = outcome.trajectories[i].copy()
                info["state_sequence"] = (
                    [list(s) for s in outcome.state_sequences[i]] if outcome.state_sequences else []
                )
                info["plan"] = None if self._plans is None else self._plans[i].copy()
            infos[a] = info
        obs = self._observations()
        rewards = {a: reward for a in agents}
        term_flags = {a: bool(terminated) for a in agents}
        truncs = {a: bool(truncated) for a in agents}
        if done:
            self._done = True
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rewards, term_flags, truncs, infos

    # --- feedback and observations -----------------------------------------------

    def _feedback_text(self, outcome: Outcome) -> list[str]:
        """The lines the next observation shows about a failed attempt (none after success)."""
        if outcome.success:
            return []
        head, attempts_left = self._control.feedback_head()
        return feedback_lines(
            self.possible_agents,
            outcome.violations,
            outcome.task_failures,
            head=head,
            full=self.feedback == "full",
            attempts_left=attempts_left,
        )

    def trajectories(self) -> list[np.ndarray]:
        """The episode's executed trajectory so far, one ``(N, 3)`` array per robot (copies).

        Velocity mode: every sample up to now; waypoints: the last attempt's.
        """
        got = self._control.trajectories()
        if got is not None:
            return [tr.copy() for tr in got]
        return [np.array([[x, y, 0.0]]) for x, y in self.task.starts]

    @property
    def positions(self) -> np.ndarray:
        """Where the robots are now, ``(n, 2)`` (their starts in waypoints mode)."""
        return np.array(self._control.positions, dtype=float)

    def _observations(self) -> dict[str, Any]:
        obs = self._observer.from_control(
            self._static, self._control, self.task, self._t, self.observe_text
        )
        if len(obs) == 1 and self.scenario.n_agents > 1:  # the joint observation, every name
            obs = obs * self.scenario.n_agents
        return dict(zip(self.possible_agents, obs, strict=True))

    def observe_text(self) -> str:
        """The current text observation (what an LLM would be shown now)."""
        key = (self.task, tuple(self._feedback_lines))
        if key != self._text_key:  # it changes only with the task and the feedback
            self._text = describe(
                self.scenario,
                self.task,
                self.possible_agents,
                max_waypoints=self.max_waypoints,
                feedback=self._feedback_lines,
            )
            self._text_key = key
        return self._text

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

        trajectories = self._control.trajectories()
        status = (
            None if self._outcome is None else ("success" if self._outcome.success else "failed")
        )
        if self._control.continuous and self.agents and status is not None:
            status = f"in progress, t={self._t:.1f} s"  # nothing has failed before the end
        positions = self.positions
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


class CheckedEnv(PassiveEnvChecker):
    """Gymnasium's passive checker, recovering from a first ``reset`` that raised.

    The stock checker marks its reset check done before the reset runs, so
    after a failed first reset it later compares a step with reset data it
    never got and fails inside Gymnasium. The registered ids apply this one
    instead (their specs set ``disable_env_checker``), so an env whose first
    reset was refused (bad options) is as usable as any other.
    """

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        first = not self.checked_reset
        try:
            return super().reset(**kwargs)
        except Exception:
            if first:
                self.checked_reset = False
            raise


class AutoTAMPEnv(gym.Env):
    """Any AutoTAMP scenario as a Gymnasium ``Env``, the robots centrally controlled.

    Same scenario, keywords, rewards and termination as
    :class:`AutoTAMPParallelEnv`. With one robot the action and observation are
    ``agent_0``'s. With several, the action is the joint command: ``Box(-vmax,
    vmax, (n, 2))`` for velocities, a ``Tuple`` of one plan per robot for
    waypoints; the observation is the team's (``observation="array"``: one
    vector without a robot index; ``"dict"``: ``agent_0``'s, which shows every
    robot), the reward the team reward.

    ``info`` holds fixed-shape entries at every step (``success``,
    ``robustness``, ``attempt``, ``time``, ``collided``, ``reward_terms``), so
    vector envs can stack it; a step that ends an attempt adds ``violations``
    (a list of strings, each naming its robot when there are several),
    ``task_failures``, and ``trajectories``, ``plans``, ``state_sequences``
    (tuples, one item per robot).
    """

    metadata = AutoTAMPParallelEnv.metadata

    def __init__(self, scenario: str | Scenario, **kwargs: Any) -> None:
        core = AutoTAMPParallelEnv(scenario, **kwargs)
        core._use_joint_observation()
        self.core = core
        self.agents = core.possible_agents
        n = len(self.agents)
        self.observation_space = core.observation_space(self.agents[0])
        single = core.action_space(self.agents[0])
        if n == 1:
            self.action_space = single
        elif isinstance(single, spaces.Box):
            self.action_space = spaces.Box(
                float(single.low[0]), float(single.high[0]), shape=(n, 2), dtype=np.float32
            )
        else:
            self.action_space = spaces.Tuple([core.action_space(a) for a in self.agents])
        self.render_mode = core.render_mode

    @property
    def scenario(self) -> Scenario:
        return self.core.scenario

    @property
    def task(self) -> Task | None:
        return self.core.task

    @property
    def max_steps(self) -> int:
        return self.core.max_steps

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        obs, infos = self.core.reset_with(self.np_random, options)
        return obs[self.agents[0]], dict(infos[self.agents[0]])

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if len(self.agents) == 1:
            joint = {self.agents[0]: action}
        else:
            try:
                parts = list(action)
            except TypeError:
                parts = []
            if len(parts) != len(self.agents):
                raise ValueError(
                    f"the joint action has one entry per robot ({len(self.agents)}), "
                    f"got {type(action).__name__} {np.shape(action) if parts else action!r}"
                )
            joint = dict(zip(self.agents, parts, strict=True))
        obs, rewards, terms, truncs, infos = self.core.step(joint)
        first = self.agents[0]
        return (
            obs[first],
            float(rewards[first]),
            terms[first],
            truncs[first],
            self._team_info(infos),
        )

    def _team_info(self, infos: dict[str, dict[str, Any]]) -> dict[str, Any]:
        first = infos[self.agents[0]]
        out = {k: first[k] for k in ("success", "robustness", "attempt", "time", "reward_terms")}
        out["collided"] = any(i["collided"] for i in infos.values())
        if "trajectory" in first:
            many = len(self.agents) > 1
            out["violations"] = [
                f"{a} {v}" if many else v for a, i in infos.items() for v in i["violations"]
            ]
            out["task_failures"] = list(first["task_failures"])
            out["trajectories"] = tuple(i["trajectory"] for i in infos.values())
            out["plans"] = tuple(i["plan"] for i in infos.values())
            out["state_sequences"] = tuple(i["state_sequence"] for i in infos.values())
        return out

    def render(self) -> np.ndarray | None:
        return self.core.render()

    def close(self) -> None:
        self.core.close()

    def planning_problem(self, formula: Any) -> Any:
        """A ``planners.PlanningProblem`` for ``formula`` in the current episode."""
        return self.core.planning_problem(formula)
