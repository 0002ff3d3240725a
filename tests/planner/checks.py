"""An independent check of returned plans, written apart from planners.planning.verify.

It samples the plan densely and measures everything again with plain numpy,
so a bug in the planner's own verifier cannot make a test pass.
"""

from __future__ import annotations

import numpy as np

from planners.planning import PlanningProblem
from planners.stl.robustness import robustness


def sample(plans: list[np.ndarray], n: int = 4000) -> tuple[np.ndarray, list[np.ndarray]]:
    end = max(float(w[-1, 2]) for w in plans)
    times = np.unique(np.concatenate([np.linspace(0.0, end, n), *(w[:, 2] for w in plans)]))
    pos = [
        np.column_stack([np.interp(times, w[:, 2], w[:, 0]), np.interp(times, w[:, 2], w[:, 1])])
        for w in plans
    ]
    return times, pos


def box_distance(p: np.ndarray, box) -> np.ndarray:
    x0, x1, y0, y1 = box
    dx = np.maximum.reduce([x0 - p[:, 0], p[:, 0] - x1, np.zeros(len(p))])
    dy = np.maximum.reduce([y0 - p[:, 1], p[:, 1] - y1, np.zeros(len(p))])
    return np.hypot(dx, dy)


def assert_valid(problem: PlanningProblem, plans: list[np.ndarray], tol: float = 1e-6) -> float:
    """Assert every hard requirement on a plan; return its robustness on a fine sampling."""
    assert len(plans) == problem.n_agents
    for i, w in enumerate(plans):
        assert w.ndim == 2 and w.shape[1] == 3
        assert w[0, 2] == 0.0
        assert np.allclose(w[0, :2], problem.starts[i], atol=1e-9)
        assert np.all(np.diff(w[:, 2]) > 0)
        assert w[-1, 2] <= problem.horizon + 1e-9
        speed = np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1) / np.diff(w[:, 2])
        assert np.all(speed <= problem.vmax * (1 + 1e-6)), speed.max()
        if problem.goals is not None:
            assert np.allclose(w[-1, :2], problem.goals[i], atol=1e-6)
    times, pos = sample(plans)
    r = problem.radius
    for i, p in enumerate(pos):
        for box in problem.obstacles:
            start_d = box_distance(problem.starts[i][None, :], box)[0]
            need = min(r, start_d) - tol - 1e-3 * problem.scale
            assert box_distance(p, box).min() >= need, (i, box)
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            d = np.linalg.norm(pos[i] - pos[j], axis=1).min()
            assert d >= 2 * r - 1e-3 * problem.scale, (i, j, d)
    traj = [np.column_stack([p, times]) for p in pos]
    return float(robustness(problem.formula, traj, dict(problem.regions)))


def time_inside(plan: np.ndarray, box, n: int = 20000) -> float:
    """Longest stretch of time the plan stays inside the box (sampled)."""
    t = np.linspace(0.0, plan[-1, 2], n)
    x, y = np.interp(t, plan[:, 2], plan[:, 0]), np.interp(t, plan[:, 2], plan[:, 1])
    inside = (x > box[0]) & (x < box[1]) & (y > box[2]) & (y < box[3])
    best = run = 0
    for v in inside:
        run = run + 1 if v else 0
        best = max(best, run)
    return best * (t[1] - t[0])


def first_time_inside(plan: np.ndarray, box, n: int = 20000) -> float:
    t = np.linspace(0.0, plan[-1, 2], n)
    x, y = np.interp(t, plan[:, 2], plan[:, 0]), np.interp(t, plan[:, 2], plan[:, 1])
    inside = (x > box[0]) & (x < box[1]) & (y > box[2]) & (y < box[3])
    return float(t[np.argmax(inside)]) if inside.any() else float("inf")
