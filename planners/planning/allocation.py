"""A constructive split of the targets among the robots, for the visit search to start from.

The beam search appends one (robot, target) visit per level and keeps a few
states, which finds orders and assignments for two or three robots and a
handful of targets; with eight robots, or one robot and a dozen targets, most
of its levels go to states that all look alike. This gives it complete
candidates at once: each next target goes to the robot that would *finish* it
earliest along shortest paths (an insertion heuristic for the makespan; for one
robot the nearest-next tour), so the work is spread over the robots instead of
going to whichever is nearest first. They are judged like every other candidate
(exact robustness), so a wrong guess costs one evaluation.
"""

from __future__ import annotations

import math
import time
from typing import Any, Protocol

import numpy as np

#: Per robot, the indices of its targets in visiting order (the search's state).
State = tuple[tuple[int, ...], ...]


class SeedBuilder(Protocol):
    """What the split reads of the search's seed builder (a protocol, so that the search
    can import this module without an import circle)."""

    problem: Any
    targets: list[Any]
    inner: Any
    speed: float

    def roadmap(self, blocked: frozenset) -> Any: ...


def earliest_finish_split(
    builder: SeedBuilder, deadline: float = math.inf, only: int | None = None
) -> State | None:
    """Per robot a target sequence: every target once, each to the robot that reaches it
    soonest after its earlier ones (for one robot: the nearest-next tour); closing
    targets last. With ``only``, targets for any
    robot all go to that one (the others make only their own visits: in narrow passages
    one robot serving everything may be what lets the robots stay out of each other's
    way). None when there is no target, some target cannot be reached, or past
    ``deadline``."""
    prob = builder.problem
    n = prob.n_agents
    targets = builder.targets
    if not targets:
        return None
    seqs: list[list[int]] = [[] for _ in range(n)]
    rm = builder.roadmap(frozenset())
    centres = np.array([_centre(builder.inner[t.region]) for t in targets])
    pos = [prob.starts[a].astype(float) for a in range(n)]
    spent = [0.0] * n
    # travel estimates: shortest paths from each robot's position to every target's centre,
    # one roadmap query per position (the visit points are refined when the plan is built)
    reach = [rm.paths_to(pos[a], centres)[0] for a in range(n)]
    stay = [t.dwell if math.isfinite(t.dwell) else 0.0 for t in targets]
    left = [i for i, t in enumerate(targets) if not t.closing]
    while left:
        if time.perf_counter() > deadline:
            return None
        best: tuple[float, int, int] | None = None
        for ti in left:
            agent = only if targets[ti].agent is None else targets[ti].agent
            for a in range(n) if agent is None else [agent]:
                finish = spent[a] + reach[a][ti] / builder.speed + stay[ti]
                if math.isfinite(finish) and (best is None or finish < best[0]):
                    best = (finish, a, ti)
        if best is None:
            return None
        finish, a, ti = best
        seqs[a].append(ti)
        spent[a], pos[a] = finish, centres[ti]
        reach[a] = rm.paths_to(pos[a], centres)[0]
        left.remove(ti)
    for ti, t in enumerate(targets):
        if not t.closing:
            continue
        if t.agent is not None:
            seqs[t.agent].append(ti)
            continue
        # a closing visit for any robot: the one that ends nearest to it
        a = int(np.argmin([reach[a][ti] for a in range(n)])) if only is None else only
        seqs[a].append(ti)
    return tuple(tuple(s) for s in seqs)


def candidate_splits(builder: SeedBuilder, deadline: float = math.inf) -> list[State]:
    """The earliest-finish split, then (for up to ``SOLO_UP_TO`` robots) each robot
    serving every shared target alone; distinct states only."""
    n = builder.problem.n_agents
    out: list[State] = []
    for only in [None, *(range(n) if 1 < n <= SOLO_UP_TO else [])]:
        split = earliest_finish_split(builder, deadline, only)
        if split is not None and split not in out:
            out.append(split)
    return out


SOLO_UP_TO = 3
"""Robots up to which :func:`candidate_splits` also offers one robot doing every shared
visit (one candidate per robot)."""


def _centre(box: np.ndarray) -> np.ndarray:
    return np.array([(box[0] + box[1]) / 2, (box[2] + box[3]) / 2])
