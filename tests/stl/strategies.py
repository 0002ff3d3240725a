"""Hypothesis strategies for STL formulas, shared by the STL tests."""

from __future__ import annotations

from hypothesis import strategies as st

from planners.stl import (
    INF,
    And,
    EachAgent,
    Enter,
    Equiv,
    Finally,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    Prop,
    Until,
)

REGION_NAMES = ("room1", "room2", "Kitchen", "key_1", "door2")

times = st.one_of(
    st.integers(0, 20).map(float),
    st.floats(0, 20, allow_nan=False, allow_infinity=False),
)


@st.composite
def intervals(draw) -> Interval:
    if draw(st.booleans()):
        return Interval()
    a = draw(times)
    b = draw(st.one_of(st.just(INF), times.map(lambda t: a + t)))
    return Interval(a, b)


def atoms(regions=REGION_NAMES, agents: int | None = 3, props: bool = True):
    agent = st.none() if not agents else st.one_of(st.none(), st.integers(0, agents - 1))
    choices = [
        st.builds(Enter, st.sampled_from(regions), agent),
        st.builds(NotEnter, st.sampled_from(regions), agent),
    ]
    if props:
        choices.append(st.integers(1, 9).map(lambda i: Prop(f"prop_{i}")))
    return st.one_of(*choices)


def formulas(regions=REGION_NAMES, agents: int | None = 3, props: bool = True, each=True):
    def extend(children):
        options = [
            st.builds(Not, children),
            st.builds(And, children, children),
            st.builds(Or, children, children),
            st.builds(Implies, children, children),
            st.builds(Equiv, children, children),
            st.builds(Finally, children, intervals()),
            st.builds(Globally, children, intervals()),
            st.builds(Until, children, children, intervals()),
        ]
        if each:
            options.append(st.builds(EachAgent, children))
        return st.one_of(*options)

    return st.recursive(atoms(regions, agents, props), extend, max_leaves=12)
