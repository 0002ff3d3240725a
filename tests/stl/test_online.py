"""The online monitor equals offline robustness on every prefix, whatever the chunking."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planners.stl import OnlineMonitor, UnknownRegionError, robustness
from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Equiv,
    F,
    Finally,
    Formula,
    G,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    U,
    Until,
)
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


def closed_formulas(n_agents: int, dt: float) -> st.SearchStrategy[Formula]:
    """Formulas of the closed forms: unbounded operators nested to any depth, windows at the
    top over predicates, and windows of predicates inside a top-level G (or F)."""
    agent = st.none() | st.integers(0, n_agents - 1)
    name = st.sampled_from(sorted(BOXES))
    atoms = st.builds(Enter, name, agent) | st.builds(NotEnter, name, agent)
    static = st.recursive(
        atoms,
        lambda k: st.builds(Not, k) | st.builds(And, k, k) | st.builds(Or, k, k),
        max_leaves=3,
    )

    def extend(kids: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        return st.one_of(
            st.builds(Not, kids),
            st.builds(And, kids, kids),
            st.builds(Or, kids, kids),
            st.builds(Implies, kids, kids),
            st.builds(Equiv, kids, kids),
            st.builds(EachAgent, kids),
            st.builds(Finally, kids),
            st.builds(Globally, kids),
            st.builds(Until, kids, kids),
        )

    nested = st.recursive(static, extend, max_leaves=7)
    window = st.builds(lambda w: Interval(0.0, w * dt), st.integers(0, 6))
    any_window = st.builds(
        lambda a, w: Interval(a * dt, (a + w) * dt), st.integers(0, 3), st.integers(0, 6)
    )
    # the Rover form and its mirror image, with a second window and a Boolean around
    in_g = st.builds(
        lambda p, q, r, w: Globally(Implies(p, Or(Finally(q, w), Not(Globally(r, w))))),
        static,
        static,
        static,
        window,
    )
    in_f = st.builds(
        lambda p, q, r, w: Finally(And(p, And(Globally(q, w), Not(Finally(r, w))))),
        static,
        static,
        static,
        window,
    )
    top = st.one_of(
        st.builds(Finally, static, any_window),
        st.builds(Globally, static, any_window),
        st.builds(Until, static, static, any_window),
    )
    part = st.one_of(nested, in_g, in_f, top, st.builds(EachAgent, in_g))
    return st.one_of(part, st.builds(And, part, part), st.builds(Or, part, st.builds(Not, part)))


@st.composite
def closed_streams(draw: st.DrawFn) -> tuple[Formula, list[np.ndarray], list[int]]:
    n_agents = draw(st.integers(1, 2))
    dt = draw(st.sampled_from([0.5, 1.0]))
    f = draw(closed_formulas(n_agents, dt))
    n = draw(st.integers(1, 30))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if draw(st.booleans()):
        t = np.arange(n) * dt
    else:
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 1.5 * dt, n - 1))])
    trajs = [
        np.column_stack([rng.uniform(-1.5, 2.5, n), rng.uniform(-1, 2.5, n), t])
        for _ in range(n_agents)
    ]
    chunks = draw(st.lists(st.integers(1, 4), min_size=n, max_size=n))
    return f, trajs, chunks


@SETTINGS
@given(closed_streams())
def test_closed_forms_equal_offline_after_every_update(case: tuple) -> None:
    f, trajs, chunks = case
    mon = OnlineMonitor(f, BOXES, n_agents=len(trajs))
    assert mon.closed_form, f
    n, i = len(trajs[0]), 0
    for k in chunks:
        if i >= n:
            break
        got = feed(mon, trajs, i, min(n, i + k))
        i = min(n, i + k)
        ref = robustness(f, [tr[:i] for tr in trajs], BOXES)
        assert got == ref or math.isclose(got, ref, rel_tol=0, abs_tol=1e-12), (f, i, got, ref)


def test_closed_update_of_a_nested_finally() -> None:
    """F (A & F B): rho' = max(rho, min(max A so far, b_new), min(a_new, b_new))."""
    box = {"A": [0.0, 1.0, 0.0, 1.0], "B": [2.0, 3.0, 0.0, 1.0]}
    mon = OnlineMonitor("F (enter(A) & F enter(B))", box)
    assert mon.closed_form
    rng = np.random.default_rng(3)
    xy = rng.uniform(-1, 4, (60, 2))
    margin = {
        r: np.minimum(
            np.minimum(xy[:, 0] - b[0], b[1] - xy[:, 0]),
            np.minimum(xy[:, 1] - b[2], b[3] - xy[:, 1]),
        )
        for r, b in box.items()
    }
    rho, a_best = -math.inf, -math.inf
    for k in range(60):
        a, b = margin["A"][k], margin["B"][k]
        a_best = max(a_best, a)
        rho = max(rho, min(a_best, b), min(a, b))
        assert mon.update([[xy[k, 0], xy[k, 1], float(k)]]) == rho


def test_every_scenario_task_in_closed_form_equals_offline() -> None:
    """Every distinct reference formula of the dataset, on a random walk, at every update."""
    import autotamp_envs
    from autotamp_envs import dataset
    from planners.stl import parse

    open_form = []
    # the fixed scenarios' dataset (procedural levels: tests/envs/test_procgen.py samples theirs)
    for name in autotamp_envs.scenario_names("fixed"):
        sc = autotamp_envs.get_scenario(name)
        seen: dict[str, object] = {}
        for c in dataset.load(name):
            seen.setdefault(c.reference_stl, c)
        for text, c in seen.items():
            boxes = sc.instances[c.instance].region_boxes()
            f = parse(text, boxes, n_agents=sc.n_agents)
            mon = OnlineMonitor(f, boxes, n_agents=sc.n_agents)
            if not mon.closed_form:
                open_form.append((name, text))
            rng = np.random.default_rng(len(text))
            n, (x0, x1, y0, y1) = 240, sc.workspace
            t = np.arange(n) * 0.05
            trajs = [
                np.column_stack(
                    [
                        x0 + np.cumsum(rng.normal(0, 0.2, n)) % (x1 - x0),
                        y0 + np.cumsum(rng.normal(0, 0.2, n)) % (y1 - y0),
                        t,
                    ]
                )
                for _ in range(sc.n_agents)
            ]
            for i in range(0, n, 8):
                got = feed(mon, trajs, i, i + 8)
                ref = robustness(f, [tr[: i + 8] for tr in trajs], boxes)
                assert got == ref or math.isclose(got, ref, abs_tol=1e-12), (name, text, i)
    # windows nested below another operator (two HouseWorld tasks) take the general monitor
    assert {n for n, _ in open_form} <= {"HouseWorld1", "HouseWorld2"}
    assert all("G[0," in text for _, text in open_form) and len(open_form) == 4


def test_parts_monitor_equals_one_monitor_per_part() -> None:
    """Parts in closed form share predicates; a part outside them takes the general monitor."""
    from planners.stl import PartsMonitor, conjuncts, parse

    text = (
        "F (enter(A) & F enter(B)) & G (enter(C) -> F[0,1] enter(A)) "
        "& F (enter(B) & F (G[0,1] enter(A) & F enter(C)))"
    )
    f = parse(text, BOXES)
    parts = conjuncts(f)
    mon = PartsMonitor(parts, BOXES)
    singles = [OnlineMonitor(p, BOXES) for p in parts]
    assert [s.closed_form for s in singles] == [True, True, False]
    rng = np.random.default_rng(5)
    tr = np.column_stack(
        [rng.uniform(-1.5, 2.5, 40), rng.uniform(-1, 2.5, 40), np.arange(40) * 0.25]
    )
    for i in range(0, 40, 3):
        got = mon.update(tr[i : i + 3])
        assert got == [s.update(tr[i : i + 3]) for s in singles]
    with pytest.raises(ValueError, match="continue strictly after"):
        mon.update(tr[:1])
    with pytest.raises(ValueError, match="formulas is empty"):
        PartsMonitor([], BOXES)
