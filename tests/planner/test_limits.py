"""The planner's resource contract and degenerate geometry.

``solve`` returns within ``timeout + max(1 s, 10%)`` with bounded memory on
very large problems (the figures are ``autotamp bench limits``'s, in
docs/planner.md; here only the bound is checked, with slack for a shared
machine), and flat or zero-size boxes never crash it.
"""

from __future__ import annotations

import numpy as np
import pytest

from autotamp.bench.limits import measure_in_child
from planners import PlanningProblem, STLPlanner
from planners.planning import geometry

TIMEOUT = 5.0
SLACK_S = 3.0  # a loaded 2-core machine: the contract's bound plus this
MEMORY_MB = 2048


@pytest.mark.slow
@pytest.mark.parametrize(
    "kind, n", [("robots", 50), ("visit", 150), ("avoid", 200), ("avoid", 1000)]
)
def test_solve_keeps_its_time_and_memory_bound_on_large_problems(kind, n):
    row = measure_in_child(kind, n, TIMEOUT)
    assert row["wall_s"] <= TIMEOUT + max(1.0, 0.1 * TIMEOUT) + SLACK_S, row
    assert row["peak_rss_mb"] < MEMORY_MB, row
    assert row["status"] in ("solved", "timeout", "failed"), row


@pytest.mark.parametrize(
    "box",
    [[1.0, 1.0, 1.0, 2.0], [1.0, 2.0, 1.5, 1.5], [1.0, 1.0, 1.0, 1.0]],
    ids=["zero width", "zero height", "a point"],
)
def test_flat_regions_are_planned_for_not_crashed_on(box):
    problem = PlanningProblem("F enter(a)", {"a": box}, [[0.0, 0.0]], workspace=[0, 3, 0, 3])
    result = STLPlanner(timeout=5).solve(problem)
    assert result.status in ("failed", "timeout") and result.robustness <= 0
    start = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 2.0]])
    assert STLPlanner(timeout=5).refine(problem, [start]).status in ("failed", "timeout")
    two = PlanningProblem(
        "F enter(a)", {"a": box}, [[0.0, 0.0], [0.0, 1.0]], workspace=[0, 3, 0, 3], radius=0.1
    )
    assert STLPlanner(timeout=5).solve(two).status in ("failed", "timeout")


def test_a_flat_region_to_avoid_and_a_flat_obstacle():
    regions = {"a": [1.0, 1.0, 0.0, 1.5], "b": [2.0, 2.5, 1.0, 2.0]}
    problem = PlanningProblem("F enter(b) & G !enter(a)", regions, [[0.2, 0.2]],
                              workspace=[0, 3, 0, 3])  # fmt: skip
    assert STLPlanner(timeout=10).solve(problem).status == "solved"
    walled = PlanningProblem(
        "F enter(b)", {"b": regions["b"]}, [[0.2, 0.2]], obstacles=[[1.0, 1.0, 0.0, 1.5]],
        workspace=[0, 3, 0, 3],
    )  # fmt: skip
    assert STLPlanner(timeout=10).solve(walled).status in ("solved", "failed", "timeout")


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"workspace": [0, 3, 1, 1]}, "zero width or height"),
        ({"workspace": [2, 2, 2, 2]}, "zero width or height"),
        ({"regions": {"a": [0, 0, 0, 0]}}, "lies on one line or point"),
        ({"regions": {"a": [0, 1, 0, 0]}}, "lies on one line or point"),
    ],
)
def test_flat_workspaces_are_a_clear_value_error(kwargs, fragment):
    args = {"formula": "F enter(a)", "regions": {"a": [0, 1, 0, 1]}, "starts": [[0, 0]], **kwargs}
    with pytest.raises(ValueError, match=fragment):
        PlanningProblem(**args)


def test_chunked_slab_test_equals_the_one_shot(monkeypatch):
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 10, (500, 2)), rng.uniform(0, 10, (500, 2))
    lo = rng.uniform(0, 9, (40, 2))
    boxes = np.column_stack([lo[:, 0], lo[:, 0] + 1, lo[:, 1], lo[:, 1] + 0.5])
    whole = geometry.segments_hit_boxes(a, b, boxes)
    monkeypatch.setattr(geometry, "PAIRS_PER_CHUNK", 97)  # many uneven chunks
    assert np.array_equal(geometry.segments_hit_boxes(a, b, boxes), whole)
    assert whole.any() and not whole.all()
