"""Conditional obligations per robot (the depot shape): reading, balanced splits, plans."""

from __future__ import annotations

import numpy as np
import pytest

from autotamp.bench.depot_problems import depot_formula, depot_problem, pickups_per_robot
from planners.planning import PlanningProblem, STLPlanner, verify
from planners.planning.reading import read_task
from planners.planning.seeding import SeedBuilder, balanced_state, rebalance
from planners.stl import normal_form, parse


def test_a_response_premise_is_a_trigger_not_a_region_to_avoid() -> None:
    f = parse(depot_formula(["p1", "p2"], ["d1", "d2"]))
    reading = read_task(normal_form(f, 50.0), 2)
    assert not reading.avoid  # entering a pickup is allowed: it asks for a drop-off later
    assert reading.followups == {"d1", "d2"}
    assert {(t.region, t.agent) for t in reading.targets} >= {("p1", None), ("p2", None)}
    # a state implication still keeps its premise out (being in a means being in b)
    assert read_task(parse("G (enter(a) -> enter(b))"), 1).avoid == {"a"}


def _builder(problem: PlanningProblem) -> SeedBuilder:
    formula = normal_form(problem.formula, problem.horizon)
    return SeedBuilder(
        problem.replace(formula=formula),
        read_task(formula, problem.n_agents),
        clearance=problem.radius + 0.05,
        speed=0.9 * problem.vmax,
        avoid_margin=0.05,
    )


def test_balanced_split_gives_each_robot_its_share() -> None:
    d = depot_problem(3, 6, seed=4)
    builder = _builder(d.problem)
    state = balanced_state(builder)
    assert state is not None
    assert sorted(len(s) for s in state) == [2, 2, 2]
    assert sorted(ti for s in state for ti in s) == sorted(
        i for i, t in enumerate(builder.targets) if t.region.startswith("pickup")
    )


def test_rebalance_moves_visits_off_the_busiest_robot() -> None:
    d = depot_problem(2, 4, seed=1)
    builder = _builder(d.problem)
    pickups = tuple(i for i, t in enumerate(builder.targets) if t.region.startswith("pickup"))
    lopsided = builder.evaluate((pickups, ()), "search")
    assert lopsided is not None and lopsided.robustness > 0  # one robot does it all
    better = rebalance(builder, lopsided, deadline=np.inf)
    assert better.robustness > 0
    assert better.duration < lopsided.duration
    assert min(len(s) for s in better.state) >= 1


@pytest.mark.parametrize(("robots", "pickups"), [(2, 4), (3, 6), (4, 8)])
def test_depots_are_planned_with_balanced_splits(robots: int, pickups: int) -> None:
    d = depot_problem(robots, pickups, seed=0)
    result = STLPlanner(timeout=30).solve(d.problem)
    assert result.solved, result.message
    assert verify(d.problem, result.waypoints).ok
    split = pickups_per_robot(d.problem, result)
    assert sum(split) == pickups and max(split) <= -(-pickups // robots), split


def test_depot_layout_rejects_sizes_it_cannot_build() -> None:
    with pytest.raises(ValueError, match="1-8 robots"):
        depot_problem(9, 4)
