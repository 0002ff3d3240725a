"""Hypothesis strategies for STL formulas, shared by the STL tests."""

from __future__ import annotations

from collections.abc import Sequence

from hypothesis import strategies as st

from planners.stl import (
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
    Prop,
    Until,
)

REGION_NAMES = ("room1", "room2", "Kitchen", "key_1", "door2")

#: Boxes for the evaluation tests: overlapping, so predicates interact.
BOXES = {
    "A": [0.0, 1.0, 0.0, 1.0],
    "B": [0.5, 2.0, -0.5, 1.5],
    "C": [-1.0, 0.25, 0.5, 2.0],
}

times = st.one_of(
    st.integers(0, 20).map(float),
    st.floats(0, 20, allow_nan=False, allow_infinity=False),
)


@st.composite
def free_intervals(draw) -> Interval:
    """Any interval: the default, integer or arbitrary float bounds, open or closed end."""
    if draw(st.booleans()):
        return Interval()
    a = draw(times)
    b = draw(st.one_of(st.just(INF), times.map(lambda t: a + t)))
    return Interval(a, b)


def grid_intervals(dt: float, max_width: int = 4) -> st.SearchStrategy[Interval]:
    """Intervals whose bounds are multiples of ``dt``, as a monitor on a ``dt`` grid needs."""
    return st.builds(
        lambda a, w: Interval(a * dt, INF if w is None else (a + w) * dt),
        st.integers(0, 3),
        st.none() | st.integers(0, max_width),
    )


def formulas(
    regions: Sequence[str] = REGION_NAMES,
    agents: int | None = 3,
    *,
    props: bool = True,
    each: bool = True,
    dt: float | None = None,
    max_width: int = 4,
    max_leaves: int = 12,
) -> st.SearchStrategy[Formula]:
    """Random formulas over ``regions``, every node kind included.

    ``agents`` bounds the agent indices of predicates (None: bare predicates
    only); ``dt`` puts interval bounds on a grid; ``props`` adds placeholders.
    """
    agent = st.none() if not agents else st.none() | st.integers(0, agents - 1)
    name = st.sampled_from(list(regions))
    atoms = st.builds(Enter, name, agent) | st.builds(NotEnter, name, agent)
    if props:
        atoms = atoms | st.integers(1, 9).map(lambda i: Prop(f"prop_{i}"))
    interval = free_intervals() if dt is None else grid_intervals(dt, max_width)

    def extend(kids: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        options = [
            st.builds(Not, kids),
            st.builds(And, kids, kids),
            st.builds(Or, kids, kids),
            st.builds(Implies, kids, kids),
            st.builds(Equiv, kids, kids),
            st.builds(Finally, kids, interval),
            st.builds(Globally, kids, interval),
            st.builds(Until, kids, kids, interval),
        ]
        if each:
            options.append(st.builds(EachAgent, kids))
        return st.one_of(*options)

    return st.recursive(atoms, extend, max_leaves=max_leaves)
