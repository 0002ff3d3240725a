"""The observation: its space, and the values an episode shows at each step.

``observation="dict"`` (the default): the ``"text"`` an LLM reads (see
:mod:`autotamp_envs.text`) and numeric parts for learned agents, the same
for every robot except ``"agent"``, its index. Positions, goals and boxes are
in metres, clipped to the workspace widened by 1 m. Without the text
(``gymnasium.wrappers.FilterObservation``) it flattens to a short vector.

``observation="array"``: one flat ``float32`` vector, no text, for RL
libraries (:class:`ArrayObservation` lists its layout). Coordinates are
scaled so the workspace spans [-1, 1], speeds by vmax, times by the horizon;
it carries the task progress of :mod:`autotamp_envs.task_progress`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from autotamp_envs.scenario import Scenario, Task
from autotamp_envs.task_progress import feature_count
from autotamp_envs.text import CHARSET, MAX_TEXT_LENGTH

OBSERVATIONS = ("dict", "array")


class DictObservation:
    """Text plus numbers: ``positions``, ``goals``, ``regions``, ``obstacles``, masks, time."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        x0, x1, y0, y1 = scenario.workspace
        self.lo, self.hi = min(x0, y0) - 1.0, max(x1, y1) + 1.0
        # At least one slot each (masked out where empty): a Gymnasium space cannot be
        # empty, and a scenario of one's own may have no obstacles at all.
        self.n_regions = max(1, *(len(i.regions) for i in scenario.instances))
        self.n_obstacles = max(1, *(len(i.obstacles) for i in scenario.instances))
        n = scenario.n_agents

        def boxes(k: int, cols: int) -> spaces.Box:
            return spaces.Box(self.lo, self.hi, shape=(k, cols), dtype=np.float32)

        self.space = spaces.Dict(
            {
                "text": spaces.Text(MAX_TEXT_LENGTH, min_length=0, charset=CHARSET),
                "positions": boxes(n, 2),
                "goals": boxes(n, 2),
                "goal_mask": spaces.MultiBinary(n),
                "regions": boxes(self.n_regions, 4),
                "region_mask": spaces.MultiBinary(self.n_regions),
                "obstacles": boxes(self.n_obstacles, 4),
                "obstacle_mask": spaces.MultiBinary(self.n_obstacles),
                "time": spaces.Box(0.0, scenario.horizon, shape=(1,), dtype=np.float32),
                "agent": spaces.Discrete(n),
            }
        )

    def goals(self, task: Task) -> tuple[np.ndarray, np.ndarray]:
        """Per robot its goal point (the centre of a goal region; its start without a goal)."""
        inst = self.scenario.instances[task.instance]
        n = self.scenario.n_agents
        goals = np.array(task.starts, dtype=float)
        mask = np.zeros(n, dtype=np.int8)
        for i in range(n):
            if task.goals is not None and task.goals[i] is not None:
                goals[i], mask[i] = task.goals[i], 1
            elif task.goal_regions is not None and task.goal_regions[i] is not None:
                b = inst.region(task.goal_regions[i]).box
                goals[i], mask[i] = ((b[0] + b[1]) / 2, (b[2] + b[3]) / 2), 1
        return goals, mask

    def static_part(self, task: Task) -> dict[str, np.ndarray]:
        """Goals, boxes and masks: fixed over an episode, computed once per task."""
        inst = self.scenario.instances[task.instance]
        goals, goal_mask = self.goals(task)
        regions = np.zeros((self.n_regions, 4), dtype=np.float32)
        for k, r in enumerate(inst.regions):
            regions[k] = r.box
        obstacles = np.zeros((self.n_obstacles, 4), dtype=np.float32)
        for k, o in enumerate(inst.obstacles):
            obstacles[k] = o.box
        return {
            "goals": np.clip(goals, self.lo, self.hi).astype(np.float32),
            "goal_mask": goal_mask,
            "regions": regions,
            "region_mask": (np.arange(self.n_regions) < len(inst.regions)).astype(np.int8),
            "obstacles": obstacles,
            "obstacle_mask": (np.arange(self.n_obstacles) < len(inst.obstacles)).astype(np.int8),
        }

    def from_control(
        self, static: dict[str, np.ndarray], control: Any, task: Task, t: float, text: Any
    ) -> list[dict[str, Any]]:
        """The observations of the episode that ``control`` runs (``text()`` gives the text)."""
        return self.observe(static, control.positions, t, text())

    def observe(
        self, static: dict[str, np.ndarray], positions: np.ndarray, t: float, text: str
    ) -> list[dict[str, Any]]:
        """One observation per robot (fresh arrays: a caller may keep or change them)."""
        pos = np.clip(positions, self.lo, self.hi).astype(np.float32)
        time = np.array([min(t, self.scenario.horizon)], dtype=np.float32)
        out = []
        for i in range(self.scenario.n_agents):
            obs: dict[str, Any] = {k: v.copy() for k, v in static.items()}
            obs.update(text=text, positions=pos.copy(), time=time.copy(), agent=np.int64(i))
            out.append(obs)
        return out


class ArrayObservation:
    """A flat ``float32`` vector; the parts in order, ``n`` robots, ``R`` regions, ``O`` obstacles:

    positions ``(n, 2)``, velocities ``(n, 2)``, time left ``(1,)``, goal points
    ``(n, 2)`` and their mask ``(n,)``, region boxes ``(R, 4)`` and mask ``(R,)``,
    obstacle boxes ``(O, 4)`` and mask ``(O,)``, task progress ``(n, P)``
    (:func:`autotamp_envs.task_progress.feature_count`), and, for a robot's own
    observation in the parallel env (``per_agent``), its one-hot index ``(n,)``.
    Padding (instances with fewer regions or obstacles) is zero with mask 0.
    """

    def __init__(self, scenario: Scenario, *, per_agent: bool) -> None:
        self.scenario = scenario
        self.per_agent = per_agent
        self.dict_part = DictObservation(scenario)
        x0, x1, y0, y1 = scenario.workspace
        self.center = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        self.scale = max(x1 - x0, y1 - y0) / 2
        n, r, o = scenario.n_agents, self.dict_part.n_regions, self.dict_part.n_obstacles
        self.size = (
            4 * n + 1 + 3 * n + 5 * r + 5 * o + n * feature_count(r) + (n if per_agent else 0)
        )
        self.space = spaces.Box(-2.0, 2.0, shape=(self.size,), dtype=np.float32)
        self._static: dict[int, np.ndarray] = {}
        self._no_progress = np.zeros((n, feature_count(r)))

    def _points(self, p: np.ndarray) -> np.ndarray:
        return (np.asarray(p, dtype=float) - self.center) / self.scale

    def _boxes(self, boxes: list[Any], k: int) -> np.ndarray:
        out = np.zeros((k, 5))
        for j, b in enumerate(boxes):
            out[j, :4] = (
                (b[0] - self.center[0]) / self.scale,
                (b[1] - self.center[0]) / self.scale,
                (b[2] - self.center[1]) / self.scale,
                (b[3] - self.center[1]) / self.scale,
            )
            out[j, 4] = 1.0
        return out

    def static_part(self, task: Task) -> np.ndarray:
        """Goals, regions and obstacles: fixed over an episode."""
        inst = self.scenario.instances[task.instance]
        goals, mask = self.dict_part.goals(task)
        regions = self._boxes([r.box for r in inst.regions], self.dict_part.n_regions)
        obstacles = self._boxes([o.box for o in inst.obstacles], self.dict_part.n_obstacles)
        return np.concatenate(
            [
                self._points(goals).ravel() * mask.repeat(2),
                mask,
                regions[:, :4].ravel(),
                regions[:, 4],
                obstacles[:, :4].ravel(),
                obstacles[:, 4],
            ]
        )

    def from_control(
        self, static: np.ndarray, control: Any, task: Task, t: float, text: Any = None
    ) -> list[np.ndarray]:
        """The observations of the episode that ``control`` runs: its positions, velocities
        and task progress (zero without one), the time left of ``task``."""
        sc = self.scenario
        progress = control.progress.features() if control.progress is not None else None
        if progress is None:
            progress = self._no_progress
        inst = sc.instances[task.instance]
        time_left = max(0.0, sc.plan_horizon(task) - t) / sc.horizon
        return self.observe(
            static, control.positions, control.velocities(), time_left, progress, inst.vmax
        )

    def observe(
        self,
        static: np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray,
        time_left: float,
        progress: np.ndarray,
        vmax: float,
    ) -> list[np.ndarray]:
        """One vector per robot with ``per_agent`` (each with its index), else the shared one."""
        n = self.scenario.n_agents
        shared = np.empty(self.size - (n if self.per_agent else 0))
        shared[: 2 * n] = ((positions - self.center) / self.scale).ravel()
        shared[2 * n : 4 * n] = (velocities / vmax).ravel()
        shared[4 * n] = time_left
        end = 4 * n + 1 + len(static)
        shared[4 * n + 1 : end] = static
        shared[end:] = progress.ravel()
        np.clip(shared, -2.0, 2.0, out=shared)
        if not self.per_agent:
            return [shared.astype(np.float32)]
        out = np.zeros((n, self.size), dtype=np.float32)
        out[:, : len(shared)] = shared
        out[np.arange(n), len(shared) + np.arange(n)] = 1.0
        return list(out)
