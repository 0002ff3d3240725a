"""A native vector env: ``N`` velocity episodes stepped in one call.

``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point",
control="velocity", observation="array")`` gives :class:`VelocityVectorEnv`:
one pymunk world per episode (the physics is the floor), and everything else
for all ``N`` at once with numpy: the task's online robustness
(:class:`planners.stl.closed_form.BatchMonitor`, the closed forms run on
arrays), the task progress (:class:`~autotamp_envs.task_progress.BatchProgress`),
the judging, the rewards and the observations. It equals ``N`` copies of
``gym.make(id, control="velocity", observation="array")`` in a
``SyncVectorEnv`` step for step: the same observations, rewards, flags and
``info`` keys, Gymnasium 1.x's next-step auto-reset (the step after an episode
ends resets that env, ignores its action and returns its reset observation
with reward 0), and the same seeding (``reset(seed=s)`` seeds env ``i`` with
``s + i``).

Other keywords (``control="waypoints"``, ``observation="dict"``, a render
mode) have no batched form: the entry point then returns that
``SyncVectorEnv``. Tasks whose formula needs the general monitor (windows
nested under another operator) or the windowed engine run one monitor per
episode inside the vector env; the rest is batched still.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from autotamp_envs.checker import Outcome, judge_velocity
from autotamp_envs.env import AutoTAMPEnv
from autotamp_envs.reward import COLLISION_PENALTY, SHAPING, SUCCESS_BONUS, _diagonal
from autotamp_envs.scenario import Scenario, Task
from autotamp_envs.task_progress import BatchProgress, Progress

BATCHED = {"control": "velocity", "observation": "array", "render_mode": None}


def make_vector(name: str, num_envs: int, **kwargs: Any) -> VectorEnv:
    """The ids' vector entry point: native for velocity control with the array
    observation, else a ``SyncVectorEnv`` of the gym id (the same keywords)."""
    from autotamp_envs.registry import env_id, get_scenario

    batched = all(
        kwargs.get(k, None if k == "render_mode" else "") == v for k, v in BATCHED.items()
    )
    # fresh layouts per reset: one scenario copy per env, so the batched form takes one env
    if batched and (kwargs.get("layout") != "per_reset" or int(num_envs) == 1):
        return VelocityVectorEnv(get_scenario(name), num_envs, **kwargs)
    steps = kwargs.pop("max_episode_steps", None)
    return gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id(name), max_episode_steps=steps, **kwargs)] * num_envs
    )


class _Group:
    """The batched monitor and progress of every episode of one (instance, formula)."""

    def __init__(self, scenario: Scenario, task: Task, formula: Any, num_envs: int) -> None:
        from planners.stl import conjuncts
        from planners.stl.closed_form import BatchMonitor, Unsupported

        inst = scenario.instances[task.instance]
        regions = inst.region_boxes()
        self.parts = conjuncts(formula)
        self.regions = regions
        self.values = np.zeros((len(self.parts), num_envs))  # each part's robustness
        self.members = np.zeros(num_envs, dtype=bool)
        try:
            self.monitor: BatchMonitor | None = BatchMonitor(
                self.parts, regions, scenario.n_agents, num_envs
            )
        except Unsupported:
            self.monitor = None  # one PartsMonitor per episode
        slots = scenario.layout_bounds().regions
        template = Progress(
            list(regions.values()),
            list(regions),
            scenario.n_agents,
            formula,
            scenario.horizon,
            slots,
        )
        self.progress = BatchProgress(template, num_envs)


class VelocityVectorEnv(VectorEnv):
    """``num_envs`` episodes of a scenario under velocity control, array observation."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(
        self,
        scenario: Scenario,
        num_envs: int,
        *,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ) -> None:
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs!r}")
        kwargs = {k: v for k, v in kwargs.items() if k not in BATCHED}
        if kwargs.get("layout") == "per_reset" and int(num_envs) > 1:
            raise ValueError(
                "layout='per_reset' in the batched vector env holds one fresh layout at a time, "
                "so it takes num_envs=1; for several, use vectorization_mode='sync' or "
                "'async' (one env, and one layout, per copy)"
            )
        self.template = AutoTAMPEnv(scenario, control="velocity", observation="array", **kwargs)
        core = self.template.core
        # the core's scenario: with layout="per_reset", its private copy holding the layout
        self.core, self.scenario = core, core.scenario
        self.num_envs = int(num_envs)
        self.n = scenario.n_agents
        self.max_episode_steps = max_episode_steps
        self.single_observation_space = self.template.observation_space
        self.single_action_space = self.template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.observer = core._observer
        self.dt, self.substeps, self.step_dt = core.dt, core.substeps, core.step_dt
        self.diag = _diagonal(scenario.workspace)
        n, N = self.n, self.num_envs
        self.rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(N)]
        self.tasks: list[Task | None] = [None] * N
        self.formulas: list[Any] = [None] * N
        self.worlds: list[Any] = [None] * N
        self.buffers: list[np.ndarray] = [np.zeros((n, 0, 3))] * N
        self.lengths = np.zeros(N, dtype=int)
        self.t = np.zeros(N)
        self.elapsed = np.zeros(N, dtype=int)
        self.rho = np.full(N, -np.inf)
        self.potential = np.zeros(N)
        self.velocity = np.zeros((N, n, 2))
        self.positions = np.zeros((N, n, 2))
        self.static = np.zeros((N, len(self.observer.static_part(self._any_task()))))
        self.vmax = np.ones(N)
        self.time_left_of = np.zeros(N)  # plan horizon per env
        self.goals: list[Any] = [None] * N
        self.goal_points: list[list[tuple[int, float, float]]] = [[] for _ in range(N)]
        self._has_goals = False
        self.group_of: list[Any] = [None] * N
        self.single_monitors: list[Any] = [None] * N
        self._groups: dict[tuple[int, str], _Group] = {}
        self._formula_cache: dict[tuple[int, str], Any] = {}
        self._autoreset = np.zeros(N, dtype=bool)
        self._no_action = np.zeros((n, 2))

    def _any_task(self) -> Task:
        return self.core.draw_task(np.random.default_rng(0), None)

    # --- episodes -----------------------------------------------------------------

    def _formula(self, task: Task) -> Any:
        from planners.stl import parse

        key = (task.instance, task.formula)
        got = self._formula_cache.get(key)
        if got is None:
            inst = self.scenario.instances[task.instance]
            got = parse(task.formula, inst.region_boxes(), n_agents=self.n)
            self._formula_cache[key] = got
        return got

    def _start(self, e: int, options: dict[str, Any] | None) -> dict[str, Any]:
        """Begin episode ``e``: draw its task, build its world, feed its start sample."""
        sc, n = self.scenario, self.n
        task = self.core.draw_task(self.rngs[e], options)
        if len(task.starts) != n:
            raise ValueError(f"task has {len(task.starts)} starts for {n} robot(s)")
        formula = self._formula(task)
        self.tasks[e], self.formulas[e] = task, formula
        self.worlds[e] = sc.build_world(task, dt=self.dt, agent_names=self.core.possible_agents)
        buf = np.zeros((n, 1 + self.substeps * 64, 3))
        buf[:, 0, :2] = task.starts
        self.buffers[e], self.lengths[e] = buf, 1
        self.t[e], self.elapsed[e] = 0.0, 0
        self.positions[e] = buf[:, 0, :2]
        self.velocity[e] = 0.0
        inst = sc.instances[task.instance]
        self.static[e] = self.observer.static_part(task)
        self.vmax[e] = inst.vmax
        self.time_left_of[e] = sc.plan_horizon(task)
        self.goals[e] = task.goals
        self.goal_points[e] = [
            (i, float(g[0]), float(g[1])) for i, g in enumerate(task.goals or []) if g is not None
        ]
        self._has_goals = any(self.goal_points)
        key = (task.instance, task.formula)
        group = self._groups.get(key)
        if group is None:
            group = self._groups[key] = _Group(sc, task, formula, self.num_envs)
        if self.group_of[e] is not None:
            self.group_of[e].members[e] = False
        self.group_of[e] = group
        group.members[e] = True
        idx = np.array([e])
        xy = buf[None, :, 0, :2][:, None]  # (1, 1, n, 2)
        times = np.zeros((1, 1))
        self._monitor(group, idx, xy, times, fresh=True)
        group.progress.restart(idx)
        group.progress.update(idx, xy, times)
        self.potential[e] = self._potentials(idx)[0]
        return {
            "success": False,
            "robustness": float(self.rho[e]),
            "attempt": 0,
            "time": 0.0,
            "collided": False,
            "reward_terms": {"shaping": 0.0, "success": 0.0, "collision": 0.0},
            "instance": inst.name,
            "case": task.case,
            "time_limit": task.time_limit,
        }

    def _monitor(
        self, group: _Group, idx: np.ndarray, xy: np.ndarray, times: np.ndarray, fresh: bool
    ) -> None:
        """Feed samples ``(k, m, n, 2)`` of episodes ``idx`` to their monitors."""
        if group.monitor is not None:
            xs = [xy[:, :, i, 0] for i in range(self.n)]
            ys = [xy[:, :, i, 1] for i in range(self.n)]
            parts = group.monitor.update(idx, xs, ys, times, fresh)  # (P, m)
            group.values[:, idx] = parts
            self.rho[idx] = parts.min(axis=0)
            return
        from planners.stl import PartsMonitor

        for m, e in enumerate(idx):
            if fresh:
                self.single_monitors[e] = PartsMonitor(group.parts, group.regions, n_agents=self.n)
            rows = [np.column_stack([xy[:, m, i], times[:, m]]) for i in range(self.n)]
            vals = self.single_monitors[e].update(rows, check=False)
            group.values[:, e] = vals
            self.rho[e] = min(vals)

    def _potentials(self, idx: np.ndarray) -> np.ndarray:
        """:func:`autotamp_envs.reward.task_potential` of episodes ``idx``, the same arithmetic."""
        diag, tol = self.diag, self.scenario.goal_tolerance
        out = np.empty(len(idx))
        for g, sel in self._by_group(idx):
            parts = np.clip(g.values[:, idx[sel]], -diag, diag)
            total = 0
            for row in parts:  # summed in order, as the single env's sum()
                total = total + row
            out[sel] = total / (len(parts) * diag)
        if not self._has_goals:
            return out
        positions = self.positions[idx].tolist()
        for m, e in enumerate(idx.tolist()):
            goals = self.goal_points[e]
            if goals:
                pos = positions[m]
                margin = min(
                    tol - math.hypot(pos[i][0] - gx, pos[i][1] - gy) for i, gx, gy in goals
                )
                out[m] += min(max(margin, -diag), diag) / diag
        return out

    def _by_group(self, idx: np.ndarray) -> list[tuple[_Group, np.ndarray]]:
        """The episodes ``idx`` by group: (group, positions in ``idx``)."""
        if len(self._groups) == 1:
            return [(next(iter(self._groups.values())), np.arange(len(idx)))]
        groups: dict[int, tuple[_Group, list[int]]] = {}
        for j, e in enumerate(idx.tolist()):
            g = self.group_of[e]
            groups.setdefault(id(g), (g, []))[1].append(j)
        return [(g, np.array(cols)) for g, cols in groups.values()]

    # --- the API ----------------------------------------------------------------------

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env, or (Gymnasium 1.x) only those of ``options["reset_mask"]``: the
        others keep their episodes and their current observations."""
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            envs = range(self.num_envs)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError(
                    f"reset_mask must be a bool array of shape ({self.num_envs},), got "
                    f"{mask.dtype} {mask.shape}"
                )
            envs = np.flatnonzero(mask).tolist()
        if any(t is None for t in self.tasks):  # the first reset starts every env
            envs = range(self.num_envs)
        if seed is not None or self.tasks[0] is None:
            seeds = (
                seed
                if isinstance(seed, list)
                else [None if seed is None else seed + i for i in range(self.num_envs)]
            )
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
            for e in range(self.num_envs) if self.tasks[0] is None else envs:
                self.rngs[e] = seeding.np_random(seeds[e])[0]
        infos: dict[str, Any] = {}
        for e in envs:
            infos = self._add_info(infos, self._start(e, options or None), e)
            self._autoreset[e] = False
        return self._observe(), infos

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        N, n = self.num_envs, self.n
        vel = np.asarray(actions, dtype=float)
        if vel.shape != (N, *self.single_action_space.shape):
            raise ValueError(
                f"actions must have shape {(N, *self.single_action_space.shape)} "
                f"(one command per env), got {vel.shape}"
            )
        if not np.all(np.isfinite(vel)):
            bad = sorted({int(i) for i in np.argwhere(~np.isfinite(vel))[:, 0]})
            raise ValueError(f"the velocity commands of env(s) {bad} are not finite")
        vel = vel.reshape(N, n, 2)
        rewards = np.zeros(N)
        terms = np.zeros(N, dtype=bool)
        truncs = np.zeros(N, dtype=bool)
        infos: dict[str, Any] = {}
        resetting = np.flatnonzero(self._autoreset)
        for e in resetting:
            infos = self._add_info(infos, self._start(int(e), None), int(e))
        stepping = np.flatnonzero(~self._autoreset)
        if len(stepping):
            self._step_envs(stepping, vel, rewards, terms, truncs, infos)
        self._autoreset = terms | truncs
        return self._observe(), rewards, terms, truncs, infos

    def _step_envs(
        self,
        idx: np.ndarray,
        vel: np.ndarray,
        rewards: np.ndarray,
        terms: np.ndarray,
        truncs: np.ndarray,
        infos: dict[str, Any],
    ) -> None:
        k, n, dt = self.substeps, self.n, self.dt
        m = len(idx)
        xy = np.empty((k, m, n, 2))
        n0s = self.lengths[idx]
        times = np.round((n0s[None, :] + np.arange(k)[:, None]) * dt, 9)  # (k, m)
        for j, e in enumerate(idx.tolist()):
            block_xy = self.worlds[e].advance(vel[e], k)  # (k, n, 2)
            n0 = int(n0s[j])
            buf = self.buffers[e]
            if n0 + k > buf.shape[1]:
                grown = np.zeros((n, 2 * (n0 + k), 3))
                grown[:, :n0] = buf[:, :n0]
                buf = self.buffers[e] = grown
            block = buf[:, n0 : n0 + k]
            block[:, :, :2] = block_xy.transpose(1, 0, 2)
            block[:, :, 2] = times[:, j]
            xy[:, j] = block_xy
        self.lengths[idx] = n0s + k
        back = np.minimum(k, n0s + k - 1) * dt
        self.velocity[idx] = (xy[-1] - self.positions[idx]) / back[:, None, None]
        sdt = self.step_dt
        self.t[idx] = [round(t + sdt, 9) for t in self.t[idx].tolist()]
        self.positions[idx] = xy[-1]
        self.elapsed[idx] += 1
        for g, sel in self._by_group(idx):
            self._monitor(g, idx[sel], xy[:, sel], times[:, sel], fresh=False)
            g.progress.update(idx[sel], xy[:, sel], times[:, sel])
        # judging, as checker.judge_velocity does, in numbers
        tol = self.scenario.goal_tolerance
        collided = np.array([bool(self.worlds[e].contacts) for e in idx])
        reached = np.ones(m, dtype=bool)
        for j, e in enumerate(idx):
            goals = self.goals[e]
            if goals is not None:
                pos = self.positions[e]
                reached[j] = all(
                    g is None or not math.hypot(p[0] - g[0], p[1] - g[1]) > tol
                    for p, g in zip(pos, goals, strict=True)
                )
        rho = self.rho[idx]
        success = (rho > 0) & ~collided & reached
        terminated = success | collided
        own = ~terminated & (self.t[idx] >= self.time_left_of[idx] - 1e-9)
        truncated = own.copy()
        if self.max_episode_steps is not None:  # as gymnasium's TimeLimit
            truncated |= self.elapsed[idx] >= self.max_episode_steps
        before = self.potential[idx]
        after = self._potentials(idx)
        self.potential[idx] = after
        if self.core.reward == "sparse":
            shaping, coll = np.zeros(m), np.zeros(m)
        else:
            shaping = SHAPING * (after - before)
            coll = np.where(collided, -COLLISION_PENALTY, 0.0)
        bonus = (SUCCESS_BONUS if self.core.reward != "sparse" else 1.0) * success
        rewards[idx] = 0 + shaping + bonus + coll
        terms[idx], truncs[idx] = terminated, truncated
        self._fixed_info(infos, idx, success, collided, shaping, bonus, coll)
        for j in np.flatnonzero(terminated | own):  # the episode's own end: its last entries
            e = int(idx[j])
            infos = self._add_info(infos, self._final_info(e), e)

    def _fixed_info(
        self,
        infos: dict[str, Any],
        idx: np.ndarray,
        success: np.ndarray,
        collided: np.ndarray,
        shaping: np.ndarray,
        bonus: np.ndarray,
        coll: np.ndarray,
    ) -> None:
        """The fixed-shape entries of the stepping envs' infos, as arrays."""
        first = int(idx[0])
        template = {
            "success": bool(success[0]),
            "robustness": float(self.rho[first]),
            "attempt": 1,
            "time": float(self.t[first]),
            "reward_terms": {
                "shaping": float(shaping[0]),
                "success": float(bonus[0]),
                "collision": float(coll[0]),
            },
            "collided": bool(collided[0]),
        }
        self._add_info(infos, template, first)
        values = {
            "success": success,
            "robustness": self.rho[idx],
            "attempt": 1,
            "time": self.t[idx],
            "collided": collided,
        }
        for key, v in values.items():
            infos[key][idx] = v
            infos[f"_{key}"][idx] = True
        terms_info = infos["reward_terms"]
        for key, v in (("shaping", shaping), ("success", bonus), ("collision", coll)):
            terms_info[key][idx] = v
            terms_info[f"_{key}"][idx] = True
        infos["_reward_terms"][idx] = True

    def _final_info(self, e: int) -> dict[str, Any]:
        """The entries of an episode's last step: violations (in words), trajectories,
        task failures, state sequences, as the single env gives them."""
        from autotamp_envs.checker import task_failures
        from planners.stl.states import state_sequence

        task, world = self.tasks[e], self.worlds[e]
        verdict = judge_velocity(
            self.scenario,
            task,
            float(self.rho[e]),
            world.contacts,
            self.positions[e],
            float(self.t[e]),
            [],
            {},
        )
        out: Outcome = verdict.outcome
        trajectories = [self.buffers[e][i, : self.lengths[e]].copy() for i in range(self.n)]
        inst = self.scenario.instances[task.instance]
        regions = inst.region_boxes()
        failures = (
            [] if out.robustness > 0 else task_failures(self.formulas[e], trajectories, regions)
        )
        colors = {r.name: r.color for r in inst.regions}
        states = state_sequence(trajectories, regions, colors=colors)
        names = self.core.possible_agents
        many = self.n > 1
        violations = out.violations
        return {
            "violations": [
                f"{a} {v}" if many else v
                for a, vs in zip(names, violations, strict=True)
                for v in vs
            ],
            "task_failures": list(failures),
            "trajectories": tuple(trajectories),
            "plans": tuple([None] * self.n),
            "state_sequences": tuple([list(s) for s in seq] for seq in states),
        }

    def _observe(self) -> np.ndarray:
        """:meth:`ArrayObservation.observe` of every env at once (joint observation)."""
        obs = self.observer
        N, n = self.num_envs, self.n
        progress = np.zeros((N, n * obs._no_progress.shape[1]))
        for g in self._groups.values():
            mine = np.flatnonzero(g.members)
            if len(mine):
                progress[mine] = g.progress.features()[mine].reshape(len(mine), -1)
        shared = np.empty((N, obs.size))
        shared[:, : 2 * n] = ((self.positions - obs.center) / obs.scale).reshape(N, -1)
        shared[:, 2 * n : 4 * n] = (self.velocity / self.vmax[:, None, None]).reshape(N, -1)
        shared[:, 4 * n] = np.maximum(0.0, self.time_left_of - self.t) / self.scenario.horizon
        end = 4 * n + 1 + self.static.shape[1]
        shared[:, 4 * n + 1 : end] = self.static
        shared[:, end:] = progress
        np.clip(shared, -2.0, 2.0, out=shared)
        return shared.astype(np.float32)

    def close_extras(self, **kwargs: Any) -> None:
        self.worlds = []  # the pymunk spaces go with them
