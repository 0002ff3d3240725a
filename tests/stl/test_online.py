"""The online monitor equals offline robustness on every prefix, whatever the chunking."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planners.stl import OnlineMonitor, UnknownRegionError, robustness
from planners.stl.formula import Enter, F, Formula, G, NotEnter, U
from tests.stl.strategies import BOXES, formulas

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))


@st.composite
def streams(draw: st.DrawFn) -> tuple[Formula, list[np.ndarray], list[int]]:
    """A formula, trajectories for 1-2 robots (uniform or uneven times from 0) and chunk sizes."""
    n_agents = draw(st.integers(1, 2))
    dt = draw(st.sampled_from([0.5, 1.0]))
    f = draw(formulas(sorted(BOXES), n_agents, props=False, dt=dt, max_width=6, max_leaves=9))
    n = draw(st.integers(1, 30))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if draw(st.booleans()):
        t = np.arange(n) * dt
    else:
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 1.5 * dt, n - 1))])
    trajs = [np.column_stack([rng.uniform(-1.5, 2.5, n), rng.uniform(-1, 2.5, n), t])]
    trajs += [np.column_stack([rng.uniform(-1.5, 2.5, n), rng.uniform(-1, 2.5, n), t])]
    chunks = draw(st.lists(st.integers(1, 4), min_size=n, max_size=n))
    return f, trajs[:n_agents], chunks


def feed(mon: OnlineMonitor, trajs: list[np.ndarray], a: int, b: int) -> float:
    part = [tr[a:b] for tr in trajs]
    return mon.update(part if len(trajs) > 1 else part[0])


@pytest.mark.slow
@SETTINGS
@given(streams())
def test_equals_offline_robustness_after_every_update(case: tuple) -> None:
    f, trajs, chunks = case
    mon = OnlineMonitor(f, BOXES, n_agents=len(trajs))
    n, i = len(trajs[0]), 0
    for k in chunks:
        if i >= n:
            break
        got = feed(mon, trajs, i, min(n, i + k))
        i = min(n, i + k)
        ref = robustness(f, [tr[:i] for tr in trajs], BOXES)
        assert got == ref or math.isclose(got, ref, rel_tol=0, abs_tol=1e-12), (f, i, got, ref)
    assert mon.n_samples == i


def test_values_as_documented() -> None:
    box = {"A": [0.0, 1.0, 0.0, 1.0]}
    mon = OnlineMonitor("F enter(A)", box)
    assert mon.update([[-1.0, 0.5, 0.0], [-0.5, 0.5, 1.0]]) == -0.5
    assert mon.update([[0.5, 0.5, 2.0]]) == 0.5
    assert mon.update(np.empty((0, 3))) == 0.5  # nothing new: the same value
    g = OnlineMonitor(G(Enter("A"), 0, 1), box)
    assert g.update([[0.5, 0.5, 0.0]]) == 0.5
    assert g.update([[0.9, 0.5, 1.0]]) == pytest.approx(0.1)
    assert g.update([[-5.0, 0.5, 2.0]]) == pytest.approx(0.1)  # outside the window: settled


def test_two_robots_and_a_shared_subtree() -> None:
    box = {"A": [0.0, 1.0, 0.0, 1.0], "B": [2.0, 3.0, 0.0, 1.0]}
    part = F(Enter("A", 0)) & U(NotEnter("B"), Enter("A", 1))
    f = part
    for _ in range(40):  # 2**40 paths, 41 distinct nodes
        f = f & f
    t = np.arange(6) * 0.5
    r0 = np.column_stack([np.linspace(-1, 0.5, 6), np.full(6, 0.5), t])
    r1 = np.column_stack([np.linspace(4, 0.5, 6), np.full(6, 0.5), t])
    mon = OnlineMonitor(f, box, n_agents=2)
    for i in range(6):
        got = mon.update([r0[i : i + 1], r1[i : i + 1]])
        assert got == robustness(part, [r0[: i + 1], r1[: i + 1]], box)


@pytest.mark.parametrize(
    ("samples", "match"),
    [
        ([], "samples is empty"),
        (np.zeros((2, 2)), "expected \\(N, 3\\)"),
        (np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]), "strictly increasing"),
        (np.array([[np.nan, 0.0, 0.0]]), "non-finite"),
        (np.empty((0, 3)), "no samples yet"),
    ],
)
def test_bad_samples_are_named(samples: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        OnlineMonitor("F enter(A)", BOXES).update(samples)


def test_times_must_continue_and_robot_counts_match() -> None:
    mon = OnlineMonitor("F enter(A)", BOXES)
    mon.update([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="continue strictly after"):
        mon.update([[0.0, 0.0, 1.0]])
    assert mon.update([[0.5, 0.5, 2.0]]) == 0.5  # a rejected update changes nothing
    two = OnlineMonitor("F enter(A)", BOXES, n_agents=2)
    with pytest.raises(ValueError, match="follows 2 robots"):
        two.update(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="share one time grid"):
        two.update([np.zeros((1, 3)), np.array([[0.0, 0.0, 0.5]])])
    with pytest.raises(ValueError, match="equally many"):
        two.update([np.zeros((1, 3)), np.zeros((0, 3))])


def test_bad_monitor_arguments() -> None:
    with pytest.raises(UnknownRegionError, match="unknown region 'Z'"):
        OnlineMonitor("F enter(Z)", BOXES)
    with pytest.raises(ValueError, match="names agent 1"):
        OnlineMonitor(F(Enter("A", 1)), BOXES)
    with pytest.raises(ValueError, match="at least 1"):
        OnlineMonitor("F enter(A)", BOXES, n_agents=0)
    with pytest.raises(TypeError, match="n_agents must be an integer"):
        OnlineMonitor("F enter(A)", BOXES, n_agents=1.5)  # type: ignore[arg-type]
