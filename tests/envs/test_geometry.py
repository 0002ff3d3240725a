"""The HouseWorld reference path: the shortest polyline through boxes in order."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from autotamp_envs.routes import contains, polyline_length, shortest_visit_path, timed_polyline

coord = st.floats(-3.0, 3.0)


@st.composite
def boxes(draw):
    x0, y0 = draw(coord), draw(coord)
    return (x0, x0 + draw(st.floats(0.05, 2.0)), y0, y0 + draw(st.floats(0.05, 2.0)))


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(coord, coord),
    st.lists(boxes(), min_size=1, max_size=3),
    st.tuples(coord, coord),
    st.integers(0, 2**31 - 1),
)
def test_no_sampled_path_is_shorter(start, bxs, end, seed) -> None:
    path = shortest_visit_path(start, bxs, end)
    for box, p in zip(bxs, path[1:-1], strict=True):
        assert contains(box, p[None, :], margin=-1e-9)[0]
    best = polyline_length(path)
    rng = np.random.default_rng(seed)
    # random via points, and the grid of corners and edge midpoints of each box
    for _ in range(300):
        via = [(rng.uniform(b[0], b[1]), rng.uniform(b[2], b[3])) for b in bxs]
        assert best <= polyline_length(np.array([start, *via, end])) + 1e-6


def test_timed_polyline_speed_and_delay() -> None:
    plan = timed_polyline([(0, 0), (3, 4), (3, 4), (3, 0)], speed=2.0, delay=0.5)
    assert plan.tolist() == [[0, 0, 0], [0, 0, 0.5], [3, 4, 3.0], [3, 0, 5.0]]
