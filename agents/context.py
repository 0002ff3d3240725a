"""What a method may know about a case: everything the environment shows, never the answer.

A :class:`TaskContext` is built from a reset environment. It carries the
text observation, the geometry the planner needs, and a way to make planning
problems for formulas the method produced. The reference STL is copied in only
for the ``oracle`` (``with_reference=True``): every other method is built
without it, so it cannot leak into a prompt.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planners import PlanningProblem
from planners.stl import Formula


@dataclass(frozen=True)
class TaskContext:
    text: str
    instruction: str
    agents: tuple[str, ...]
    regions: dict[str, tuple[float, float, float, float]]
    colors: dict[str, str]
    starts: tuple[tuple[float, float], ...]
    goals: tuple[tuple[float, float] | None, ...] | None
    vmax: float
    time_limit: float | None
    horizon: float
    max_waypoints: int
    template: PlanningProblem = field(repr=False)
    reference: str | None = field(default=None, repr=False)
    scenario: str = ""

    @property
    def n_agents(self) -> int:
        return len(self.agents)

    def problem(self, formula: Formula | str, **changes: Any) -> PlanningProblem:
        """A planning problem for ``formula`` on this case (``changes``: other starts, goals...)."""
        return self.template.replace(formula=formula, **changes)

    def single_agent_problem(
        self, formula: Formula | str, agent: int, start: Any, *, goal: Any = None, horizon=None
    ) -> PlanningProblem:
        """One robot planned alone, as the task-planning methods do (others are not seen)."""
        return self.template.replace(
            formula=formula,
            starts=np.asarray([start], dtype=float),
            goals=None if goal is None else np.asarray([goal], dtype=float),
            horizon=self.horizon if horizon is None else horizon,
        )


def _core(env: Any) -> Any:
    """The parallel environment behind a Gymnasium wrapper stack or a PettingZoo env."""
    seen = set()
    while id(env) not in seen:
        seen.add(id(env))
        if hasattr(env, "planning_problem") and hasattr(env, "possible_agents"):
            return env
        env = (
            getattr(env, "core", None)
            or getattr(env, "unwrapped", None)
            or getattr(env, "env", None)
        )
    raise TypeError("not an autotamp environment (no planning_problem / possible_agents)")


def context_from_env(env: Any, *, with_reference: bool = False) -> TaskContext:
    """The context of the case ``env`` was last reset on."""
    core = _core(env)
    task = core.task
    if task is None:
        raise RuntimeError("reset the environment before building a task context")
    inst = core.instance
    scenario = core.scenario
    # The template's formula is only a placeholder: methods always replace it.
    first = inst.regions[0].name
    template = core.planning_problem(f"F enter({first})")
    goals = None
    if task.goals is not None:
        goals = tuple(None if g is None else (float(g[0]), float(g[1])) for g in task.goals)
    return TaskContext(
        text=core.observe_text(),
        instruction=task.instruction,
        agents=tuple(core.possible_agents),
        regions={r.name: tuple(float(v) for v in r.box) for r in inst.regions},
        colors={r.name: r.color for r in inst.regions},
        starts=tuple((float(s[0]), float(s[1])) for s in task.starts),
        goals=goals,
        vmax=float(inst.vmax),
        time_limit=None if task.time_limit is None else float(task.time_limit),
        horizon=float(template.horizon),
        max_waypoints=int(core.max_waypoints),
        template=template,
        reference=task.formula if with_reference else None,
        scenario=scenario.name,
    )
