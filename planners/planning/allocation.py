"""A constructive split of the targets among many robots, for the visit search to start from.

The beam search appends one (robot, target) visit per level and keeps a few
states, which finds orders and assignments for two or three robots; with
eight robots and a dozen targets most of its levels go to states that all
look alike. This gives it one complete candidate at once: each next target
goes to the robot that would *finish* it earliest along shortest paths (an
insertion heuristic for the makespan), so the work is spread over the
robots instead of going to whichever is nearest first. It is judged like
every other candidate (exact robustness), so a wrong guess only costs one
evaluation.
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


def earliest_finish_split(builder: SeedBuilder, deadline: float = math.inf) -> State | None:
    """Per robot a target sequence: every target once, each to the robot that reaches it
    soonest after its earlier ones; closing targets last. None for a single robot, when
    some target cannot be reached, or past ``deadline``."""
    prob = builder.problem
    n = prob.n_agents
    targets = builder.targets
    if n < 2 or not targets:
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
            agent = targets[ti].agent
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
        seqs[int(np.argmin([reach[a][ti] for a in range(n)]))].append(ti)
    return tuple(tuple(s) for s in seqs)


def _centre(box: np.ndarray) -> np.ndarray:
    return np.array([(box[0] + box[1]) / 2, (box[2] + box[3]) / 2])
