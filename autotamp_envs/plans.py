"""Timed-waypoint plans: reading, validating, and the checks made on the plan itself.

A plan is an ``(N, 3)`` array of ``(x, y, t)`` rows, ``1 <= N <=``
:data:`MAX_WAYPOINTS`, times strictly increasing, the first row the robot's
start at ``t = 0``. A plan whose first time is positive starts implicitly:
``(x_start, y_start, 0)`` is put in front of it. Messages count waypoints
from 1, as the LLM prompts do.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from autotamp_envs.routes import Box, Point
from autotamp_envs.text import num

#: Most waypoints accepted per robot and attempt (rows given; an implicit start is extra).
MAX_WAYPOINTS = 64

#: How far (m) the first waypoint may be from the start: the text shows starts
#: to 0.01, so a plan copying the printed start is accepted.
START_TOLERANCE = 0.01

#: Relative slack on vmax before a segment counts as too fast (rounding in plans).
SPEED_TOLERANCE = 1e-6

#: A plan ending later than this many times the time limit (or horizon) is refused
#: before it is simulated: simulating it would cost time and memory in proportion
#: to its length (t = 1e7 s is 89 GiB of samples), for a verdict known in advance.
#: A plan somewhat past the limit is executed and fails on the limit, with feedback.
MAX_TIME_FACTOR = 10.0


class PlanError(ValueError):
    """A plan that cannot be executed; the message names the agent and the problem."""

    def __init__(self, agent: str, reason: str) -> None:
        self.agent = agent
        self.reason = reason
        super().__init__(f"{agent}: {reason}")


def read_plan(
    raw: Any,
    agent: str,
    start: Point,
    *,
    max_waypoints: int = MAX_WAYPOINTS,
    horizon: float | None = None,
) -> np.ndarray:
    """The plan as a float ``(N, 3)`` array with its start row, or a :class:`PlanError`.

    With ``horizon`` (the time limit, or the scenario's horizon), a plan ending
    after ``MAX_TIME_FACTOR`` times it is refused here, before any simulation.
    """
    try:
        arr = np.array(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PlanError(
            agent, f"the plan must be numbers (x, y, t), could not read it: {exc}"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise PlanError(
            agent, f"the plan must be an (N, 3) array of (x, y, t) rows, got shape {arr.shape}"
        )
    if arr.shape[0] == 0:
        raise PlanError(agent, "the plan has no waypoints")
    if arr.shape[0] > max_waypoints:
        raise PlanError(
            agent, f"the plan has {arr.shape[0]} waypoints, more than the maximum {max_waypoints}"
        )
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        row, col = (int(v) for v in bad[0])
        raise PlanError(
            agent, f"waypoint {row + 1} has a non-finite {'xyt'[col]} ({arr[row, col]})"
        )
    if arr[0, 2] < 0:
        raise PlanError(agent, f"the first waypoint has t={num(arr[0, 2])}; times start at 0")
    if arr[0, 2] > 0:
        arr = np.vstack([[start[0], start[1], 0.0], arr])
    elif math.hypot(arr[0, 0] - start[0], arr[0, 1] - start[1]) > START_TOLERANCE:
        raise PlanError(
            agent,
            f"the first waypoint ({num(arr[0, 0])}, {num(arr[0, 1])}) at t=0 is not "
            f"the start ({num(start[0])}, {num(start[1])})",
        )
    if horizon is not None and arr[-1, 2] > MAX_TIME_FACTOR * horizon:
        raise PlanError(
            agent,
            f"the plan ends at t={num(arr[-1, 2])} s, far past the time limit of "
            f"{num(horizon)} s (plans ending after {num(MAX_TIME_FACTOR)}x the limit "
            "are not executed)",
        )
    steps = np.diff(arr[:, 2])
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise PlanError(
            agent,
            f"times must increase: waypoint {k + 1} has t={num(arr[k, 2])}, "
            f"not after waypoint {k} (t={num(arr[k - 1, 2])})",
        )
    return arr


def speed_violations(plan: np.ndarray, vmax: float, limit: int = 3) -> list[str]:
    """Plain-language notes on the segments that need more than ``vmax``."""
    d = np.diff(plan, axis=0)
    speeds = np.hypot(d[:, 0], d[:, 1]) / d[:, 2]
    fast = np.flatnonzero(speeds > vmax * (1 + SPEED_TOLERANCE))
    out = [
        f"moved too fast: waypoints {k + 1} to {k + 2} (t={num(plan[k, 2])} to "
        f"{num(plan[k + 1, 2])} s) need {speeds[k]:.2f} m/s, above vmax {num(vmax)} m/s"
        for k in fast[:limit]
    ]
    if len(fast) > limit:
        out.append(f"moved too fast on {len(fast) - limit} more segment(s)")
    return out


def bounds_violations(plan: np.ndarray, workspace: Box, limit: int = 3) -> list[str]:
    """Notes on waypoints outside the workspace."""
    x0, x1, y0, y1 = workspace
    out_rows = np.flatnonzero(
        (plan[:, 0] < x0) | (plan[:, 0] > x1) | (plan[:, 1] < y0) | (plan[:, 1] > y1)
    )
    out = [
        f"waypoint {k + 1} ({num(plan[k, 0])}, {num(plan[k, 1])}) is outside the workspace "
        f"x in [{num(x0)}, {num(x1)}], y in [{num(y0)}, {num(y1)}]"
        for k in out_rows[:limit]
    ]
    if len(out_rows) > limit:
        out.append(f"{len(out_rows) - limit} more waypoint(s) outside the workspace")
    return out


def stand_still(start: Sequence[float]) -> np.ndarray:
    """The plan of a robot whose plan was rejected: stay at the start."""
    return np.array([[float(start[0]), float(start[1]), 0.0]])
