"""The planner's pieces: exact geometry, the task reading, face choices, the NLP cache."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.planning import PlanningProblem, verify
from planners.planning.geometry import (
    point_box_distance,
    segment_box_distance,
    segment_origin_distance,
    segments_hit_boxes,
)
from planners.planning.nlp import (
    cached_nlp,
    choose_faces,
    grid_from_seed,
    split_for_faces,
    window_signature,
)
from planners.planning.reading import read_task
from planners.planning.roadmap import Roadmap
from planners.planning.verify import keep_mask, retimed
from planners.stl import parse

coord = st.floats(-3.0, 5.0, allow_nan=False)
BOXES = np.array([[0.0, 1.0, 0.0, 1.0], [2.0, 3.0, -1.0, 0.5]])


@settings(max_examples=150, deadline=None)
@given(coord, coord, coord, coord)
def test_segment_box_distance_matches_dense_sampling(
    x0: float, y0: float, x1: float, y1: float
) -> None:
    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    s = np.linspace(0.0, 1.0, 3001)[:, None]
    pts = p0 + s * (p1 - p0)
    dense = np.maximum(point_box_distance(pts, BOXES), 0.0).min(axis=0)
    exact = segment_box_distance(p0[None], p1[None], BOXES)[0]
    step = float(np.linalg.norm(p1 - p0)) / 3000
    assert np.all(exact <= dense + 1e-12)
    assert np.all(dense - exact <= step + 1e-9)
    hit = segments_hit_boxes(p0[None], p1[None], BOXES)[0]
    assert np.array_equal(hit, exact == 0.0) or np.all(dense[hit] <= step + 1e-9)


@settings(max_examples=100, deadline=None)
@given(coord, coord, coord, coord)
def test_relative_motion_distance(ax: float, ay: float, bx: float, by: float) -> None:
    d0, d1 = np.array([[ax, ay]]), np.array([[bx, by]])
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    dense = np.linalg.norm(d0 + s * (d1 - d0), axis=1).min()
    exact = segment_origin_distance(d0, d1)[0]
    assert exact <= dense + 1e-12
    assert dense - exact <= np.linalg.norm(d1 - d0) / 2000 + 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=2, max_size=6))
def test_split_for_faces_leaves_every_segment_beyond_one_face(pts: list) -> None:
    boxes = np.array([[0.0, 1.0, 0.0, 1.0]])
    w = np.array([(x, y, float(k)) for k, (x, y) in enumerate(pts)])
    free = ~segments_hit_boxes(w[:-1, :2], w[1:, :2], boxes)[:, 0]
    if not np.all(free):
        return  # only collision-free polylines are split
    out = split_for_faces(w, boxes, 1e-9)
    a, b = out[:-1, :2], out[1:, :2]
    x0, x1, y0, y1 = boxes[0]
    margins = np.stack(
        [
            np.minimum(x0 - a[:, 0], x0 - b[:, 0]),
            np.minimum(a[:, 0] - x1, b[:, 0] - x1),
            np.minimum(y0 - a[:, 1], y0 - b[:, 1]),
            np.minimum(a[:, 1] - y1, b[:, 1] - y1),
        ]
    )
    assert np.all(margins.max(axis=0) >= -1e-7)
    # the split plan is the same motion: same positions at the original times
    for x, y, t in w:
        k = int(np.argmin(np.abs(out[:, 2] - t)))
        assert math.isclose(out[k, 0], x, abs_tol=1e-9) and math.isclose(out[k, 1], y, abs_tol=1e-9)


def test_faces_chosen_from_a_clear_seed_hold_at_the_seed() -> None:
    obstacles = np.array([[4.0, 6.0, 4.0, 6.0], [0.0, 10.0, -1.0, 0.0]])
    seed = np.array([[1.0, 1.0, 0.0], [3.5, 3.5, 1.0], [3.5, 6.5, 2.0], [8.0, 8.0, 3.0]])
    clearance = np.full((1, 2), 0.2)
    times = grid_from_seed([seed], obstacles, clearance, 0.1, 8, 64)
    pos = np.column_stack([np.interp(times, seed[:, 2], seed[:, i]) for i in (0, 1)])
    faces = choose_faces([pos], obstacles, clearance, 2)[0]  # (N, 2, 3)
    for end in (pos[:-1], pos[1:]):
        lhs = faces[:, :, 0] * end[:, None, 0] + faces[:, :, 1] * end[:, None, 1]
        assert np.all(lhs - faces[:, :, 2] >= -1e-9)


def test_roadmap_shortest_path_goes_around() -> None:
    rm = Roadmap(np.array([[4.0, 6.0, 0.0, 8.0]]), np.array([0, 10, 0, 10]), 14.0)
    cost, path = rm.path(np.array([2.0, 2.0]), np.array([8.0, 2.0]))
    assert path is not None
    assert not np.any(segments_hit_boxes(path[:-1], path[1:], rm.boxes))
    expected = 2 * math.hypot(2.0, 6.0) + 2.0  # up to a top corner, across, down
    assert expected - 1e-6 <= cost <= expected + 0.01


def test_read_task() -> None:
    f = parse(
        "F[0,10] G[0,3] enter(A) & (!enter(D) U enter(K)) & G !enter(L) & each_agent(F enter(H))"
    )
    reading = read_task(f, 2)
    by = {(t.region, t.agent): t for t in reading.targets}
    assert by[("A", None)].dwell == 3.0 and by[("A", None)].deadline == 10.0
    assert ("H", 0) in by and ("H", 1) in by and ("K", None) in by
    assert reading.avoid == {"D", "L"}
    assert reading.unlock == {"D": {"K"}}
    assert reading.blocked([]) == {"D", "L"}
    assert reading.blocked(["K"]) == {"L"}
    assert len(reading.conjuncts) == 4


def test_read_task_lifts_an_avoidance_when_the_right_side_starts() -> None:
    # HouseWorld task 8: blue rooms are avoided until the stay in Bedroom begins, not until
    # the Kitchen that comes after it
    f = parse("F (enter(K) & ((!enter(L) & !enter(E)) U (G[0,10] enter(B) & F enter(K))))")
    reading = read_task(f, 1)
    assert reading.unlock == {"L": {"B"}, "E": {"B"}}
    assert reading.blocked([]) == set()  # armed by entering K
    assert reading.blocked(["K"]) == {"L", "E"}
    assert reading.blocked(["K", "B"]) == set()


def test_read_task_hub_rearms_and_final_region() -> None:
    # every room after the hub H; entering a room puts the others off limits until H again;
    # finally in E and never again anywhere else
    f = parse(
        "(!(enter(A) | enter(E)) U enter(H)) & G (enter(A) -> (!enter(E) U enter(H))) & "
        "F enter(A) & F (enter(E) & G !(enter(A) | enter(H)))"
    )
    reading = read_task(f, 1)
    assert reading.rearm == {"E": {"A"}, "A": {"E"}, "H": {"E"}}
    assert reading.blocked([]) == {"A", "E"}
    assert reading.blocked(["H"]) == set()
    assert reading.blocked(["H", "A"]) == {"E"}  # A re-arms E's avoidance
    assert reading.blocked(["H", "A", "H"]) == set()
    assert reading.blocked(["H", "A", "H", "E"]) == {"A", "H"}  # kept out for good after E
    by = {t.region: t for t in reading.targets}
    assert by["E"].last and by["E"].closing and not by["E"].terminal
    assert not by["A"].last and "H" not in reading.from_start  # H is only avoided after E


def test_keep_mask_bounds_the_error() -> None:
    t = np.linspace(0.0, 10.0, 200)
    w = np.column_stack([t, np.sin(t), t])
    keep = keep_mask(w, 0.05)
    short = w[keep]
    err = np.hypot(
        np.interp(t, short[:, 2], short[:, 0]) - w[:, 0],
        np.interp(t, short[:, 2], short[:, 1]) - w[:, 1],
    )
    assert err.max() <= 0.05 + 1e-12
    assert keep.sum() < 60


def test_nlp_cache_shares_builds_across_grids() -> None:
    f = parse("F enter(A) & G !enter(B)")
    regions = {"A": (1.0, 2.0, 1.0, 2.0), "B": (3.0, 4.0, 0.0, 1.0)}
    t1 = np.linspace(0.0, 5.0, 17)
    t2 = np.sort(np.concatenate([[0.0, 5.0], np.random.default_rng(0).uniform(0.1, 4.9, 15)]))
    # no interval in the formula: the grids differ in times only, one build serves both
    assert window_signature(f, t1) == window_signature(f, t2)
    a = cached_nlp(f, regions, 1, t1, 20.0, 1)
    b = cached_nlp(f, regions, 1, t2, 20.0, 1)
    assert a is b
    g = parse("F[0,2] enter(A)")
    assert window_signature(g, t1) != window_signature(g, t2)


def test_verify_reports_what_is_wrong() -> None:
    p = PlanningProblem(
        "F enter(A)",
        {"A": [4, 5, 4, 5]},
        [(0, 0)],
        obstacles=[[2, 3, -1, 6]],
        workspace=[-1, 6, -1, 6],
        radius=0.1,
        vmax=1.0,
        horizon=20,
    )
    through_wall = [np.array([[0, 0, 0], [4.5, 4.5, 7]], dtype=float)]
    v = verify(p, through_wall)
    assert not v.ok and any("obstacle 0" in s for s in v.violations)
    too_fast = [np.array([[0, 0, 0], [0, 3, 1]], dtype=float)]
    v = verify(p, too_fast)
    assert any("exceeds vmax" in s for s in v.violations)
    late = [np.array([[0, 0, 0], [0, 1, 25]], dtype=float)]
    assert any("limit" in s for s in verify(p, late).violations)
    wrong_start = [np.array([[1, 0, 0], [1, 1, 2]], dtype=float)]
    assert any("start" in s for s in verify(p, wrong_start).violations)


def test_conjunct_values_match_the_public_robustness() -> None:
    from planners.planning import seeding
    from planners.stl import conjuncts
    from planners.stl.robustness import robustness

    f = parse("F enter(A) & G !enter(B) & (!enter(B) U enter(A)) & each_agent(F enter(A))")
    regions = {"A": [1.0, 2.0, 1.0, 2.0], "B": [3.0, 4.0, 0.0, 1.0]}
    t = np.linspace(0, 4, 50)
    traj = [np.column_stack([t * 0.5, t * 0.45, t]), np.column_stack([4 - t, 0.5 + 0 * t, t])]
    parts = conjuncts(f, split_each_agent=True)
    fast = seeding.conjunct_values(f, parts, traj, regions)
    assert fast == [robustness(c, traj, regions) for c in parts]


def test_retimed_slows_every_robot_alike() -> None:
    fast = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0], [4.0, 0.0, 2.0], [4.0, 1.0, 3.0]])
    calm = np.array([[0.0, 2.0, 0.0], [2.0, 2.0, 3.0]])
    slow = retimed([fast, calm], vmax=1.0)
    assert slow is not None and len(slow[0]) == len(slow[1])
    for w in slow:
        speeds = np.hypot(*np.diff(w[:, :2], axis=0).T) / np.diff(w[:, 2])
        assert speeds.max() <= 1.0 + 1e-9
    # the same paths, and the same relative positions at matching moments
    t_old = np.unique(np.concatenate([fast[:, 2], calm[:, 2]]))
    for old, new in zip((fast, calm), slow, strict=True):
        assert np.allclose(np.interp(t_old, old[:, 2], old[:, 0]), new[:, 0])
        assert np.allclose(np.interp(t_old, old[:, 2], old[:, 1]), new[:, 1])
    assert slow[0][-1, 2] == pytest.approx(5.0 / 0.999)  # 5 m at just under vmax
    assert retimed([calm], vmax=1.0) is None  # nothing too fast: nothing to do


def test_formula_span_counts_shared_subtrees_once_in_any_order() -> None:
    from planners.planning.reading import formula_span
    from planners.stl import And, Enter, Finally, Globally, Interval

    atom = Enter("A")  # one object under several parents, met first at the top
    inner = And(
        Finally(atom, Interval(0, 3)), Globally(Finally(atom, Interval(0, 2)), Interval(0, 5))
    )
    assert formula_span(inner) == 7.0
    assert formula_span(And(atom, inner)) == 7.0
