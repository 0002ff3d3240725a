"""Exact robustness agrees with rtamt and with a naive per-sample monitor.

rtamt 0.4.10 (``StlDiscreteTimeSpecification``) is the reference on uniform
grids; each box predicate is written for it as four half-planes over the
variables ``x<i>``, ``y<i>``. The naive monitor below is a direct transcription
of the definitions (one sample at a time, plain Python), which also covers
non-uniform grids and the smooth semantics.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planners.stl.formula import (
    INF,
    And,
    EachAgent,
    Enter,
    Equiv,
    Finally,
    Formula,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    Until,
)
from planners.stl.robustness import (
    robustness,
    robustness_signal,
    smooth_robustness_signal,
)
from tests.stl.strategies import BOXES
from tests.stl.strategies import formulas as shared_formulas

try:  # the reference monitor: a dev dependency, installed below Python 3.12 (its wheels)
    import rtamt
except ImportError:  # pragma: no cover - Python 3.12+
    rtamt = None
needs_rtamt = pytest.mark.skipif(rtamt is None, reason="rtamt is not installed (Python 3.12+)")

REGIONS = BOXES
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def formulas(n_agents: int, dt: float) -> st.SearchStrategy[Formula]:
    """Random formulas over REGIONS with interval bounds on the sample grid."""
    return shared_formulas(sorted(REGIONS), n_agents, props=False, dt=dt, max_width=4, max_leaves=7)


@st.composite
def cases(
    draw: st.DrawFn, uniform: bool = True, min_samples: int = 1
) -> tuple[Formula, list[np.ndarray], float]:
    n_agents = draw(st.integers(1, 2))
    dt = draw(st.sampled_from([0.5, 1.0]))
    n = draw(st.integers(min_samples, 10))
    if uniform:
        times = np.arange(n) * dt
    else:
        gaps = draw(st.lists(st.sampled_from([0.25, 0.5, 0.75, 1.0]), min_size=n, max_size=n))
        times = np.cumsum(gaps) - gaps[0]
    coord = st.floats(-1.5, 2.5, allow_nan=False, allow_infinity=False)
    trajs = []
    for _ in range(n_agents):
        xy = draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n))
        trajs.append(np.column_stack([np.array(xy), times]))
    return draw(formulas(n_agents, dt)), trajs, dt


# --- rtamt ------------------------------------------------------------------


def _num(v: float) -> str:
    return repr(float(v))


def to_rtamt(f: Formula, n_agents: int, horizon: float, bound: int | None = None) -> str:
    """rtamt text with the same meaning (box = 4 half-planes, agents spelled out)."""

    def box(region: str, i: int) -> str:
        x0, x1, y0, y1 = REGIONS[region]
        return (
            f"((x{i} >= {_num(x0)}) and (x{i} <= {_num(x1)}) and "
            f"(y{i} >= {_num(y0)}) and (y{i} <= {_num(y1)}))"
        )

    def iv(interval: Interval) -> str:
        if interval.is_default:
            return ""
        end = horizon if interval.end == INF else interval.end
        return f"[{_num(interval.start)}:{_num(end)}]"

    def go(g: Formula, b: int | None) -> str:
        if isinstance(g, (Enter, NotEnter)):
            who = g.agent if g.agent is not None else b
            inside = " or ".join(
                box(g.region, i) for i in (range(n_agents) if who is None else [who])
            )
            return f"({inside})" if isinstance(g, Enter) else f"(not({inside}))"
        if isinstance(g, Not):
            return f"(not {go(g.arg, b)})"
        if isinstance(g, And):
            return f"({go(g.left, b)} and {go(g.right, b)})"
        if isinstance(g, Or):
            return f"({go(g.left, b)} or {go(g.right, b)})"
        if isinstance(g, Implies):
            return f"({go(g.left, b)} implies {go(g.right, b)})"
        if isinstance(g, Equiv):  # rtamt's iff is -|a-b|, not min(a->b, b->a)
            left, right = go(g.left, b), go(g.right, b)
            return f"(({left} implies {right}) and ({right} implies {left}))"
        if isinstance(g, EachAgent):
            return "(" + " and ".join(go(g.arg, i) for i in range(n_agents)) + ")"
        if isinstance(g, Finally):
            return f"(eventually{iv(g.interval)}{go(g.arg, b)})"
        if isinstance(g, Globally):
            return f"(always{iv(g.interval)}{go(g.arg, b)})"
        if isinstance(g, Until):
            return f"({go(g.left, b)} until{iv(g.interval)} {go(g.right, b)})"
        raise TypeError(g)

    return go(f, bound)


def rtamt_signal(f: Formula, trajs: list[np.ndarray], dt: float) -> np.ndarray:
    spec = rtamt.StlDiscreteTimeSpecification()
    data: dict[str, list[float]] = {"time": trajs[0][:, 2].tolist()}
    for i, tr in enumerate(trajs):
        spec.declare_var(f"x{i}", "float")
        spec.declare_var(f"y{i}", "float")
        data[f"x{i}"] = tr[:, 0].tolist()
        data[f"y{i}"] = tr[:, 1].tolist()
    spec.set_sampling_period(dt, "s", 0.1)
    horizon = float(trajs[0][-1, 2]) + dt
    spec.spec = to_rtamt(f, len(trajs), horizon)
    spec.parse()
    out = spec.evaluate(data)
    assert [round(t / dt) for t, _ in out] == list(range(len(out)))
    return np.array([rho for _, rho in out], dtype=float)


def assert_same(ours: np.ndarray, ref: np.ndarray, tol: float = 1e-9) -> None:
    assert ours.shape == ref.shape
    inf = np.isinf(ref)
    assert np.array_equal(np.isinf(ours), inf), (ours, ref)
    assert np.array_equal(ours[inf], ref[inf]), (ours, ref)
    assert np.allclose(ours[~inf], ref[~inf], rtol=0, atol=tol), (ours, ref)


@needs_rtamt
@SETTINGS
@given(cases(min_samples=2))  # rtamt 0.4.10 fails on one-sample traces
def test_exact_agrees_with_rtamt_at_every_sample(case: tuple) -> None:
    f, trajs, dt = case
    ref = rtamt_signal(f, trajs, dt)
    assert_same(robustness_signal(f, trajs, REGIONS), ref)
    r0 = robustness(f, trajs, REGIONS, t=0.0)
    assert r0 == ref[0] or abs(r0 - ref[0]) <= 1e-9


@needs_rtamt
def test_rtamt_translation_on_a_known_case() -> None:
    """The oracle itself: x climbs through A = [0,1]^2 at y = 0.5."""
    xs = np.array([-0.5, 0.25, 0.5, 1.5])
    traj = np.column_stack([xs, np.full(4, 0.5), np.arange(4.0)])
    ref = rtamt_signal(Finally(Enter("A"), Interval(1, 2)), [traj], 1.0)
    assert np.allclose(ref, [0.5, 0.5, -0.5, -np.inf])


# --- the naive monitor ----------------------------------------------------------


def naive_signal(f: Formula, trajs: list[np.ndarray], sharpness: float | None = None) -> np.ndarray:
    """Per-sample transcription of the definitions (exact, or log-sum-exp)."""
    times = trajs[0][:, 2]
    n, n_agents = len(times), len(trajs)

    def mx(vals: list[float]) -> float:
        if not vals:
            return -math.inf
        m = max(vals)
        if sharpness is None or math.isinf(m):
            return m
        return m + math.log(sum(math.exp(sharpness * (v - m)) for v in vals)) / sharpness

    def mn(vals: list[float]) -> float:
        return -mx([-v for v in vals])

    def flat(g: Formula, cls: type) -> list[Formula]:
        return flat(g.left, cls) + flat(g.right, cls) if type(g) is cls else [g]

    def window(k: int, iv: Interval) -> list[int]:
        return [
            j
            for j in range(k, n)
            if times[k] + iv.start - 1e-9 <= times[j] <= times[k] + iv.end + 1e-9
        ]

    @cache
    def val(g: Formula, k: int, b: int | None) -> float:
        if isinstance(g, (Enter, NotEnter)):
            who = g.agent if g.agent is not None else b
            margins = []
            for i in range(n_agents) if who is None else [who]:
                x, y = trajs[i][k, 0], trajs[i][k, 1]
                x0, x1, y0, y1 = REGIONS[g.region]
                margins.append(mn([x - x0, x1 - x, y - y0, y1 - y]))
            return mx(margins) if isinstance(g, Enter) else -mx(margins)
        if isinstance(g, Not):
            return -val(g.arg, k, b)
        if isinstance(g, And):
            return mn([val(c, k, b) for c in flat(g, And)])
        if isinstance(g, Or):
            return mx([val(c, k, b) for c in flat(g, Or)])
        if isinstance(g, Implies):
            return mx([-val(g.left, k, b), val(g.right, k, b)])
        if isinstance(g, Equiv):
            p, q = val(g.left, k, b), val(g.right, k, b)
            return mn([mx([-p, q]), mx([p, -q])])
        if isinstance(g, EachAgent):
            return mn([val(g.arg, k, i) for i in range(n_agents)])
        if isinstance(g, Finally):
            return mx([val(g.arg, j, b) for j in window(k, g.interval)])
        if isinstance(g, Globally):
            return mn([val(g.arg, j, b) for j in window(k, g.interval)])
        if isinstance(g, Until):
            return mx(
                [
                    mn([val(g.right, j, b)] + [val(g.left, i, b) for i in range(k, j)])
                    for j in window(k, g.interval)
                ]
            )
        raise TypeError(g)

    return np.array([val(f, k, None) for k in range(n)])


@SETTINGS
@given(cases(uniform=False))
def test_exact_agrees_with_naive_monitor_on_uneven_grids(case: tuple) -> None:
    f, trajs, _ = case
    assert_same(robustness_signal(f, trajs, REGIONS), naive_signal(f, trajs))


@SETTINGS
@given(cases(uniform=False), st.sampled_from([0.5, 3.0, 40.0]))
def test_smooth_agrees_with_naive_monitor(case: tuple, sharpness: float) -> None:
    f, trajs, _ = case
    ours = smooth_robustness_signal(f, trajs, REGIONS, sharpness=sharpness)
    ref = naive_signal(f, trajs, sharpness)
    scale = max(1.0, float(np.max(np.abs(ref[np.isfinite(ref)]), initial=0.0)))
    assert_same(ours, ref, tol=1e-9 * scale)
