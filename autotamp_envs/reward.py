"""The rewards, as explicit functions of what a step produced.

``control="waypoints"``: one attempt is one step, and its reward is
:func:`plan_reward`, 1 on success and 0 otherwise.

``control="velocity"``: :func:`robustness_change`, the change over the step
of the task's robustness on the trajectory so far, each value clipped to plus
or minus the workspace diagonal (robustness is a distance in metres, and
``-inf`` before a window opens). The rewards of an episode telescope: their
sum is the clipped robustness at the end minus the one at the start.
"""

from __future__ import annotations

import math

import numpy as np

from autotamp_envs.geometry import Box


def plan_reward(success: bool) -> float:
    """1 for a successful attempt, else 0."""
    return 1.0 if success else 0.0


def clip_robustness(rho: float, workspace: Box) -> float:
    """``rho`` clipped to plus or minus the workspace diagonal (finite, on the task's scale)."""
    x0, x1, y0, y1 = workspace
    diag = math.hypot(x1 - x0, y1 - y0)
    return float(np.clip(rho, -diag, diag))


def robustness_change(previous: float, current: float) -> float:
    """Velocity reward of one step: clipped robustness after it minus before it."""
    return current - previous
