"""Formulas of any shape: the random satisfiable problems, the rewrites of the references,
the readings for disjunctions over robots, follow-up visits and recurrences, the timeout
contract."""

from __future__ import annotations

import time

import numpy as np
import pytest

import autotamp_envs
from autotamp.bench.random_problems import (
    MAX_DEPTH,
    OPERATOR_CLASSES,
    generate,
    nesting_depth,
    operator_classes,
)
from autotamp.bench.rewrites import EQUIVALENT, STRONGER, rewrites
from autotamp_envs import dataset
from autotamp_envs.scenarios.houseworld import TASK_FORMULAS
from planners.planning import PlanningProblem, STLPlanner, verify
from planners.planning.reading import read_task
from planners.planning.verify import dense_trajectories
from planners.stl import normal_form, parse, robustness

OVERCOOKED_OR = " & ".join(
    f"(F (enter(ingredient{i}, 0) & F enter(CookingRoom, 0)) | "
    f"F (enter(ingredient{i}, 1) & F enter(CookingRoom, 1)))"
    for i in range(1, 5)
)


def contract(timeout: float) -> float:
    return timeout + max(1.0, 0.1 * timeout)


@pytest.fixture(scope="module")
def generated() -> list:
    return list(generate(len(OPERATOR_CLASSES) * MAX_DEPTH, seed=3))


@pytest.mark.slow
def test_generated_problems_are_satisfiable_by_their_witness(generated: list) -> None:
    for g in generated:
        p = g.problem
        check = verify(p, g.witness)
        assert check.ok, (str(p.formula), check.violations)
        smallest = min(
            0.5 * min(b[1] - b[0], b[3] - b[2]) for b in (p.regions[r] for r in p.formula.regions())
        )
        assert check.robustness > 0.05 * smallest
        still = [np.array([[*q, 0.0], [*q, p.horizon]]) for q in p.starts]
        assert robustness(p.formula, dense_trajectories(p, still), p.regions) <= 0


@pytest.mark.slow
def test_generated_problems_cover_every_class_and_depth(generated: list) -> None:
    cells = {(g.op_class, g.depth) for g in generated}
    assert {c for c, _ in cells} == set(OPERATOR_CLASSES)
    assert {d for _, d in cells} == set(range(1, MAX_DEPTH + 1))
    for g in generated:
        assert g.op_class in operator_classes(g.problem.formula)
        assert nesting_depth(g.problem.formula) == g.depth
    assert any(g.problem.n_agents > 1 for g in generated)
    assert any(g.problem.n_agents == 1 for g in generated)
    assert {g.world.split("/")[0] for g in generated} >= {"boxes"}


@pytest.mark.slow
def test_generator_is_deterministic() -> None:
    a = [str(g.problem.formula) for g in generate(2, seed=11)]
    b = [str(g.problem.formula) for g in generate(2, seed=11)]
    c = [str(g.problem.formula) for g in generate(2, seed=12)]
    assert a == b and a != c


@pytest.mark.slow
def test_planner_solves_most_generated_problems(generated: list) -> None:
    solved = 0
    for g in generated[:22]:
        t0 = time.perf_counter()
        result = STLPlanner(timeout=10).solve(g.problem)
        assert time.perf_counter() - t0 < contract(10) + 5  # slack: a shared machine
        if result.solved:
            assert verify(g.problem, result.waypoints).ok
            solved += 1
    assert solved >= 19


def _plans(rng: np.random.Generator, regions: dict, n: int = 40) -> list[np.ndarray]:
    """Random tours through region centres (and random points), 1 s per leg."""
    names = sorted(regions)
    out = []
    for _ in range(n):
        pts = []
        for _ in range(int(rng.integers(1, 7))):
            b = regions[names[int(rng.integers(len(names)))]]
            pts.append(((b[0] + b[1]) / 2, (b[2] + b[3]) / 2))
        pts = np.array(pts)
        times = np.arange(len(pts), dtype=float) * 4.0
        dense = np.linspace(0, times[-1] if len(pts) > 1 else 1.0, 300)
        xy = np.column_stack([np.interp(dense, times, pts[:, k]) for k in range(2)])
        out.append(np.column_stack([xy, dense]))
    return out


@pytest.mark.parametrize("number", sorted(TASK_FORMULAS))
def test_equivalent_rewrites_agree_with_the_reference_on_plans(number: int) -> None:
    regions = autotamp_envs.get_scenario("HouseWorld1").instances[0].region_boxes()
    formula = parse(TASK_FORMULAS[number], regions)
    variants = rewrites(formula, horizon=200.0)
    assert variants
    for kind, other in variants.items():
        if kind not in STRONGER:  # the planner reads every equivalent shape alike
            assert normal_form(other, 200.0) == normal_form(formula, 200.0), kind
    rng = np.random.default_rng(number)
    for plan in _plans(rng, regions):
        ref = robustness(formula, plan, regions) > 0
        for kind, other in variants.items():
            value = robustness(other, plan, regions)
            got = value > 0
            # the planner's normal form keeps the exact robustness (plans within 200 s)
            assert robustness(normal_form(other, 200.0), plan, regions) == pytest.approx(value)
            if kind in STRONGER:
                assert ref or not got, kind  # stronger: implies the reference
            else:
                assert got == ref, (kind, str(other))


def test_rewrites_change_the_shape() -> None:
    f = parse("F (enter(a) & F enter(b)) & G !enter(c) & G !enter(d) & (enter(a) -> F enter(b))")
    out = rewrites(f, horizon=30.0)
    assert set(out) >= {"reorder", "merge G!", "-> as |", "F as F[0,T]", "F as !G!"}
    assert set(out) >= set(STRONGER)
    assert str(out["merge G!"]).count("G") == 1
    assert "F[0,30]" in str(out["F as F[0,T]"])
    assert set(EQUIVALENT) <= set(out) | {"each_agent split"}


def test_agent_symmetric_disjunction_reads_as_some_robot_then_that_robot() -> None:
    f = parse(OVERCOOKED_OR)
    reading = read_task(f, 2)
    got = {(t.region, t.agent) for t in reading.targets}
    assert got == {(f"ingredient{i}", None) for i in range(1, 5)} | {
        ("CookingRoom", 0),
        ("CookingRoom", 1),
    }
    assert reading.followups == {"CookingRoom"}
    # a disjunction of different regions keeps both sides' atoms, each as it is named
    other = read_task(parse("F enter(a, 0) | F enter(b, 1)"), 2)
    assert {(t.region, t.agent) for t in other.targets} == {("a", 0), ("b", 1)}


def test_recurrence_reads_as_spaced_repeated_visits() -> None:
    (t,) = read_task(parse("G[0,30] F[0,10] enter(k)"), 1).targets
    assert t.region == "k" and (t.earliest, t.period, t.span_end) == (0, 10, 30)
    assert (t.repeats - 1) * 0.9 * t.period >= 30  # spaced visits cover the span
    (u,) = read_task(parse("G[2,20] F[1,4] enter(k)"), 1).targets
    assert (u.earliest, u.period, u.span_end) == (3, 3, 21)


def test_periodic_visits_of_two_regions_are_planned() -> None:
    problem = PlanningProblem(
        "G[0,12] F[0,6] enter(a) & G[0,12] F[0,6] enter(b)",
        {"a": [1, 2, 1, 2], "b": [4, 5, 1, 2]},
        [(3.0, 3.0)],
        workspace=[0, 6, 0, 4],
        radius=0.1,
        vmax=2.0,
        horizon=25.0,
    )
    result = STLPlanner(timeout=20).solve(problem)
    assert result.solved, result.message
    assert verify(problem, result.waypoints).ok


@pytest.mark.slow
@pytest.mark.parametrize(
    "case_id",
    [
        "Overcooked/i1/t01/p01/s1",
        "Overcooked/i1/t01/p15/s5",
        "Overcooked/i2/t01/p10/s5",
        "Overcooked/i3/t01/p05/s4",
    ],
)
def test_overcooked_whichever_robot_formula_is_planned_and_executes(case_id: str) -> None:
    case = dataset.get(case_id)
    env = autotamp_envs.parallel_env(case.scenario, instance=None)
    env.reset(options={"case": case_id})
    result = STLPlanner(timeout=30).solve(env.planning_problem(OVERCOOKED_OR))
    assert result.solved, result.message
    _, _, _, _, infos = env.step(dict(zip(env.agents, result.waypoints, strict=True)))
    info = next(iter(infos.values()))
    assert info["success"], (info["violations"], info["task_failures"])


@pytest.mark.parametrize("timeout", [1.0, 3.0])
def test_solve_returns_within_the_timeout_contract(timeout: float) -> None:
    sc = autotamp_envs.get_scenario("HouseWorld1")
    task = sc.default_task(0, np.random.default_rng(3))
    oc = dataset.get("Overcooked/i3/t01/p05/s4")
    problems = [
        sc.planning_problem(TASK_FORMULAS[10], task),
        autotamp_envs.get_scenario("Overcooked").planning_problem(OVERCOOKED_OR, oc.task),
    ]
    for problem in problems:
        t0 = time.perf_counter()
        STLPlanner(timeout=timeout, polish=True).solve(problem)
        assert time.perf_counter() - t0 < contract(timeout) + 2.0  # slack: a shared machine
