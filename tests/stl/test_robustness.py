"""Exact robustness: every operator on hand-computed values, multi-agent meaning, errors.

Two strip regions make the arithmetic readable: while -90 < x, y < 5,
``enter(P) = x`` and ``enter(Q) = y`` (the other half-planes are far away).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Equiv,
    F,
    Formula,
    G,
    Implies,
    Not,
    NotEnter,
    Or,
    Prop,
    U,
)
from planners.stl.parser import parse
from planners.stl.robustness import (
    UnknownRegionError,
    robustness,
    robustness_signal,
)

STRIPS = {"P": [0.0, 10.0, -100.0, 100.0], "Q": [-100.0, 100.0, 0.0, 10.0]}
INF = math.inf


def traj(xs: list[float], ys: list[float] | None = None, dt: float = 1.0) -> np.ndarray:
    ys = [0.0] * len(xs) if ys is None else ys
    return np.column_stack([xs, ys, np.arange(len(xs)) * dt])


def sig(f: Formula, trajectories: object, regions: dict = STRIPS) -> list[float]:
    return robustness_signal(f, trajectories, regions).tolist()


# --- predicates ---------------------------------------------------------------


def test_enter_is_the_min_of_the_four_half_planes() -> None:
    box = {"A": [0.0, 2.0, 0.0, 1.0]}
    t = np.array([[1.0, 0.5, 0.0], [3.0, 0.5, 1.0], [1.5, 0.9, 2.0], [-1.0, -1.0, 3.0]])
    # (1, .5): 1, 1, .5, .5   (3, .5): 3, -1, .5, .5   (1.5, .9): 1.5, .5, .9, .1
    # (-1, -1): -1, 3, -1, 2
    assert sig(Enter("A"), t, box) == pytest.approx([0.5, -1.0, 0.1, -1.0])
    assert sig(NotEnter("A"), t, box) == pytest.approx([-0.5, 1.0, -0.1, 1.0])
    assert sig(Enter("A", 0), t, box) == sig(Enter("A"), t, box)


def test_boundary_scores_zero() -> None:
    box = {"A": [0.0, 2.0, 0.0, 1.0]}
    assert robustness(Enter("A"), traj([2.0], [0.3]), box) == 0.0


# --- boolean connectives --------------------------------------------------------


def test_boolean_connectives() -> None:
    t = traj([1.0, -2.0, 3.0], [-1.0, 0.5, 2.0])
    p, q = Enter("P"), Enter("Q")
    assert sig(Not(p), t) == [-1.0, 2.0, -3.0]
    assert sig(And(p, q), t) == [-1.0, -2.0, 2.0]
    assert sig(Or(p, q), t) == [1.0, 0.5, 3.0]
    assert sig(Implies(p, q), t) == [-1.0, 2.0, 2.0]  # max(-p, q)
    assert sig(Equiv(p, q), t) == [-1.0, -0.5, 2.0]  # min(max(-p,q), max(p,-q))
    assert sig(p & q & Not(q) | p, t) == sig(Or(And(And(p, q), Not(q)), p), t)
    assert sig(And(And(p, q), Not(p)), t) == sig(And(p, And(q, Not(p))), t)


# --- temporal operators ----------------------------------------------------------

X = [1.0, -2.0, 3.0, 0.0, -1.0]  # at t = 0, 1, 2, 3, 4


def test_finally_and_globally_bounded() -> None:
    p = Enter("P")
    assert sig(F(p, 1, 2), traj(X)) == [3.0, 3.0, 0.0, -1.0, -INF]
    assert sig(G(p, 1, 2), traj(X)) == [-2.0, 0.0, -1.0, -1.0, INF]
    assert sig(G(p, 0, 0), traj(X)) == X
    assert sig(F(p, 0.4, 0.6), traj(X)) == [-INF] * 5  # no sample in any window


def test_finally_and_globally_unbounded() -> None:
    p = Enter("P")
    assert sig(F(p), traj(X)) == [3.0, 3.0, 3.0, 0.0, -1.0]
    assert sig(G(p), traj(X)) == [-2.0, -2.0, -1.0, -1.0, -1.0]
    assert sig(F(p, 2, None), traj(X)) == [3.0, 0.0, -1.0, -INF, -INF]
    assert sig(G(p, 2, None), traj(X)) == [-1.0, -1.0, -1.0, INF, INF]
    assert sig(F(p, 0, 100), traj(X)) == sig(F(p), traj(X))


def test_window_bounds_use_a_tolerance() -> None:
    # 0.1 * 3 = 0.30000000000000004: the sample at "0.3" is still inside [0.3, 0.3]
    t = np.column_stack([[0.0, -1.0, -2.0, 4.0], np.zeros(4), np.arange(4) * 0.1])
    assert robustness(F(Enter("P"), 0.3, 0.3), t, STRIPS) == 4.0
    assert robustness(G(Enter("P"), 0, 0.2), t, STRIPS) == -2.0


def test_uneven_time_grid() -> None:
    t = np.column_stack([[1.0, 2.0, 5.0, 4.0], np.zeros(4), [0.0, 0.1, 1.5, 1.6]])
    assert sig(F(Enter("P"), 0, 1), t) == [2.0, 2.0, 5.0, 4.0]  # t=0.1 sees only itself
    assert sig(G(Enter("P"), 1, 2), t) == [4.0, 4.0, INF, INF]


UX, UY = [1.0, 1.0, -1.0, 2.0], [-1.0, -1.0, 1.0, -2.0]


def test_until_excludes_the_sample_where_psi_is_taken() -> None:
    # psi first holds at t=2, where phi fails: phi is only needed on [0, 2).
    until = U(Enter("P"), Enter("Q"))
    assert sig(until, traj(UX, UY)) == [1.0, 1.0, 1.0, -2.0]


def test_until_bounded_windows() -> None:
    t = traj(UX, UY)
    p, q = Enter("P"), Enter("Q")
    assert sig(U(p, q, 1, 2), t) == [1.0, 1.0, -2.0, -INF]
    assert sig(U(p, q, 2, None), t) == [1.0, -2.0, -INF, -INF]
    assert sig(U(p, q, 0, 0), t) == UY
    assert sig(U(p, q, 3, 3), t) == [-2.0, -INF, -INF, -INF]  # min(psi3, phi0..2)


def test_until_with_a_failing_phi_blocks_later_psi() -> None:
    t = traj([1.0, -3.0, 1.0, 1.0], [-1.0, -1.0, -1.0, 4.0])
    assert sig(U(Enter("P"), Enter("Q")), t) == [-1.0, -1.0, 1.0, 4.0]


# --- multi-agent ---------------------------------------------------------------

TWO = [traj([1.0, -1.0]), traj([-2.0, 3.0])]


def test_bare_predicates_quantify_over_agents() -> None:
    assert sig(Enter("P"), TWO) == [1.0, 3.0]  # some agent is in P
    assert sig(NotEnter("P"), TWO) == [-1.0, -3.0]  # no agent is in P
    assert sig(Enter("P", 1), TWO) == [-2.0, 3.0]
    assert sig(NotEnter("P", 0), TWO) == [-1.0, 1.0]


def test_each_agent_binds_bare_predicates() -> None:
    p = Enter("P")
    assert sig(EachAgent(p), TWO) == [-2.0, -1.0]
    assert sig(EachAgent(F(p)), TWO) == [1.0, -1.0]  # each agent visits P at some time
    assert sig(F(EachAgent(p)), TWO) == [-1.0, -1.0]  # all at the same time
    assert sig(EachAgent(And(p, Enter("P", 1))), TWO) == [-2.0, -1.0]  # index kept
    assert sig(EachAgent(Enter("P", 1)), TWO) == [-2.0, 3.0]
    assert sig(EachAgent(NotEnter("P")), TWO) == sig(NotEnter("P"), TWO)
    assert sig(EachAgent(EachAgent(p)), TWO) == sig(EachAgent(p), TWO)
    assert sig(EachAgent(p), TWO[:1]) == sig(p, TWO[:1])


def test_trajectory_forms() -> None:
    rows = [[1.0, 0.0, 0.0], [2.0, 0.0, 1.0]]
    expected = [2.0, 2.0]
    f = F(Enter("P"))
    assert sig(f, rows) == expected
    assert sig(f, np.array(rows)) == expected
    assert sig(f, [np.array(rows)]) == expected
    assert sig(f, np.stack([np.array(rows)] * 2)) == expected
    assert sig(f, (rows, rows)) == expected


# --- evaluation time ---------------------------------------------------------------


def test_evaluation_time_must_be_a_sample() -> None:
    t = traj(X, dt=0.5)
    assert robustness(Enter("P"), t, STRIPS, t=1.0) == 3.0
    assert robustness(Enter("P"), t, STRIPS, t=1.0 + 5e-10) == 3.0
    assert robustness(F(Enter("P"), 0.5, 1), t, STRIPS, t=0.5) == 3.0
    with pytest.raises(ValueError, match=r"t=0\.75 is not a sample time.*0\.0 to 2\.0"):
        robustness(Enter("P"), t, STRIPS, t=0.75)
    with pytest.raises(ValueError, match="not a sample time"):
        robustness(Enter("P"), t, STRIPS, t=3.0)


# --- errors -------------------------------------------------------------------------


def test_unknown_region_names_it_and_the_known_ones() -> None:
    with pytest.raises(UnknownRegionError, match=r"unknown region 'Kitchen'; known: P, Q"):
        robustness(F(Enter("Kitchen")), traj(X), STRIPS)
    with pytest.raises(KeyError):
        robustness(Enter("Kitchen"), traj(X), STRIPS)
    with pytest.raises(ValueError):
        robustness(Enter("Kitchen"), traj(X), STRIPS)


@pytest.mark.parametrize(
    ("box", "match"),
    [
        ([0.0, 1.0, 0.0], "4 finite numbers"),
        ([0.0, 1.0, 0.0, math.nan], "4 finite numbers"),
        ([2.0, 1.0, 0.0, 1.0], "x_min > x_max"),
        ("abcd", "4 finite numbers"),
    ],
)
def test_bad_region_boxes(box: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        robustness(Enter("R"), traj(X), {"R": box})


@pytest.mark.parametrize(
    ("trajectories", "match"),
    [
        (np.zeros((3, 2)), r"shape \(3, 2\)"),
        (np.zeros((0, 3)), "no samples"),
        ([], "no trajectory"),
        (np.array([[0.0, 0.0, 0.0], [math.nan, 0.0, 1.0]]), "non-finite value in row 1"),
        (np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), "strictly increasing: row 1"),
        ([traj([1.0, 2.0]), traj([1.0, 2.0, 3.0])], "agent 1 has 3 samples"),
        ([traj([1.0, 2.0]), traj([1.0, 2.0], dt=2.0)], "agent 1 has t=2.0"),
        ([traj([1.0]), [["a", "b", "c"]]], "agent 1 is not a numeric"),
    ],
)
def test_bad_trajectories(trajectories: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        robustness(Enter("P"), trajectories, STRIPS)


def test_other_errors() -> None:
    with pytest.raises(ValueError, match=r"agent 2 but only 2 trajectory\(ies\)"):
        robustness(Enter("P", 2), TWO, STRIPS)
    with pytest.raises(ValueError, match=r"prop_1.*substitute"):
        robustness(F(Prop("prop_1")), traj(X), STRIPS)
    with pytest.raises(TypeError, match="Formula"):
        robustness(42, traj(X), STRIPS)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="regions must map"):
        robustness(Enter("P"), traj(X), [("P", [0, 1, 0, 1])])  # type: ignore[arg-type]


# --- scale -------------------------------------------------------------------------


def test_deep_and_long_formulas() -> None:
    t = traj(X)
    f: Formula = Enter("P")
    for i in range(1000):  # far deeper than Python's default recursion limit allows
        f = Not(f) if i % 2 else G(f, 0, 1)
    # G[0,1] then not, 500 times: not G not = F, so pairs of pairs give F[0,1] G[0,1]
    g: Formula = Enter("P")
    for _ in range(250):
        g = F(G(g, 0, 1), 0, 1)
    assert sig(f, t) == sig(g, t)
    chain: Formula = Enter("P")
    for _ in range(2000):
        chain = And(chain, Enter("Q"))
    assert sig(chain, traj(X, [0.5] * 5)) == [min(x, 0.5) for x in X]


def test_long_signal_is_vectorised() -> None:
    n = 20_000
    xs = np.sin(np.linspace(0, 40, n))
    t = traj(xs.tolist(), dt=0.01)
    out = robustness_signal(
        G(U(Enter("P"), Enter("Q"), 0, None) | F(Enter("P"), 0, 0.05)), t, STRIPS
    )
    assert out.shape == (n,)


def test_text_in_either_form_is_accepted() -> None:
    f = parse("F[1,2] enter(P)")
    assert robustness("F[1,2] enter(P)", traj(X), STRIPS) == robustness(f, traj(X), STRIPS) == 3.0
    assert robustness(["finally [1,2]", "enter(P)"], traj(X), STRIPS) == 3.0


def test_the_documentation_example_runs() -> None:
    doc = Path(__file__).resolve().parents[2] / "docs" / "robustness.md"
    code = re.search(r"```python\n(.*?)```", doc.read_text(), re.S)
    assert code is not None
    ns: dict = {}
    exec(compile(code.group(1), str(doc), "exec"), ns)
    assert ns["robustness"](ns["spec"], ns["traj"], ns["regions"]) == 0.5
    assert ns["state_sequence"](ns["traj"], ns["regions"])[1] == ["in(Kitchen)", 1.0]
