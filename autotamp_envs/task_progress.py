"""Task progress: what the trajectory so far has done, as numbers an RL policy can read.

The array observation (``observation="array"``) carries these features so that
the tasks' temporal structure is visible in the current observation. Per
robot and region (the robot's centre strictly inside the box):

* ``inside``: inside now (0/1);
* ``visited``: inside at some sample so far (0/1);
* ``since_first``: time since it first entered, ``since_last``: time since it
  was last inside, ``stay``: time inside in the current stay (0 when outside);
  all in units of the scenario's horizon, 0 before the first visit.

First entries order the visits (``F (A & F B)`` holds once B was last inside no
earlier than A was first entered; ``!A U B`` needs B entered before A), ``stay``
decides bounded ``G[0,d]`` stays, ``since_last`` the recharge-style deadlines.
Response deadlines, ``G (P -> F[0,d] Q)`` with ``P`` and ``Q`` about regions
(each robot's in ``each_agent``), get one *obligation* slot each: its age, how
long since the oldest ``P`` sample that no ``Q`` has answered yet, in units of
``d`` (0 when nothing is pending), and whether one is pending.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from planners.stl import formula as F

#: Features per robot and region.
REGION_FEATURES = ("inside", "visited", "since_first", "since_last", "stay")
#: Obligation slots in the observation (formulas with more keep the first ones).
MAX_OBLIGATIONS = 4
#: Features per robot and obligation slot: age, pending.
OBLIGATION_FEATURES = ("age", "pending")


@dataclass(frozen=True)
class Obligation:
    """``G (premise -> F[0,deadline] response)``, for one robot (``agent``) or any robot."""

    premise: Any
    response: Any
    deadline: float
    per_agent: bool


def _propositional(node: Any) -> bool:

    if isinstance(node, (F.Enter, F.NotEnter)):
        return True
    if isinstance(node, F.Not):
        return _propositional(node.arg)
    if isinstance(node, (F.And, F.Or, F.Implies, F.Equiv)):
        return _propositional(node.left) and _propositional(node.right)
    return False


def obligations(formula: Any, horizon: float) -> list[Obligation]:
    """The response deadlines among the top-level parts of ``formula``."""

    out: list[Obligation] = []
    stack = [formula]
    while stack:
        node = stack.pop()
        if isinstance(node, F.And):
            stack += [node.right, node.left]
            continue
        per_agent = isinstance(node, F.EachAgent)
        body = node.arg if per_agent else node
        if not (isinstance(body, F.Globally) and body.interval.is_default):
            continue
        imp = body.arg
        if not (isinstance(imp, F.Implies) and isinstance(imp.right, F.Finally)):
            continue
        window = imp.right.interval
        if window.start != 0 or not _propositional(imp.left) or not _propositional(imp.right.arg):
            continue
        deadline = horizon if window.end == math.inf else window.end
        out.append(Obligation(imp.left, imp.right.arg, max(deadline, 1e-9), per_agent))
    return out


def holds(node: Any, inside: np.ndarray, names: Mapping[str, int], agent: int | None) -> np.ndarray:
    """A propositional formula over ``inside`` ``(samples, robots, regions)``: ``(samples,)`` bools.

    ``agent`` binds bare predicates (``each_agent``); unbound, ``enter(R)`` is
    "some robot in R" as in the robustness semantics.
    """

    if isinstance(node, (F.Enter, F.NotEnter)):
        who = node.agent if node.agent is not None else agent
        col = inside[:, :, names[node.region]]
        some = col.any(axis=1) if who is None else col[:, who]
        return some if isinstance(node, F.Enter) else ~some
    if isinstance(node, F.Not):
        return ~holds(node.arg, inside, names, agent)
    a = holds(node.left, inside, names, agent)
    b = holds(node.right, inside, names, agent)
    if isinstance(node, F.And):
        return a & b
    if isinstance(node, F.Or):
        return a | b
    if isinstance(node, F.Implies):
        return ~a | b
    return a == b  # Equiv


class Progress:
    """The features above, updated from each block of new samples (amortised O(1) per sample)."""

    def __init__(
        self,
        regions: Sequence[Sequence[float]],
        names: Sequence[str],
        n_agents: int,
        formula: Any,
        horizon: float,
        slots: int | None = None,
    ) -> None:
        boxes = np.asarray(regions, dtype=float).reshape(-1, 4)
        pad = max(0, (slots or len(boxes)) - len(boxes))
        # Padding slots (an instance with fewer regions) are empty boxes: never inside.
        self.boxes = np.vstack([boxes, np.tile([np.inf, -np.inf, np.inf, -np.inf], (pad, 1))])
        self.names = {n: i for i, n in enumerate(names)}
        self.n_agents = n_agents
        self.horizon = float(horizon)
        self.obligations = obligations(formula, self.horizon)[:MAX_OBLIGATIONS]
        shape = (n_agents, len(self.boxes))
        self.inside = np.zeros(shape, dtype=bool)
        self.visited = np.zeros(shape, dtype=bool)
        self.first = np.zeros(shape)
        self.last = np.zeros(shape)
        self.stay_start = np.zeros(shape)
        self.pending = np.full((n_agents, MAX_OBLIGATIONS), np.nan)  # since when (s), or nan
        self.t = 0.0
        self._deadlines = np.ones(MAX_OBLIGATIONS)
        self._deadlines[: len(self.obligations)] = [ob.deadline for ob in self.obligations]
        self._split = len(self.boxes) * len(REGION_FEATURES)
        self._out = np.zeros((n_agents, feature_count(len(self.boxes))))

    def _inside(self, xy: np.ndarray) -> np.ndarray:
        """``(k, n, 2)`` positions -> ``(k, n, regions)`` strictly-inside flags."""
        x, y = xy[..., 0:1], xy[..., 1:2]
        b = self.boxes
        return (x > b[:, 0]) & (x < b[:, 1]) & (y > b[:, 2]) & (y < b[:, 3])

    def update(self, xy: np.ndarray, times: np.ndarray) -> None:
        """Take in new samples: positions ``(k, n, 2)`` at ``times`` ``(k,)``."""
        ins = self._inside(xy)
        k = len(times)
        any_in = ins.any(axis=0)
        first_in = ins.argmax(axis=0)
        last_in = k - 1 - ins[::-1].argmax(axis=0)
        new = any_in & ~self.visited
        self.first[new] = times[first_in[new]]
        self.last[any_in] = times[last_in[any_in]]
        self.visited |= any_in
        now = ins[-1]
        outside = ~ins
        had_gap = outside.any(axis=0)
        last_out = k - 1 - outside[::-1].argmax(axis=0)
        # A stay that began in this block starts after its last outside sample.
        began = now & (had_gap | ~self.inside)
        start_idx = np.where(had_gap, last_out + 1, 0)
        self.stay_start[began] = times[np.minimum(start_idx[began], k - 1)]
        self.inside = now
        update_obligations(self.pending, self.obligations, ins, times, self.names, self.n_agents)
        self.t = float(times[-1])

    def features(self) -> np.ndarray:
        """``(n, regions * 5 + MAX_OBLIGATIONS * 2)`` float32: region then obligation features."""
        h, t = self.horizon, self.t
        out = self._out
        region = out[:, : self._split].reshape(self.n_agents, -1, len(REGION_FEATURES))
        seen = self.visited
        region[..., 0] = self.inside
        region[..., 1] = seen
        region[..., 2] = (t - self.first) / h * seen
        region[..., 3] = (t - self.last) / h * seen
        region[..., 4] = (t - self.stay_start) / h * self.inside
        obl = out[:, self._split :].reshape(self.n_agents, MAX_OBLIGATIONS, 2)
        pend = ~np.isnan(self.pending)
        obl[..., 0] = np.minimum((t - np.where(pend, self.pending, t)) / self._deadlines, 2.0)
        obl[..., 1] = pend
        return out.astype(np.float32)


def update_obligations(
    pending: np.ndarray,
    obs: Sequence[Obligation],
    ins: np.ndarray,
    times: np.ndarray,
    names: Mapping[str, int],
    n_agents: int,
) -> None:
    """Update ``pending`` ``(n, slots)`` (since when each deadline runs, or nan) from the
    inside flags ``(k, n, regions)`` of new samples at ``times``."""
    k = len(times)
    for j, ob in enumerate(obs):
        # An any-robot obligation is the same for every robot: all rows share it.
        for i in range(n_agents) if ob.per_agent else [None]:
            rows = slice(None) if i is None else i
            p = holds(ob.premise, ins, names, i)
            q = holds(ob.response, ins, names, i)
            if q.any():
                last_q = k - 1 - q[::-1].argmax()
                later = p[last_q + 1 :]
                since = times[last_q + 1 + later.argmax()] if later.any() else np.nan
                pending[rows, j] = since
            elif np.isnan(pending[0 if i is None else i, j]) and p.any():
                pending[rows, j] = times[p.argmax()]


class BatchProgress:
    """:class:`Progress` of ``N`` episodes at once (a leading env axis), for the vector env.

    Every env shares the regions, the formula's obligations and the horizon; the
    arithmetic is the single :class:`Progress`'s, so the features are the same.
    """

    def __init__(self, template: Progress, num_envs: int) -> None:
        self.t0 = template
        self.boxes, self.names, self.n_agents = template.boxes, template.names, template.n_agents
        self.horizon, self.obligations = template.horizon, template.obligations
        shape = (num_envs, self.n_agents, len(self.boxes))
        self.inside = np.zeros(shape, dtype=bool)
        self.visited = np.zeros(shape, dtype=bool)
        self.first = np.zeros(shape)
        self.last = np.zeros(shape)
        self.stay_start = np.zeros(shape)
        self.pending = np.full((num_envs, self.n_agents, MAX_OBLIGATIONS), np.nan)
        self.t = np.zeros(num_envs)
        self._deadlines = template._deadlines
        self._split = template._split
        self._out = np.zeros((num_envs, self.n_agents, feature_count(len(self.boxes))))

    def restart(self, idx: np.ndarray) -> None:
        """Episodes ``idx`` begin: nothing visited, nothing pending."""
        for a in (self.inside, self.visited):
            a[idx] = False
        for a in (self.first, self.last, self.stay_start):
            a[idx] = 0.0
        self.pending[idx] = np.nan
        self.t[idx] = 0.0

    def update(self, idx: np.ndarray, xy: np.ndarray, times: np.ndarray) -> None:
        """New samples of episodes ``idx``: positions ``(k, m, n, 2)`` at ``times`` ``(k, m)``."""
        x, y = xy[..., 0:1], xy[..., 1:2]
        b = self.boxes
        ins = (x > b[:, 0]) & (x < b[:, 1]) & (y > b[:, 2]) & (y < b[:, 3])  # (k, m, n, R)
        k = len(times)
        tt = np.broadcast_to(times[:, :, None, None], ins.shape)

        def at(index: np.ndarray) -> np.ndarray:
            return np.take_along_axis(tt, index[None], 0)[0]

        visited, inside = self.visited[idx], self.inside[idx]
        first, last, stay = self.first[idx], self.last[idx], self.stay_start[idx]
        any_in = ins.any(axis=0)
        new = any_in & ~visited
        first[new] = at(ins.argmax(axis=0))[new]
        last[any_in] = at(k - 1 - ins[::-1].argmax(axis=0))[any_in]
        visited |= any_in
        now = ins[-1]
        outside = ~ins
        had_gap = outside.any(axis=0)
        last_out = k - 1 - outside[::-1].argmax(axis=0)
        began = now & (had_gap | ~inside)
        start_idx = np.where(had_gap, last_out + 1, 0)
        stay[began] = at(np.minimum(start_idx, k - 1))[began]
        self.visited[idx], self.inside[idx] = visited, now
        self.first[idx], self.last[idx], self.stay_start[idx] = first, last, stay
        if self.obligations:
            for m, e in enumerate(idx):
                update_obligations(
                    self.pending[e],
                    self.obligations,
                    ins[:, m],
                    times[:, m],
                    self.names,
                    self.n_agents,
                )
        self.t[idx] = times[-1]

    def features(self) -> np.ndarray:
        """``(N, n, features)`` float32, as :meth:`Progress.features` per env."""
        h, t = self.horizon, self.t[:, None, None]
        out = self._out
        n_env = len(out)
        region = out[:, :, : self._split].reshape(n_env, self.n_agents, -1, len(REGION_FEATURES))
        seen = self.visited
        region[..., 0] = self.inside
        region[..., 1] = seen
        region[..., 2] = (t - self.first) / h * seen
        region[..., 3] = (t - self.last) / h * seen
        region[..., 4] = (t - self.stay_start) / h * self.inside
        obl = out[:, :, self._split :].reshape(n_env, self.n_agents, MAX_OBLIGATIONS, 2)
        pend = ~np.isnan(self.pending)
        obl[..., 0] = np.minimum((t - np.where(pend, self.pending, t)) / self._deadlines, 2.0)
        obl[..., 1] = pend
        return out.astype(np.float32)


def feature_count(n_regions: int) -> int:
    """Progress features per robot for a scenario with ``n_regions`` regions."""
    return n_regions * len(REGION_FEATURES) + MAX_OBLIGATIONS * len(OBLIGATION_FEATURES)
