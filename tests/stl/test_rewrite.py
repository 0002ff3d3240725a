"""Formula rewrites (``planners.stl.rewrite``): transforms and the equivalent normal form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.stl import (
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
    normal_form,
    parse,
    rebuild,
    robustness,
    transform,
    without_agents,
)
from tests.stl.strategies import BOXES, formulas

HORIZON = 10.0


def _trajectories(seed: int, agents: int = 2) -> list[np.ndarray]:
    """Random walks over the test boxes, 10 s long (the horizon), 0.25 s steps."""
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, HORIZON + 1e-9, 0.25)
    out = []
    for _ in range(agents):
        xy = np.cumsum(rng.normal(0.0, 0.3, size=(len(times), 2)), axis=0) + rng.uniform(
            -0.5, 1.5, size=2
        )
        out.append(np.column_stack([xy, times]))
    return out


def _nf(text: str) -> Formula:
    """The normal form of a formula in the shape it is written (conjuncts kept apart)."""
    return normal_form(parse(text), HORIZON)


def _negations_only_on_atoms(f: Formula) -> bool:
    """No negation above anything but an atom or a node without a negated dual in the
    language (until, equivalence, each_agent)."""
    for node in f.walk():
        if isinstance(node, Not) and not isinstance(
            node.arg, (Enter, NotEnter, Until, Equiv, EachAgent)
        ):
            return False
    return True


@settings(max_examples=150, deadline=None)
@given(formulas(tuple(BOXES), agents=2, props=False, max_leaves=8), st.integers(0, 10_000))
def test_normal_form_keeps_the_exact_robustness(f: Formula, seed: int) -> None:
    plan = _trajectories(seed)
    g = normal_form(f, HORIZON)
    assert robustness(g, plan, BOXES) == pytest.approx(robustness(f, plan, BOXES), abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(formulas(tuple(BOXES), agents=2, props=False, max_leaves=8))
def test_normal_form_pushes_negations_to_the_atoms(f: Formula) -> None:
    g = normal_form(f, HORIZON)
    assert _negations_only_on_atoms(g), str(g)
    assert normal_form(g, HORIZON) == g  # a fixed point


def test_normal_form_examples() -> None:
    assert normal_form(parse("!G !enter(A)"), HORIZON) == _nf("F enter(A)")
    assert normal_form(parse("!(enter(A) | enter(B))"), HORIZON) == _nf("!enter(A) & !enter(B)")
    assert normal_form(parse("!(enter(A) -> enter(B))"), HORIZON) == _nf("enter(A) & !enter(B)")
    # a top-level window covering the horizon is the unbounded F; a shorter one stays
    assert normal_form(parse("F[0,10] enter(A)"), HORIZON) == _nf("F enter(A)")
    assert normal_form(parse("F[0,5] enter(A)"), HORIZON) == _nf("F[0,5] enter(A)")
    # De Morgan, double negations, not_enter, equivalences
    assert normal_form(parse("G !(enter(A) | enter(B)) & G not_enter(C)"), HORIZON) == _nf(
        "G !enter(A) & G !enter(B) & G !enter(C)"
    )
    assert _nf("F enter(A) & G !enter(B)") == _nf("G !enter(B) & F enter(A)")  # one order
    assert normal_form(parse("!!!enter(A)"), HORIZON) == _nf("!enter(A)")
    assert normal_form(parse("!(enter(A) <-> F enter(B))"), HORIZON) == _nf(
        "enter(A) & G !enter(B) | !enter(A) & F enter(B)"
    )
    # conjunctions under G and each_agent split into conjuncts; repeated ones kept once
    assert normal_form(
        parse("each_agent(G (enter(A) & F enter(B))) & F enter(C) & F enter(C)"), HORIZON
    ) == _nf("each_agent(G enter(A)) & each_agent(G F enter(B)) & F enter(C)")


@pytest.mark.parametrize(
    ("text", "response"),
    [
        ("!enter(A) | F[0,5] enter(B)", "enter(A) -> F[0,5] enter(B)"),
        ("F[0,5] enter(B) | !enter(A)", "enter(A) -> F[0,5] enter(B)"),
        ("!(enter(A) & !F[0,5] enter(B))", "enter(A) -> F[0,5] enter(B)"),
        (
            "G (!(enter(A) | enter(C)) | F[0,5] enter(B))",
            "G (enter(A) | enter(C) -> F[0,5] enter(B))",
        ),
        (
            "G (enter(A) | enter(C) | F[0,9] enter(A))",
            "G (!enter(A) & !enter(C) -> F[0,9] enter(A))",
        ),
        ("G (!(A_or_C) -> F[0,9] enter(A))", "G (!enter(A) & !enter(C) -> F[0,9] enter(A))"),
    ],
)
def test_disjunctions_of_now_and_later_read_as_responses(text: str, response: str) -> None:
    text = text.replace("A_or_C", "enter(A) | enter(C)")
    assert normal_form(parse(text), HORIZON) == normal_form(parse(response), HORIZON)
    assert isinstance(_inner(normal_form(parse(text), HORIZON)), Implies)


def _inner(f: Formula) -> Formula:
    return f.arg if isinstance(f, Globally) else f


def test_transform_sees_rewritten_children_and_rebuild_keeps_intervals() -> None:
    f = parse("G[1,4] (enter(A) -> F[0,2] enter(B)) & (enter(C) U[0,3] enter(A))")
    swapped = transform(
        f, lambda n: Enter("B" if n.region == "A" else n.region) if isinstance(n, Enter) else None
    )
    assert swapped == parse("G[1,4] (enter(B) -> F[0,2] enter(B)) & (enter(C) U[0,3] enter(B))")
    seen: list[str] = []
    transform(f, lambda n: seen.append(type(n).__name__) or None)
    assert seen.index("Implies") > seen.index("Finally")  # children before parents
    u = Until(Enter("A"), Enter("B"), Interval(1.0, 2.0))
    assert rebuild(u, [Enter("C"), Enter("A")]) == Until(Enter("C"), Enter("A"), Interval(1, 2))
    g = Globally(Enter("A"), Interval(0.0, 3.0))
    assert rebuild(g, [Enter("B")]).interval == Interval(0.0, 3.0)
    assert rebuild(Enter("A"), []) == Enter("A")
    for cls in (And, Or, Implies):
        assert rebuild(cls(Enter("A"), Enter("B")), [Enter("C"), Enter("A")]) == cls(
            Enter("C"), Enter("A")
        )
    assert isinstance(rebuild(Finally(Enter("A")), [Enter("B")]), Finally)


def test_without_agents_drops_every_index() -> None:
    f = parse("F (enter(A, 0) & F enter(B, 1)) | G !enter(C, 1)")
    assert without_agents(f) == parse("F (enter(A) & F enter(B)) | G !enter(C)")
    assert not without_agents(f).agents()
