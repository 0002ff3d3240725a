"""The observation: its space, and the values an episode shows at each step.

``observation="dict"`` (the default): the ``"text"`` an LLM reads (see
:mod:`autotamp_envs.text`) and numeric parts for learned agents, the same
for every robot except ``"agent"``, its index. Positions, goals and boxes are
in metres, clipped to the workspace widened by 1 m.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from autotamp_envs.scenario import Scenario, Task
from autotamp_envs.text import CHARSET, MAX_TEXT_LENGTH


class DictObservation:
    """Text plus numbers: ``positions``, ``goals``, ``regions``, ``obstacles``, masks, time."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        x0, x1, y0, y1 = scenario.workspace
        self.lo, self.hi = min(x0, y0) - 1.0, max(x1, y1) + 1.0
        self.n_regions = max(len(i.regions) for i in scenario.instances)
        self.n_obstacles = max(len(i.obstacles) for i in scenario.instances)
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

    def observe(
        self, task: Task, positions: np.ndarray, t: float, text: str
    ) -> list[dict[str, Any]]:
        """One observation per robot."""
        inst = self.scenario.instances[task.instance]
        goals, goal_mask = self.goals(task)
        regions = np.zeros((self.n_regions, 4), dtype=np.float32)
        regions[: len(inst.regions)] = [r.box for r in inst.regions]
        obstacles = np.zeros((self.n_obstacles, 4), dtype=np.float32)
        obstacles[: len(inst.obstacles)] = [o.box for o in inst.obstacles]
        lo, hi = self.lo, self.hi
        return [
            {
                "text": text,
                "positions": np.clip(positions, lo, hi).astype(np.float32),
                "goals": np.clip(goals, lo, hi).astype(np.float32),
                "goal_mask": goal_mask.copy(),
                "regions": regions.copy(),
                "region_mask": (np.arange(self.n_regions) < len(inst.regions)).astype(np.int8),
                "obstacles": obstacles.copy(),
                "obstacle_mask": (np.arange(self.n_obstacles) < len(inst.obstacles)).astype(
                    np.int8
                ),
                "time": np.array([min(t, self.scenario.horizon)], dtype=np.float32),
                "agent": np.int64(i),
            }
            for i in range(self.scenario.n_agents)
        ]
