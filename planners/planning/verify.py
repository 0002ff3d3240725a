"""The check every plan passes before it is called solved.

Exact robustness is evaluated on a dense resampling of the piecewise-linear
plan (every waypoint time plus a uniform step fine enough that no robot moves
more than a small fraction of the smallest region between samples). Speed,
horizon, goals and workspace are checked per segment; obstacle and
inter-robot clearances are computed *exactly* between samples (segment-to-box
and relative-motion distances), not only at them.

Clearance that a start or goal itself cannot have (a start 0.04 from a wall
with a 0.055 robot radius, as some dataset draws are) is relaxed to what that
point has: the robot must never get closer to that wall than it starts (or
ends). This keeps such problems solvable without ever accepting a plan that
moves deeper into a wall than its given endpoints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planners.planning.geometry import (
    interpolate,
    point_box_distance,
    segment_box_distance,
    segment_origin_distance,
)
from planners.planning.problem import PlanningProblem
from planners.stl.robustness import robustness

SPEED_TOL = 1e-6  # relative
TIME_TOL = 1e-9


@dataclass
class Verification:
    """Outcome of :func:`verify`; ``ok`` iff no violation and robustness > 0."""

    robustness: float
    violations: list[str] = field(default_factory=list)
    max_speed: float = 0.0
    min_obstacle_clearance: float = math.inf
    min_agent_distance: float = math.inf
    samples: int = 0

    @property
    def ok(self) -> bool:
        return not self.violations and self.robustness > 0


def obstacle_clearance(problem: PlanningProblem, wanted: float) -> np.ndarray:
    """Required distance ``(agents, obstacles)``: ``wanted``, or less where an endpoint has less."""
    obs = np.array(problem.obstacles, dtype=float).reshape(-1, 4)
    n = problem.n_agents
    out = np.full((n, obs.shape[0]), float(wanted))
    if obs.shape[0] == 0:
        return out
    have = point_box_distance(problem.starts, obs)
    if problem.goals is not None:
        have = np.minimum(have, point_box_distance(problem.goals, obs))
    return np.minimum(out, np.maximum(have, 0.0))


def dense_times(waypoints: list[np.ndarray], step: float) -> np.ndarray:
    """Every waypoint time of every agent plus a uniform grid, sorted, unique."""
    end = max(float(w[-1, 2]) for w in waypoints)
    step = max(step, end / 20000.0, 1e-6)
    grid = np.arange(0.0, end + 0.5 * step, step)
    times = np.unique(np.concatenate([grid[grid <= end], *(w[:, 2] for w in waypoints), [end]]))
    keep = np.concatenate([[True], np.diff(times) > 1e-9])
    return times[keep]


def resolution(problem: PlanningProblem) -> float:
    """Largest distance a robot may move between two dense samples."""
    sizes = [min(b[1] - b[0], b[3] - b[2]) for b in problem.regions.values()]
    sizes = [s for s in sizes if s > 0]
    smallest = min(sizes, default=problem.scale)
    return max(min(0.05 * smallest, 0.005 * problem.scale), 1e-6 * problem.scale)


def hold_until(waypoints: list[np.ndarray], end: float) -> list[np.ndarray]:
    """Plans extended (robots holding still) so that the longest reaches ``end``."""
    last = max(float(w[-1, 2]) for w in waypoints)
    if last >= end:
        return waypoints
    return [np.vstack([w, [w[-1, 0], w[-1, 1], end]]) for w in waypoints]


def required_duration(problem: PlanningProblem) -> float:
    """The shortest plan for which every bounded window fits (capped at the horizon)."""
    from planners.planning.reading import formula_span

    return min(formula_span(problem.formula), problem.horizon)


def dense_trajectories(problem: PlanningProblem, waypoints: list[np.ndarray]) -> list[np.ndarray]:
    """The plan resampled on the dense common grid, ``(M, 3)`` per agent.

    A plan shorter than the formula's windows is judged as if the robots held
    still until they end (an empty window would otherwise count as satisfied).
    """
    waypoints = hold_until(waypoints, required_duration(problem))
    times = dense_times(waypoints, resolution(problem) / problem.vmax)
    return [np.column_stack([interpolate(w, times), times]) for w in waypoints]


def check_shape(problem: PlanningProblem, waypoints: list[np.ndarray]) -> list[np.ndarray]:
    """Waypoints as float arrays, or a ValueError naming what is malformed."""
    if len(waypoints) != problem.n_agents:
        raise ValueError(f"{len(waypoints)} plan(s) for {problem.n_agents} agent(s)")
    out = []
    for i, w in enumerate(waypoints):
        arr = np.asarray(w, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
            raise ValueError(f"plan of agent {i} has shape {arr.shape}; expected (N, 3)")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"plan of agent {i} has a non-finite value")
        if np.any(np.diff(arr[:, 2]) <= 0):
            raise ValueError(f"plan of agent {i}: times must be strictly increasing")
        out.append(arr)
    return out


def verify(
    problem: PlanningProblem, waypoints: list[np.ndarray], *, clearance_margin: float = 0.0
) -> Verification:
    """Check a plan against everything the problem asks; never raises on a bad plan."""
    try:
        plans = check_shape(problem, waypoints)
    except ValueError as exc:
        return Verification(robustness=-math.inf, violations=[str(exc)])
    v: list[str] = []
    tol = 1e-6 * problem.scale
    r = problem.radius
    for i, w in enumerate(plans):
        if abs(w[0, 2]) > TIME_TOL:
            v.append(f"agent {i}: first waypoint at t={w[0, 2]:.4g}, not 0")
        if np.linalg.norm(w[0, :2] - problem.starts[i]) > tol:
            v.append(f"agent {i}: first waypoint {tuple(w[0, :2])} is not the start")
        if w[-1, 2] > problem.horizon + TIME_TOL:
            v.append(
                f"agent {i}: plan ends at {w[-1, 2]:.4g} s, after the {problem.horizon} s limit"
            )
        if problem.goals is not None and np.linalg.norm(w[-1, :2] - problem.goals[i]) > tol:
            v.append(f"agent {i}: plan ends at {tuple(np.round(w[-1, :2], 4))}, not at its goal")
        ws = problem.workspace
        out = (w[:, 0] < ws[0] - tol) | (w[:, 0] > ws[1] + tol)
        out |= (w[:, 1] < ws[2] - tol) | (w[:, 1] > ws[3] + tol)
        if np.any(out):
            v.append(f"agent {i}: waypoint {int(np.argmax(out))} lies outside the workspace")
    speeds = [
        np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1) / np.diff(w[:, 2])
        for w in plans
        if w.shape[0] > 1
    ]
    max_speed = float(max((s.max() for s in speeds), default=0.0))
    if max_speed > problem.vmax * (1 + SPEED_TOL):
        v.append(f"speed {max_speed:.4g} exceeds vmax {problem.vmax}")
    # obstacles, exactly per segment
    obs = np.array(problem.obstacles, dtype=float).reshape(-1, 4)
    need = obstacle_clearance(problem, r + clearance_margin)
    min_obs = math.inf
    for i, w in enumerate(plans):
        if obs.shape[0] == 0:
            break
        p = w[:, :2]
        a, b = (p[:-1], p[1:]) if p.shape[0] > 1 else (p, p)
        d = segment_box_distance(a, b, obs)  # (S, B)
        slack = d - need[i][None, :]
        min_obs = min(min_obs, float(d.min()))
        if np.any(slack < -tol):
            s, o = np.unravel_index(int(np.argmin(slack)), slack.shape)
            v.append(
                f"agent {i} comes {d[s, o]:.4g} from obstacle {o} {list(obs[o])} "
                f"(needs {need[i, o]:.4g}) between t={w[s, 2]:.3f} "
                f"and t={w[min(s + 1, len(w) - 1), 2]:.3f}"
            )
    # robots, exactly on the merged time grid
    min_pair = math.inf
    n = problem.n_agents
    if n > 1:
        times = np.unique(np.concatenate([w[:, 2] for w in plans]))
        pos = [interpolate(w, times) for w in plans]
        for i in range(n):
            for j in range(i + 1, n):
                rel = pos[i] - pos[j]
                d = (
                    segment_origin_distance(rel[:-1], rel[1:])
                    if len(times) > 1
                    else np.linalg.norm(rel, axis=1)
                )
                k = int(np.argmin(d))
                min_pair = min(min_pair, float(d[k]))
                if d[k] < 2 * r - tol:
                    v.append(
                        f"agents {i} and {j} come {d[k]:.4g} apart (need {2 * r:.4g}) "
                        f"near t={times[k]:.3f}"
                    )
    dense = dense_trajectories(problem, plans)
    rho = float(robustness(problem.formula, dense, dict(problem.regions)))
    if not rho > 0:
        v.append(f"the formula is not satisfied (robustness {rho:.4g})")
    return Verification(
        robustness=rho,
        violations=v,
        max_speed=max_speed,
        min_obstacle_clearance=min_obs,
        min_agent_distance=min_pair,
        samples=int(dense[0].shape[0]),
    )


def keep_mask(w: np.ndarray, tol: float) -> np.ndarray:
    """Space-time Douglas-Peucker: waypoints to keep so that the robot is never more
    than ``tol`` from where the full plan has it at the same time."""
    n = w.shape[0]
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        ts = w[i + 1 : j, 2]
        frac = ((ts - w[i, 2]) / (w[j, 2] - w[i, 2]))[:, None]
        chord = w[i, :2] + frac * (w[j, :2] - w[i, :2])
        err = np.linalg.norm(w[i + 1 : j, :2] - chord, axis=1)
        k = int(np.argmax(err))
        if err[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return keep


def retime_segments(waypoints: np.ndarray, speed: float, *, exact: bool = False) -> np.ndarray:
    """One robot's waypoints with each segment faster than ``speed`` slowed down to it
    (``exact``: every moving segment at exactly ``speed``, so faster ones too); standing
    still keeps its duration. Each robot on its own: see :func:`retimed` for one time
    warp shared by all, which keeps the robots' separations."""
    w = np.asarray(waypoints, dtype=float)
    out = w.copy()
    for k in range(1, w.shape[0]):
        dt = float(w[k, 2] - w[k - 1, 2])
        d = float(np.linalg.norm(w[k, :2] - w[k - 1, :2]))
        need = d / speed
        step = (need if d > 1e-9 else dt) if exact else max(dt, need)
        out[k, 2] = out[k - 1, 2] + step
    return out


def retimed(plans: list[np.ndarray], vmax: float) -> list[np.ndarray] | None:
    """The same paths, slowed down wherever some robot is too fast; None if none is.

    One time warp serves every robot, so where the robots are relative to each
    other at each (warped) moment, hence their separations, stays as it was; so
    do the paths, hence clearances and untimed formulas. Only the durations
    grow (a time limit or a timed window may then fail: verify says so).
    """
    times = np.unique(np.concatenate([w[:, 2] for w in plans]))
    if times.size < 2:
        return None
    pos = [interpolate(w, times) for w in plans]
    steps = np.max([np.hypot(*np.diff(q, axis=0).T) for q in pos], axis=0)
    dt = np.diff(times)
    slow = np.maximum(dt, steps / (vmax * (1.0 - 1e-3)))
    if np.all(slow <= dt):
        return None
    warped = np.concatenate([[times[0]], times[0] + np.cumsum(slow)])
    return [np.column_stack([q, warped]) for q in pos]


def compact(
    problem: PlanningProblem, plans: list[np.ndarray], limit: int
) -> tuple[list[np.ndarray], Verification] | None:
    """The plan with at most ``limit`` waypoints per robot that still verifies, or None.

    Tries growing tolerances (lossless first); every candidate is re-verified.
    """
    for tol in (1e-9, *(problem.scale * f for f in (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2))):
        short = [w[keep_mask(w, tol)] for w in plans]
        if any(len(w) > limit for w in short):
            continue
        ver = verify(problem, short)
        if ver.ok:
            return short, ver
    return None
