"""The rewards, as explicit functions of what a step produced.

``control="waypoints"``: one attempt is one step; :func:`plan_reward` gives 1
on success and 0 otherwise (``reward="sparse"``, the only kind there).

``control="velocity"`` (per step, :func:`velocity_reward`):

* ``reward="robustness"`` (the default) is potential-based shaping (Ng, Harada
  and Russell 1999) plus two event terms::

      r = SHAPING * (potential_after - potential_before)
          + SUCCESS_BONUS * [the step succeeded] - COLLISION_PENALTY * [it collided]

  The :func:`potential` is the mean, over the task's top-level parts (the
  operands of its outermost and-chain), of each part's online robustness on
  the trajectory so far, plus, where the task has goal points, the goal margin
  (tolerance minus distance to the goal, the worst robot's); each robustness
  is clipped to plus or minus the workspace diagonal and divided by it, so
  each term lies in [-1, 1] and the shaping of a whole episode in [-2, 2]. The
  mean, not the min that decides success, so that finishing one part of a
  task counts even while another (coming home, say) gets worse for a while.
  The shaping telescopes (undiscounted, it sums to the potential at the end
  minus the one at the start), so it changes no optimal policy. The bonus (1)
  pays on the step the task is done, the goal point included, so the last
  part of a task is always rewarded; the penalty (1) makes a collision, which
  ends the episode, worse than standing still (whose return is 0).
* ``reward="sparse"``: 1 on the step that succeeds, else 0.

The terms of each step are in ``info["reward_terms"]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from autotamp_envs.routes import Box, Point

REWARDS = ("robustness", "sparse")
#: Weight of the potential's change.
SHAPING = 1.0
#: Added on the step that succeeds.
SUCCESS_BONUS = 1.0
#: Subtracted on the step that collides (which ends the episode).
COLLISION_PENALTY = 1.0


def plan_reward(success: bool) -> float:
    """1 for a successful attempt, else 0."""
    return 1.0 if success else 0.0


def _diagonal(workspace: Box) -> float:
    x0, x1, y0, y1 = workspace
    return math.hypot(x1 - x0, y1 - y0)


def clip_robustness(rho: float, workspace: Box) -> float:
    """``rho`` clipped to plus or minus the workspace diagonal (finite, on the task's scale)."""
    diag = _diagonal(workspace)
    return float(np.clip(rho, -diag, diag))


def goal_margin(
    positions: np.ndarray, goals: Sequence[Point | None] | None, tolerance: float
) -> float | None:
    """Tolerance minus distance to the goal point, the worst robot's; ``None`` without goals."""
    if goals is None or all(g is None for g in goals):
        return None
    return min(
        tolerance - math.hypot(p[0] - g[0], p[1] - g[1])
        for p, g in zip(positions, goals, strict=True)
        if g is not None
    )


def potential(parts: Sequence[float], margin: float | None, workspace: Box) -> float:
    """The shaping potential: mean scaled robustness of the task's parts plus scaled goal
    margin (see above)."""
    diag = _diagonal(workspace)
    out = sum(clip_robustness(r, workspace) for r in parts) / (len(parts) * diag)
    if margin is not None:
        out += clip_robustness(margin, workspace) / diag
    return out


def task_potential(
    scenario: Any, task: Any, parts: Sequence[float], positions: np.ndarray
) -> float:
    """The potential of an episode's state: :func:`potential` of the task's parts'
    robustness and the goal margin at ``positions`` (0 without parts: plans)."""
    if not parts:
        return 0.0
    margin = goal_margin(positions, task.goals, scenario.goal_tolerance)
    return potential(parts, margin, scenario.workspace)


def step_reward(
    kind: str, continuous: bool, before: float, after: float, success: bool, collided: bool
) -> tuple[float, dict[str, float]]:
    """One step's reward and its terms: a plan attempt's (``continuous`` False) or a
    velocity step's."""
    if not continuous:
        r = plan_reward(success)
        return r, {"shaping": 0.0, "success": r, "collision": 0.0}
    return velocity_reward(kind, before, after, success, collided)


def velocity_reward(
    kind: str, before: float, after: float, success: bool, collided: bool
) -> tuple[float, dict[str, float]]:
    """One velocity step's reward and its terms, from the potentials before and after it."""
    if kind == "sparse":
        terms = {"shaping": 0.0, "success": float(success), "collision": 0.0}
    else:
        terms = {
            "shaping": SHAPING * (after - before),
            "success": SUCCESS_BONUS * float(success),
            "collision": -COLLISION_PENALTY if collided else 0.0,
        }
    return float(sum(terms.values())), terms
