"""Discrete search over visit orders and agent-to-target assignments.

A candidate is, per agent, a sequence of targets (regions to visit, from
:mod:`planners.planning.reading`). It becomes a timed plan by chaining shortest
collision-free paths (:mod:`planners.planning.roadmap`) at a fraction of vmax,
dwelling where the formula asks to stay, and ending at the goal. Candidates
are ranked by *exact* robustness of each top-level conjunct (the sum of their
violations, then the duration), with a beam search appending one
(agent, target) at a time. The greedy nearest-target completion is what the
first beam level amounts to; the other beam entries are what rescues the
cases where greedy is wrong (a key that must come before a nearer door).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from planners.planning.allocation import State, candidate_splits
from planners.planning.geometry import interpolate, segments_hit_boxes, shrink_box
from planners.planning.problem import PlanningProblem
from planners.planning.reading import Target, TaskReading
from planners.planning.roadmap import Roadmap, make_roadmap
from planners.planning.verify import hold_until, required_duration
from planners.stl.formula import EachAgent, Finally, Formula
from planners.stl.robustness import robustness_of_parts


@dataclass
class Candidate:
    """A seed plan with its exact scores."""

    state: State
    waypoints: list[np.ndarray]
    robustness: float
    violation: float  # sum over conjuncts of min(rho, 0), horizon overrun included
    duration: float
    source: str
    crossings: int = 0  # legs that had to cross a region the task keeps out of
    late: bool = False  # longer than the horizon even at the full speed limit
    # violated conjuncts other than eventualities (F ...): orderings, prohibitions and
    # responses, which a longer sequence may or may not mend
    hard: int = 0
    sequence: State | None = None  # the visits the plan makes, where more than ``state``
    # robot-robot time in conflict (seconds, summed over pairs closer than two radii plus
    # the margin) of the plans as built, each robot on its own: ranks satisfying seeds
    conflicts: float = 0.0

    @property
    def visits(self) -> State:
        """Per agent the targets its plan visits, in order."""
        return self.state if self.sequence is None else self.sequence

    @property
    def key(self) -> tuple[int, float, float]:
        return (self.crossings, -round(self.violation, 9), self.duration)

    @property
    def orderly_key(self) -> tuple[int, int, float, float]:
        """Fewest violated non-eventualities first: a prefix visiting fewer regions in a
        right order before one visiting more in a wrong order."""
        return (self.crossings, self.hard, -round(self.violation, 9), self.duration)


def region_margin(box: np.ndarray, depth: float = 0.4) -> float:
    """How deep inside a region the seed aims: ``depth`` times its smaller half-extent."""
    return depth * 0.5 * float(min(box[1] - box[0], box[3] - box[2]))


class SeedBuilder:
    """Turns per-agent target sequences into timed plans, and scores them."""

    def __init__(
        self,
        problem: PlanningProblem,
        reading: TaskReading,
        *,
        clearance: float,
        speed: float,
        avoid_margin: float,
        depth: float = 0.4,
        deadline: float = math.inf,
    ) -> None:
        self.problem = problem
        self.deadline = deadline  # for the roadmaps: RoadmapTimeout past it
        self.reading = reading
        self.targets: list[Target] = reading.targets
        self.clearance = clearance
        self.speed = speed
        ws = np.array(problem.workspace, dtype=float)
        r = problem.radius
        self.workspace = np.array([ws[0] + r, ws[1] - r, ws[2] + r, ws[3] - r])
        obs = np.array(problem.obstacles, dtype=float).reshape(-1, 4)
        self.hard = obs + np.array([-clearance, clearance, -clearance, clearance])
        self.region_boxes = {k: np.array(v, dtype=float) for k, v in problem.regions.items()}
        self.avoid_margin = avoid_margin
        self.inner = {
            name: shrink_box(box, region_margin(box, depth))
            for name, box in self.region_boxes.items()
        }
        # where several robots end in one region, they park less deep (room for all)
        self.shallow = {
            name: shrink_box(box, region_margin(box, 0.5 * depth))
            for name, box in self.region_boxes.items()
        }
        self._roadmaps: dict[frozenset[str], Roadmap] = {}
        self._legs: dict[tuple, tuple[float, np.ndarray | None, int]] = {}
        self._crossings = 0
        self.evaluations = 0
        self.formula = problem.formula
        self.eventual = [_eventual(c) for c in reading.conjuncts]
        regions = dict(problem.regions)
        self._regions = regions
        self.min_duration = required_duration(problem)
        self.min_margin = min(
            (region_margin(self.region_boxes[t.region], depth) for t in self.targets),
            default=0.05 * problem.scale,
        )

    # --- geometry -------------------------------------------------------------

    def roadmap(self, blocked: frozenset[str]) -> Roadmap:
        rm = self._roadmaps.get(blocked)
        if rm is None:
            extra = [
                self.region_boxes[name] + np.array([-1, 1, -1, 1]) * self.avoid_margin
                for name in sorted(blocked)
            ]
            boxes = np.vstack([self.hard, *extra]) if extra else self.hard
            rm = make_roadmap(boxes, self.workspace, self.problem.scale, self.deadline)
            self._roadmaps[blocked] = rm
        return rm

    def _candidates(
        self, region: str, q: np.ndarray, rm: Roadmap, deep: bool = False
    ) -> np.ndarray:
        box = self.shallow[region] if deep else self.inner[region]
        xs = np.linspace(box[0], box[1], 5)
        ys = np.linspace(box[2], box[3], 5)
        grid = np.array([(x, y) for x in xs for y in ys])
        proj = np.column_stack(
            [
                np.clip(np.vstack([q[None, :], rm.nodes])[:, 0], box[0], box[1]),
                np.clip(np.vstack([q[None, :], rm.nodes])[:, 1], box[2], box[3]),
            ]
        )
        pts = np.vstack([proj, grid])
        return pts[rm.free(pts)]

    def leg(
        self,
        q: np.ndarray,
        region: str | None,
        point: np.ndarray | None,
        blocked: frozenset[str],
        *,
        deep: bool = False,
    ) -> tuple[float, np.ndarray | None, int]:
        """Shortest path from q to the region (its deep part) or to a point.

        Tries with the blocked regions kept out first; if that has no path,
        allows them and reports how many it crosses (the search ranks such
        legs last).
        """
        key = (
            round(float(q[0]), 9),
            round(float(q[1]), 9),
            region,
            None if point is None else (round(float(point[0]), 9), round(float(point[1]), 9)),
            blocked,
            deep,
        )
        hit = self._legs.get(key)
        if hit is not None:
            return hit
        out: tuple[float, np.ndarray | None, int] = (math.inf, None, 0)
        tiers = [blocked, frozenset()] if blocked else [frozenset()]
        for level, tier in enumerate(tiers):
            rm = self.roadmap(tier)
            cands = point[None, :] if point is not None else self._candidates(region, q, rm, deep)
            if cands.shape[0] == 0:
                continue
            costs, paths = rm.paths_to(q, cands, best_only=not deep)
            i = int(np.argmin(costs))
            if deep and math.isfinite(costs[i]):
                # park at the far side of the region (from where the path enters it),
                # leaving room for the robots that come after
                ok = np.flatnonzero(np.isfinite(costs))
                far = np.linalg.norm(cands[ok] - cands[i], axis=1)
                i = int(ok[np.argmax(far)])
                costs, paths = rm.paths_to(q, cands[i : i + 1])
                cands, i = cands[i : i + 1], 0
            if math.isfinite(costs[i]):
                crossed = 0
                if level > 0:
                    path = paths[i]
                    boxes = np.array([self.region_boxes[b] for b in sorted(blocked)])
                    crossed = int(np.sum(np.any(segments_hit_boxes(path[:-1], path[1:], boxes), 0)))
                out = (float(costs[i]), paths[i], crossed)
                break
        self._legs[key] = out
        return out

    def append_cost(self, parent: Candidate, child: State) -> float:
        """Length of the leg a child adds to its parent (the greedy nearest-target order)."""
        changed = [i for i, (o, c) in enumerate(zip(parent.state, child, strict=True)) if o != c]
        if not changed:
            return 0.0
        a = changed[0]
        old, seq = parent.state[a], child[a]
        # the changed agent visits seq[k] after seq[k-1]: cost from there
        k = next((i for i in range(len(seq)) if i >= len(old) or seq[i] != old[i]), len(seq) - 1)
        tgt = self.targets[seq[k]]
        plan = parent.waypoints[a]
        if k == 0:
            q = self.problem.starts[a].astype(float)
        else:
            prev = self.targets[seq[k - 1]]
            box = self.region_boxes[prev.region]
            inside = (
                (plan[:, 0] > box[0])
                & (plan[:, 0] < box[1])
                & (plan[:, 1] > box[2])
                & (plan[:, 1] < box[3])
            )
            q = plan[np.flatnonzero(inside)[-1], :2] if np.any(inside) else plan[-1, :2]
        box = self.inner[tgt.region]
        p = np.clip(q, [box[0], box[2]], [box[1], box[3]])
        return float(np.linalg.norm(p - q))

    # --- plans ------------------------------------------------------------------

    def build(self, state: State, *, improve: bool = False) -> list[np.ndarray] | None:
        """The timed plan of a state; None when some leg has no path.

        Each visit goes to the nearest deep point of its region (greedy); with
        ``improve`` the visit points are then moved, one at a time, to where
        the detour via them (previous point -> region -> next point) is
        shortest, which matters when the time limit is tight.
        """
        prob = self.problem
        plans: list[np.ndarray] = []
        self._crossings = 0
        parked: list[np.ndarray] = []
        for a in range(prob.n_agents):
            visits = self._visits(a, state[a])
            if visits is None:
                return None
            if improve:
                self._improve(a, visits)
            if prob.n_agents > 1 and prob.goals is None and visits:
                self._park(a, visits, parked)
                parked.append(visits[-1][1])
            rows = self._timed(a, visits)
            if rows is None:
                return None
            plans.append(rows)
        return hold_until(plans, self.min_duration)

    def _visits(self, a: int, seq: tuple[int, ...]) -> list[list] | None:
        """Greedy visit points: [target, point, blocked set of the leg to it] per visit
        (and, for a recurrence's visits, the time to stay until)."""
        prob = self.problem
        if any(self.targets[ti].repeats for ti in seq):
            out = self._schedule(a, seq)
            if out is None or prob.goals is None:
                return out
            pos = out[-1][1] if out else prob.starts[a].astype(float)
            inside = {n for n, b in self.region_boxes.items() if _inside(pos, b)}
            visited = [v[0].region for v in out]
            blocked = frozenset(self.reading.blocked(visited) - inside)
            return [*out, [None, prob.goals[a].astype(float), blocked]]
        pos = prob.starts[a].astype(float)
        visited: list[str] = []
        out: list[list] = []
        for ti in seq:
            tgt = self.targets[ti]
            inside = {n for n, b in self.region_boxes.items() if _inside(pos, b)}
            blocked = frozenset(self.reading.blocked(visited) - {tgt.region} - inside)
            deep = tgt.terminal and prob.n_agents > 1
            _cost, path, _crossed = self.leg(pos, tgt.region, None, blocked, deep=deep)
            if path is None:
                return None
            pos = path[-1]
            out.append([tgt, pos, blocked])
            visited.append(tgt.region)
        if prob.goals is not None:
            inside = {n for n, b in self.region_boxes.items() if _inside(pos, b)}
            out.append(
                [
                    None,
                    prob.goals[a].astype(float),
                    frozenset(self.reading.blocked(visited) - inside),
                ]
            )
        return out

    def _park(self, a: int, visits: list[list], parked: list[np.ndarray]) -> None:
        """Move the last visit point (where the robot stays) off the points where robots
        planned before it stay, to the nearest free point of the region that is."""
        sep = 1.2 * (self.clearance + self.problem.radius)
        point = visits[-1][1]
        if all(np.linalg.norm(point - q) >= sep for q in parked):
            return
        box = self.shallow[visits[-1][0].region]
        grid = np.array(
            [(x, y) for x in np.linspace(box[0], box[1], 7) for y in np.linspace(box[2], box[3], 7)]
        )
        grid = grid[self.roadmap(visits[-1][2]).free(grid)]
        far = np.array([all(np.linalg.norm(g - q) >= sep for q in parked) for g in grid], bool)
        if not np.any(far):
            return
        grid = grid[far]
        before = visits[-2][1] if len(visits) > 1 else self.problem.starts[a].astype(float)
        visits[-1][1] = grid[int(np.argmin(np.linalg.norm(grid - before, axis=1)))]

    def _trip(
        self, pos: np.ndarray, ti: int, visited: list[str]
    ) -> tuple[float, np.ndarray, frozenset[str]] | None:
        """Seconds from ``pos`` to target ``ti``'s region, the point reached, and the
        regions kept out of on the way; None without a path."""
        tgt = self.targets[ti]
        inside = {n for n, b in self.region_boxes.items() if _inside(pos, b)}
        blocked = frozenset(self.reading.blocked(visited) - {tgt.region} - inside)
        cost, path, _crossed = self.leg(pos, tgt.region, None, blocked)
        if path is None:
            return None
        return cost / self.speed, path[-1], blocked

    def _schedule(self, a: int, seq: tuple[int, ...]) -> list[list] | None:
        """Visits of a sequence that serves recurrences (``G[a,b] F[0,w] R``).

        The one-off targets keep their order; before each, the robot checks that
        it could still reach every recurrence in time afterwards (earliest due
        first) and otherwise serves the most urgent recurrence first. Each
        recurrence visit makes the next one due 0.9 windows later. With no
        one-off target left, the robot stays in each recurrence's region as long
        as the others allow, so that several recurrences become a cyclic tour and
        a single one a stay to the end of its span.
        """
        targets = self.targets
        once = [ti for ti in seq if not targets[ti].repeats]
        recs = list(dict.fromkeys(ti for ti in seq if targets[ti].repeats))
        due = {r: targets[r].earliest + 0.9 * targets[r].period for r in recs}
        pending = set(recs)
        pos = self.problem.starts[a].astype(float)
        t = 0.0
        visited: list[str] = []
        out: list[list] = []

        def feasible(point: np.ndarray, when: float, regions: list[str]) -> bool:
            q, tq = point, when
            for r in sorted(pending, key=due.__getitem__):
                trip = self._trip(q, r, regions)
                if trip is None:
                    return False
                tq += trip[0]
                if tq > due[r]:
                    return False
                q = trip[1]
            return True

        limit = len(once) + 4 * sum(targets[r].repeats for r in recs) + 8
        for _step in range(limit):
            if not once and not pending:
                break
            rest = bool(once) and not (targets[once[0]].closing and pending)
            if rest:
                ti = once[0]
                tgt = targets[ti]
                trip = self._trip(pos, ti, visited)
                if trip is None:
                    return None
                dt, point, blocked = trip
                stay = tgt.dwell if math.isfinite(tgt.dwell) else 0.0
                arrive = t + dt
                leave = max(arrive + stay * 1.02 + 1e-3 if stay > 0 else arrive, tgt.earliest)
                urgent = min(pending, key=due.__getitem__) if pending else None
                if urgent is None or feasible(point, leave, [*visited, tgt.region]):
                    go = True
                else:  # serve the recurrence first, unless the target fits no better then
                    go = not self._fits_after(urgent, ti, pos, t, visited, due, feasible)
                if go:
                    out.append([tgt, point, blocked])
                    pos, t = point, leave
                    visited.append(tgt.region)
                    once.pop(0)
                    continue
            if not pending:
                break
            r = min(pending, key=due.__getitem__)
            tgt = targets[r]
            trip = self._trip(pos, r, visited)
            if trip is None:
                return None
            dt, point, blocked = trip
            arrive = t + dt
            hold = max(arrive, tgt.earliest) + 1e-3
            if not rest:  # nothing else to do: stay as long as the other recurrences allow
                latest = tgt.span_end + 1e-3
                for q in pending - {r}:
                    other = self._trip(point, q, [*visited, tgt.region])
                    if other is not None:
                        latest = min(latest, due[q] - other[0])
                hold = max(hold, latest)
            out.append([tgt, point, blocked, hold])
            pos, t = point, hold
            visited.append(tgt.region)
            due[r] = hold + 0.9 * tgt.period
            if hold >= tgt.span_end:
                pending.discard(r)
        return out

    def _fits_after(
        self,
        r: int,
        ti: int,
        pos: np.ndarray,
        t: float,
        visited: list[str],
        due: dict[int, float],
        feasible: Callable[[np.ndarray, float, list[str]], bool],
    ) -> bool:
        """Whether target ``ti`` fits between the recurrences once ``r`` is served first."""
        rec, tgt = self.targets[r], self.targets[ti]
        first = self._trip(pos, r, visited)
        if first is None:
            return False
        hold = max(t + first[0], rec.earliest) + 1e-3
        then = [*visited, rec.region]
        back = self._trip(first[1], ti, then)
        if back is None:
            return False
        stay = tgt.dwell if math.isfinite(tgt.dwell) else 0.0
        leave = max(hold + back[0] + stay * 1.02, tgt.earliest)
        saved = due[r]
        due[r] = hold + 0.9 * rec.period
        try:
            return feasible(back[1], leave, [*then, tgt.region])
        finally:
            due[r] = saved

    def _improve(self, a: int, visits: list[list], sweeps: int = 2) -> None:
        """Coordinate descent on the visit points (each between its neighbours)."""
        start = self.problem.starts[a].astype(float)
        for _ in range(sweeps):
            for k, (tgt, point, blocked, *_hold) in enumerate(visits):
                if tgt is None or (tgt.terminal and self.problem.n_agents > 1):
                    continue
                prev = start if k == 0 else visits[k - 1][1]
                nxt = visits[k + 1] if k + 1 < len(visits) else None
                box = self.inner[tgt.region]
                seg = prev + np.linspace(0, 1, 11)[:, None] * (
                    (nxt[1] if nxt is not None else prev) - prev
                )
                xs, ys = np.linspace(box[0], box[1], 5), np.linspace(box[2], box[3], 5)
                cands = np.vstack(
                    [
                        point[None, :],
                        np.column_stack(
                            [np.clip(seg[:, 0], box[0], box[1]), np.clip(seg[:, 1], box[2], box[3])]
                        ),
                        np.array([(x, y) for x in xs for y in ys]),
                    ]
                )
                rm = self.roadmap(blocked)
                cands = cands[rm.free(cands)]
                if cands.shape[0] == 0:
                    continue
                cost, _ = rm.paths_to(prev, cands, best_only=True)
                if nxt is not None:
                    rm2 = self.roadmap(nxt[2])
                    back, _ = rm2.paths_to(nxt[1], cands, best_only=True)
                    cost = cost + back
                i = int(np.argmin(cost))
                if math.isfinite(cost[i]):
                    visits[k][1] = cands[i]

    def _timed(self, a: int, visits: list[list]) -> np.ndarray | None:
        """Rows (x, y, t) through the visit points at the seed speed, with the stays."""
        pos = self.problem.starts[a].astype(float)
        t = 0.0
        rows = [(pos[0], pos[1], 0.0)]
        for tgt, point, blocked, *hold in visits:
            _cost, path, crossed = self.leg(pos, None, point, blocked)
            if path is None:
                return None
            self._crossings += crossed
            t = append_path(rows, path, t, self.speed)
            pos = path[-1]
            if tgt is None:
                continue
            stay = tgt.dwell if math.isfinite(tgt.dwell) else 0.0
            if hold:  # a recurrence's visit, scheduled by _schedule
                until = hold[0]
            else:
                until = max(t + stay * 1.02 + 1e-3 if stay > 0 else t, tgt.earliest + 1e-3)
            if until > t:
                rows.append((pos[0], pos[1], until))
                t = until
        return _dedupe(np.array(rows, dtype=float))

    def evaluate(self, state: State, source: str) -> Candidate | None:
        plans = self.build(state)
        if plans is None:
            return None
        cand = self.score(plans, state, source)
        cand.crossings = self._crossings
        done = self.completed(state)
        if done != state:  # scored as if each robot then made its follow-up visit
            more = self.build(done)
            if more is not None:
                alt = self.score(more, state, source)
                alt.crossings, alt.sequence = self._crossings, done
                if alt.key < cand.key:
                    cand = alt
        if cand.late and state != tuple(() for _ in state):
            better = self.build(state, improve=True)
            if better is not None:
                alt = self.score(better, state, source)
                alt.crossings = self._crossings
                if alt.key < cand.key:
                    cand = alt
        return cand

    def completed(self, state: State) -> State:
        """``state`` with, per agent that visited something, the nearest follow-up target
        appended where its last visit is not one (``F (a & F b)``: b after a)."""
        follow = self.reading.followups
        if not follow:
            return state
        out = []
        for a, seq in enumerate(state):
            if not seq or self.targets[seq[-1]].region in follow or self.targets[seq[-1]].closing:
                out.append(seq)
                continue
            options = [
                i
                for i, t in enumerate(self.targets)
                if t.region in follow and t.agent in (None, a) and not t.closing
            ]
            if not options:
                out.append(seq)
                continue
            here = self.inner[self.targets[seq[-1]].region]
            mid = np.array([(here[0] + here[1]) / 2, (here[2] + here[3]) / 2])

            out.append((*seq, min(options, key=lambda i, q=mid: self._gap(q, i))))
        return tuple(out)

    def _gap(self, q: np.ndarray, target: int) -> float:
        """Straight-line distance from q to the deep part of a target's region."""
        box = self.inner[self.targets[target].region]
        return float(np.linalg.norm(np.clip(q, box[[0, 2]], box[[1, 3]]) - q))

    def score(self, plans: list[np.ndarray], state: State, source: str) -> Candidate:
        self.evaluations += 1
        prob = self.problem
        duration = float(max(p[-1, 2] for p in plans))
        if duration > prob.horizon:
            # the seed speed leaves a reserve: use it before calling the plan late
            squeeze = prob.horizon / duration
            if self.speed / squeeze <= 0.995 * prob.vmax:
                plans = [np.column_stack([p[:, :2], p[:, 2] * squeeze]) for p in plans]
        traj = common_grid(plans, self.problem.vmax, self.min_margin)
        vals = [
            float(np.clip(v, -10 * prob.scale, 10 * prob.scale))
            for v in conjunct_values(prob.formula, self.reading.conjuncts, traj, self._regions)
        ]
        rho = min(vals) if vals else math.inf
        duration = float(max(p[-1, 2] for p in plans))
        violation = sum(min(v, 0.0) for v in vals)
        hard = sum(v < 0 and not e for v, e in zip(vals, self.eventual, strict=True))
        over = duration - self.problem.horizon
        if over > 0:
            violation -= over * self.problem.vmax
            rho = min(rho, -over * self.problem.vmax)
        cand = Candidate(state, plans, rho, violation, duration, source, late=over > 0, hard=hard)
        if prob.n_agents > 1:
            cand.conflicts = conflict_time(traj, self.clearance + prob.radius)
        return cand


def conflict_time(traj: list[np.ndarray], distance: float) -> float:
    """Seconds, summed over robot pairs, during which two robots sampled on one time grid
    (rows ``x, y, t``) are closer than ``distance``: how much the prioritised search will
    have to resolve (zero for plans that never meet)."""
    if len(traj) < 2 or traj[0].shape[0] < 2:
        return 0.0
    times = traj[0][:, 2]
    dt = np.diff(times)
    pos = np.stack([w[:, :2] for w in traj])  # (robots, samples, 2)
    total = 0.0
    for i in range(len(traj) - 1):
        gap = np.linalg.norm(pos[i + 1 :] - pos[i][None], axis=2)  # (others, samples)
        close = gap < distance
        total += float(np.sum((close[:, 1:] | close[:, :-1]) * dt[None, :]))
    return total


def _eventual(formula: Formula) -> bool:
    """``F ...`` (per agent or not): a conjunct that a later visit can still satisfy."""
    while isinstance(formula, EachAgent):
        formula = formula.arg
    return isinstance(formula, Finally)


def conjunct_values(
    formula: Formula, parts: list[Formula], traj: list[np.ndarray], regions: dict
) -> list[float]:
    """Exact robustness of each conjunct at t = 0, sharing one evaluation of common parts."""
    return robustness_of_parts(formula, parts, traj, regions)


def common_grid(plans: list[np.ndarray], vmax: float, resolution: float) -> list[np.ndarray]:
    """All agents resampled on one time grid: every waypoint time plus a uniform step.

    The step lets no robot move more than ``resolution`` between samples.
    """
    end = max(float(p[-1, 2]) for p in plans)
    step = max(resolution / max(vmax, 1e-9), end / 4000.0, 1e-6)
    uniform = np.arange(0.0, end + 0.5 * step, step)
    times = np.unique(np.concatenate([uniform, *(p[:, 2] for p in plans), [end]]))
    times = times[times <= end + 1e-12]
    keep = np.concatenate([[True], np.diff(times) > 1e-9])
    times = times[keep]
    return [np.column_stack([interpolate(p, times), times]) for p in plans]


def _inside(p: np.ndarray, box: np.ndarray) -> bool:
    return bool(box[0] < p[0] < box[1] and box[2] < p[1] < box[3])


def append_path(rows: list, path: np.ndarray, t: float, speed: float) -> float:
    for a, b in itertools.pairwise(path):
        d = float(np.linalg.norm(b - a))
        if d <= 1e-12:
            continue
        t += d / speed
        rows.append((float(b[0]), float(b[1]), t))
    return t


def _dedupe(rows: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.diff(rows[:, 2]) > 1e-9])
    return rows[keep]


def beam_search(
    builder: SeedBuilder,
    *,
    width: int,
    max_depth: int,
    deadline: float,
    max_solutions: int = 3,
    branching: int = 8,
    max_expansions: int | None = None,
) -> Iterator[Candidate]:
    """Yield satisfying candidates (exact robustness > 0) best-first; the best failures last.

    Each level appends one target to one agent's sequence (before a closing
    target, which must stay last) and keeps the ``width`` best states. Where
    the formula makes some region lift avoidances (``!a U b``: a *bridge*),
    a level may also append the bridge and then the target, so that routes
    that must pass a hub between rooms (``G (enter(a) -> (!rest U enter(hub)))``)
    are reachable without the hub ever looking good on its own. Before the first level a
    few complete candidates are judged (:func:`planners.planning.allocation.candidate_splits`
    and, with several robots, :func:`balanced_state`); with several robots, satisfying
    children whose robots meet are offered after those whose robots never do.

    The search stops at ``deadline`` (a ``time.perf_counter()`` value) or after
    ``max_expansions`` evaluated child states, whichever comes first: with a
    far deadline, the count alone decides, so the result does not depend on
    the machine's speed.
    """
    prob = builder.problem
    n = prob.n_agents
    targets = builder.targets
    bridge_regions = (
        set().union(*builder.reading.unlock.values()) if builder.reading.unlock else set()
    )
    bridges = [i for i, t in enumerate(targets) if t.region in bridge_regions and not t.closing]
    start: State = tuple(() for _ in range(n))
    root = builder.evaluate(start, "search")
    seen: set[State] = {start}
    found = 0
    budget = math.inf if max_expansions is None else max_expansions
    expanded = 0
    best: Candidate | None = root
    if root is not None and root.robustness > 0:
        found += 1
        yield root
    frontier = [root] if root is not None else []
    # complete candidates first: the earliest-finish splits (roadmap travel times) and,
    # with several robots, the balanced tours (shortest longest tour); an unsatisfying one
    # stays open to the beam's own levels (not marked seen)
    splits: list[State | None] = list(candidate_splits(builder, deadline)) if targets else []
    if n > 1:
        splits.append(balanced_state(builder))
    for split in splits:
        if split is None or split in seen:
            continue
        cand = builder.evaluate(split, "search")
        if cand is None:
            continue
        if cand.robustness > 0:
            seen.add(split)
            found += 1
            yield cand
            if found >= max_solutions:
                return
        elif best is None or cand.key < best.key:
            best = cand
    for _depth in range(max_depth):
        if not frontier or time.perf_counter() > deadline or found >= max_solutions:
            break
        if expanded >= budget:
            break
        children: list[Candidate] = []
        for cand in frontier:
            fresh = [c for c in _expansions(cand.state, targets, n) if c not in seen]
            bridged = [
                c
                for c in _bridged(cand.state, targets, n, bridges)
                if c not in seen and c not in fresh
            ]
            # evaluate the children whose new leg is shortest first (greedy order)
            fresh.sort(key=lambda c: builder.append_cost(cand, c))
            bridged.sort(key=lambda c: builder.append_cost(cand, c))
            fresh = fresh[:branching] + list(dict.fromkeys(bridged))[: max(1, branching // 2)]
            # several robots: a parent's satisfying children whose robots meet are offered
            # after those whose robots never do, fewest conflicts first
            held: list[Candidate] = []
            for child_state in fresh:
                if expanded >= budget:
                    break
                expanded += 1
                seen.add(child_state)
                child = builder.evaluate(child_state, "search")
                if child is None:
                    continue
                if best is None or child.key < best.key:
                    best = child
                if child.robustness > 0:
                    if n > 1 and child.conflicts > 0:
                        held.append(child)
                    else:
                        found += 1
                        yield child
                        if found >= max_solutions:
                            return
                children.append(child)
                if time.perf_counter() > deadline:
                    break
            held.sort(key=lambda c: (c.crossings, c.conflicts, c.duration))
            for child in held:
                found += 1
                yield child
                if found >= max_solutions:
                    return
        # half the beam by the total violation, half by ordering: either alone loses
        # tasks the other solves (responses G (a -> F b) look bad until b is appended;
        # hub orders look good too early by the total)
        children.sort(key=lambda c: c.key)
        frontier = children[:width]
        orderly = sorted(children[width:], key=lambda c: c.orderly_key)
        frontier += orderly[: max(1, width // 2)]
    if found == 0 and best is not None:
        yield best


def _movable(builder: SeedBuilder) -> list[int]:
    """Targets any robot may take (not closing, not recurrences, not follow-ups)."""
    follow = builder.reading.followups
    return [
        i
        for i, t in enumerate(builder.targets)
        if t.agent is None and not t.closing and not t.repeats and t.region not in follow
    ]


def _centre(builder: SeedBuilder, ti: int) -> np.ndarray:
    box = builder.inner[builder.targets[ti].region]
    return np.array([(box[0] + box[1]) / 2, (box[2] + box[3]) / 2])


def _tour_length(builder: SeedBuilder, a: int, seq: list[int]) -> float:
    """Straight-line length of robot ``a``'s tour through its targets' centres."""
    pts = [builder.problem.starts[a].astype(float), *(_centre(builder, ti) for ti in seq)]
    return float(sum(np.linalg.norm(q - p) for p, q in itertools.pairwise(pts)))


def balanced_state(builder: SeedBuilder) -> State | None:
    """A split of the any-robot targets that keeps the longest tour short (makespan).

    Farthest targets first, each inserted where it lengthens a tour least, into
    the tour that is then shortest (straight lines between region centres: a
    guess the exact scores judge). None with one robot or fewer than two such
    targets; the follow-up visits (a drop-off after pickups) are appended by
    :meth:`SeedBuilder.completed` when the state is scored.
    """
    n = builder.problem.n_agents
    movable = _movable(builder)
    if n < 2 or len(movable) < 2:
        return None
    starts = builder.problem.starts.astype(float)
    middle = starts.mean(axis=0)
    movable.sort(key=lambda ti: -float(np.linalg.norm(_centre(builder, ti) - middle)))
    tours: list[list[int]] = [[] for _ in range(n)]
    for ti in movable:
        best: tuple[float, int, int] | None = None
        for a in range(n):
            for pos in range(len(tours[a]) + 1):
                trial = [*tours[a][:pos], ti, *tours[a][pos:]]
                length = _tour_length(builder, a, trial)
                if best is None or length < best[0]:
                    best = (length, a, pos)
        _length, a, pos = best  # type: ignore[misc]
        tours[a].insert(pos, ti)
    return tuple(tuple(t) for t in tours)


def rebalance(builder: SeedBuilder, cand: Candidate, deadline: float) -> Candidate:
    """A satisfying candidate with any-robot targets moved off the robot that ends last
    while the plan keeps satisfying the formula and the makespan shrinks."""
    n = builder.problem.n_agents
    movable = set(_movable(builder))
    if n < 2 or not movable or cand.robustness <= 0:
        return cand
    best = cand
    while time.perf_counter() < deadline:
        ends = [float(w[-1, 2]) if len(w) > 1 else 0.0 for w in _moving(best.waypoints)]
        last = int(np.argmax(ends))
        receivers = sorted((a for a in range(n) if a != last), key=lambda a: ends[a])[:3]
        improved = None
        for j, ti in enumerate(best.state[last]):
            if ti not in movable:
                continue
            rest = best.state[last][:j] + best.state[last][j + 1 :]
            for a in receivers:
                seq = list(best.state[a])
                closing = len(seq) - (1 if seq and builder.targets[seq[-1]].closing else 0)
                pos = min(
                    range(closing + 1),
                    key=lambda p, s=seq, t=ti, r=a: _tour_length(builder, r, [*s[:p], t, *s[p:]]),
                )
                state = list(best.state)
                state[last] = rest
                state[a] = tuple([*seq[:pos], ti, *seq[pos:]])
                trial = builder.evaluate(tuple(state), best.source)
                if (
                    trial is not None
                    and trial.robustness > 0
                    and trial.duration < (improved or best).duration - 1e-6
                ):
                    improved = trial
                if time.perf_counter() > deadline:
                    break
        if improved is None:
            break
        best = improved
    return best


def _moving(plans: list[np.ndarray]) -> list[np.ndarray]:
    """Each plan without the rows where the robot only holds still at its end."""
    out = []
    for w in plans:
        k = len(w)
        while k > 1 and np.allclose(w[k - 1, :2], w[k - 2, :2]):
            k -= 1
        out.append(w[:k])
    return out


def _bridged(state: State, targets: list[Target], n: int, bridges: list[int]) -> Iterator[State]:
    """States with two more visits: a bridge then another target, or a target then a bridge.

    A bridge may be visited once more than there are targets (a hub between every two)."""
    cap = len(targets) + 1
    for b in bridges:
        for one in _expansions(state, targets, n, only=b, cap=cap):
            yield from _expansions(one, targets, n, exclude=b)
        for one in _expansions(state, targets, n, exclude=b):
            yield from _expansions(one, targets, n, only=b, cap=cap)


def _expansions(
    state: State,
    targets: list[Target],
    n: int,
    *,
    only: int | None = None,
    exclude: int | None = None,
    cap: int = 3,
) -> Iterator[State]:
    """States with one more (agent, target) visit: target ``only``, or any but ``exclude``."""
    counts: dict[int, int] = {}
    for seq in state:
        for ti in seq:
            counts[ti] = counts.get(ti, 0) + 1
    for ti, tgt in enumerate(targets):
        if (only is not None and ti != only) or ti == exclude:
            continue
        if counts.get(ti, 0) >= (1 if tgt.closing or tgt.repeats else cap):
            continue
        agents = range(n) if tgt.agent is None else [tgt.agent]
        for a in agents:
            seq = state[a]
            if tgt.repeats:  # a recurrence joins a sequence once; _schedule spaces its visits
                yield tuple((*s, ti) if i == a else s for i, s in enumerate(state))
                continue
            if tgt.closing:
                if any(targets[x].closing for x in seq):
                    continue
                new = (*seq, ti)
            elif seq and targets[seq[-1]].closing:
                if seq[-1] == ti or (len(seq) > 1 and seq[-2] == ti):
                    continue
                new = (*seq[:-1], ti, seq[-1])
            else:
                if seq and seq[-1] == ti:
                    continue
                new = (*seq, ti)
            yield tuple(new if i == a else s for i, s in enumerate(state))
