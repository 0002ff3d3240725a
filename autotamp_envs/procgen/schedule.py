"""Time-staggered witnesses of several robots: prioritised planning by waiting.

The checker judges robot-robot contact, so a witness of several robots must
keep them apart at every moment. Robots are planned one after another; each
segment of a robot's plan starts at the earliest time (in steps of
:data:`WAIT_STEP`) at which it stays :data:`SEPARATION` clear of every robot
planned before it, those robots holding their last point after their plans
end. A family makes this always possible by letting robots wait only where no
other robot passes (a robot's own dock, a start that other routes avoid).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from autotamp_envs.procgen.family import Redraw

#: Time step at which the distances between robots are sampled (s).
DT = 0.04
#: Extra distance kept between two robots' discs beyond touching (m); covers what the
#: sampling may miss (two robots at 0.8 vmax close by at most 0.064 m per sample).
SEPARATION = 0.1
#: Steps of the waiting times tried (s).
WAIT_STEP = 0.25


def positions(plan: np.ndarray, times: np.ndarray) -> np.ndarray:
    """A plan's ``(x, y)`` at ``times``, held at its ends, ``(len(times), 2)``."""
    return np.column_stack(
        [np.interp(times, plan[:, 2], plan[:, 0]), np.interp(times, plan[:, 2], plan[:, 1])]
    )


def clear_of(
    segment: np.ndarray, others: Sequence[np.ndarray], radius: float, until: float
) -> bool:
    """Whether ``segment`` (timed rows; the robot holds its last point afterwards, up to
    ``until``) keeps every robot of ``others`` at least ``2 radius + SEPARATION`` away."""
    if not others:
        return True
    t0 = float(segment[0, 2])
    t1 = max(float(segment[-1, 2]), until)
    times = np.arange(t0, t1 + DT, DT)
    mine = positions(segment, times)
    limit = (2 * radius + SEPARATION) ** 2
    for plan in others:
        d = mine - positions(plan, times)
        if float(np.min(np.einsum("ij,ij->i", d, d))) < limit:
            return False
    return True


def earliest(
    build: Callable[[float], np.ndarray],
    others: Sequence[np.ndarray],
    ready: float,
    radius: float,
) -> np.ndarray:
    """The segment ``build(t)`` for the earliest start ``t >= ready`` (in steps of
    :data:`WAIT_STEP`) that is clear of ``others``; :class:`Redraw` if even a start
    after all of them have ended is not (the layout leaves the robot no way)."""
    end = max((float(p[-1, 2]) for p in others), default=0.0)
    t = ready
    while True:
        segment = build(t)
        if clear_of(segment, others, radius, end):
            return segment
        if t > end + WAIT_STEP:
            raise Redraw
        t += WAIT_STEP


def join(plan: np.ndarray | None, segment: np.ndarray) -> np.ndarray:
    """A plan followed by a segment that starts where (and after) it ends: the wait
    in between becomes one waypoint, repeated points are dropped."""
    if plan is None:
        if segment[0, 2] <= 1e-9:
            return segment
        plan = np.array([[segment[0, 0], segment[0, 1], 0.0]])
    rows = [plan]
    if segment[0, 2] > plan[-1, 2] + 1e-9:
        rows.append(segment[:1])
    rows.append(segment[1:])
    return np.vstack(rows)
