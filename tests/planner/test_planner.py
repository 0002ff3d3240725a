"""The STL planner on small problems: every solved plan is re-checked independently."""

from __future__ import annotations

import math

import numpy as np

from planners.planning import PlanningProblem, STLPlanner, verify
from planners.stl.robustness import robustness
from tests.planner.checks import assert_valid, first_time_inside, sample, time_inside

WS = [0.0, 10.0, 0.0, 10.0]
A = [7.0, 9.0, 7.0, 9.0]
B = [1.0, 3.0, 7.0, 9.0]
C = [4.0, 6.0, 4.0, 6.0]


def solve(problem: PlanningProblem, **options) -> object:
    result = STLPlanner(timeout=20.0, **options).solve(problem)
    assert result.solved, (result.status, result.message, result.violations)
    rho = assert_valid(problem, result.waypoints)
    assert rho > 0, rho
    assert result.robustness > 0
    assert result.mechanism
    assert result.iterations > 0  # candidates evaluated (+ IPOPT iterations)
    assert result.solve_time > 0
    return result


def test_reach() -> None:
    p = PlanningProblem("F enter(A)", {"A": A}, [(1, 1)], workspace=WS, vmax=2.0, horizon=20)
    r = solve(p)
    assert r.waypoints[0].shape[1] == 3
    # it gets there about as fast as the speed limit allows (shortest path ~ 8.5 m)
    assert r.duration < 1.3 * math.dist((1, 1), (7.4, 7.4)) / 2.0 + 1.0


def test_avoid_region_on_the_straight_line() -> None:
    p = PlanningProblem(
        "F enter(A) & G !enter(C)", {"A": A, "C": C}, [(1, 1)], workspace=WS, vmax=2.0, horizon=20
    )
    r = solve(p)
    assert time_inside(r.waypoints[0], C) == 0.0
    # and the straight line really would have crossed C
    times, pos = sample([np.array([[1, 1, 0], [8, 8, 5]], dtype=float)])
    straight = [np.column_stack([pos[0], times])]
    assert robustness(p.formula, straight, dict(p.regions)) < 0


def test_sequence() -> None:
    p = PlanningProblem(
        "F (enter(B) & F enter(A))", {"A": A, "B": B}, [(8, 1)], workspace=WS, vmax=2.0, horizon=30
    )
    r = solve(p)
    w = r.waypoints[0]
    tb = first_time_inside(w, B)
    assert tb < math.inf
    later = w[w[:, 2] > tb]
    assert np.any((later[:, 0] > A[0]) & (later[:, 0] < A[1]) & (later[:, 1] > A[2]))


def test_until_keeps_out_until_visited() -> None:
    strip = [4.0, 6.0, 0.0, 10.0]  # every way to A crosses it
    regions = {"A": [8.0, 9.5, 4.0, 6.0], "B": [1.0, 3.0, 8.0, 9.5], "S": strip}
    p = PlanningProblem(
        "(!enter(S) U enter(B)) & F enter(A)",
        regions,
        [(1, 5)],
        workspace=WS,
        vmax=2.0,
        horizon=40,
    )
    r = solve(p)
    w = r.waypoints[0]
    assert first_time_inside(w, regions["B"]) < first_time_inside(w, strip) < math.inf


def test_stay_for_duration() -> None:
    p = PlanningProblem("F G[0,5] enter(A)", {"A": A}, [(1, 1)], workspace=WS, vmax=2.0, horizon=30)
    r = solve(p)
    assert time_inside(r.waypoints[0], A) >= 5.0


def test_stay_then_leave() -> None:
    p = PlanningProblem(
        "F (G[0,3] enter(B) & F enter(A))",
        {"A": A, "B": B},
        [(1, 1)],
        workspace=WS,
        vmax=2.0,
        horizon=40,
    )
    r = solve(p)
    assert time_inside(r.waypoints[0], B) >= 3.0


def test_two_agents_swap_through_one_robot_gap() -> None:
    # a wall at x = 5 with one gap of 1.0 m; robots of radius 0.3 pass one at a time
    walls = [[4.9, 5.1, 0.0, 2.5], [4.9, 5.1, 3.5, 6.0]]
    regions = {"L": [1.0, 3.0, 2.0, 4.0], "R": [7.0, 9.0, 2.0, 4.0]}
    p = PlanningProblem(
        "F enter(R, 0) & F enter(L, 1)",
        regions,
        [(2, 3), (8, 3)],
        goals=[(8, 3), (2, 3)],
        obstacles=walls,
        workspace=[0, 10, 0, 6],
        radius=0.3,
        vmax=2.0,
        horizon=30,
    )
    r = solve(p)
    a, b = r.waypoints
    assert np.allclose(a[-1, :2], (8, 3)) and np.allclose(b[-1, :2], (2, 3))


def test_key_before_door_where_greedy_is_wrong() -> None:
    walls = [[4.9, 5.1, 0.0, 4.0], [4.9, 5.1, 6.0, 10.0]]
    regions = {
        "door": [4.9, 5.1, 4.0, 6.0],
        "goal": [6.0, 8.0, 4.0, 6.0],
        "key": [0.5, 1.5, 8.5, 9.5],
    }
    p = PlanningProblem(
        "F enter(goal) & (!enter(door) U enter(key))",
        regions,
        [(3, 5)],
        obstacles=walls,
        workspace=WS,
        radius=0.2,
        vmax=2.0,
        horizon=40,
    )
    # the greedy guess (nearest target first: the goal, through the door) violates the task
    times, pos = sample([np.array([[3, 5, 0], [7, 5, 2]], dtype=float)])
    greedy = [np.column_stack([pos[0], times])]
    assert robustness(p.formula, greedy, regions) < 0
    r = solve(p)
    w = r.waypoints[0]
    assert first_time_inside(w, regions["key"]) < first_time_inside(w, regions["door"])


def test_each_agent_visits() -> None:
    regions = {"G": [4.0, 6.0, 4.0, 6.0], "H": [0.0, 2.0, 8.0, 10.0]}
    p = PlanningProblem(
        "each_agent(F enter(G)) & F enter(H)",
        regions,
        [(1, 1), (9, 1)],
        workspace=WS,
        radius=0.3,
        vmax=2.0,
        horizon=30,
    )
    r = solve(p)
    for w in r.waypoints:
        assert time_inside(w, regions["G"]) > 0


def test_two_robots_end_in_one_room() -> None:
    p = PlanningProblem(
        "each_agent(F G enter(A))",
        {"A": [6.0, 8.0, 6.0, 8.0]},
        [(1, 1), (1, 3)],
        workspace=WS,
        radius=0.4,
        vmax=2.0,
        horizon=30,
    )
    r = solve(p)
    assert all(time_inside(w, [6, 8, 6, 8]) > 0 for w in r.waypoints)


def test_deterministic_for_a_seed() -> None:
    walls = [[4.9, 5.1, 0.0, 2.5], [4.9, 5.1, 3.5, 6.0]]
    p = PlanningProblem(
        "F enter(R, 0) & F enter(L, 1)",
        {"L": [1.0, 3.0, 2.0, 4.0], "R": [7.0, 9.0, 2.0, 4.0]},
        [(2, 3), (8, 3)],
        goals=[(8, 3), (2, 3)],
        obstacles=walls,
        workspace=[0, 10, 0, 6],
        radius=0.3,
        vmax=2.0,
        horizon=30,
    )
    one = STLPlanner(seed=3).solve(p)
    two = STLPlanner(seed=3).solve(p)
    assert one.status == two.status == "solved"
    assert all(np.array_equal(a, b) for a, b in zip(one.waypoints, two.waypoints, strict=True))


def test_warm_start_reuses_the_last_solution() -> None:
    p = PlanningProblem(
        "F enter(A) & F enter(B)", {"A": A, "B": B}, [(5, 1)], workspace=WS, vmax=2.0, horizon=30
    )
    planner = STLPlanner()
    first = planner.solve(p)
    second = planner.solve(p)
    assert first.solved and second.solved
    assert second.mechanism == "warm-start"
    assert assert_valid(p, second.waypoints) > 0


def test_refine_repairs_a_plan_that_misses() -> None:
    p = PlanningProblem("F enter(A)", {"A": A}, [(1, 1)], workspace=WS, vmax=2.0, horizon=20)
    near_miss = [np.array([[1, 1, 0], [6.5, 6.5, 6], [6.6, 6.6, 8]], dtype=float)]
    times, pos = sample(near_miss)
    assert robustness(p.formula, [np.column_stack([pos[0], times])], dict(p.regions)) < 0
    r = STLPlanner().refine(p, near_miss)
    assert r.solved, r.message
    assert "nlp" in r.mechanism
    assert assert_valid(p, r.waypoints) > 0


def test_polish_runs_the_nlp_on_a_verified_seed() -> None:
    p = PlanningProblem(
        "F enter(A) & G !enter(C)", {"A": A, "C": C}, [(1, 1)], workspace=WS, vmax=2.0, horizon=20
    )
    r = STLPlanner(polish=True).solve(p)
    assert r.solved
    assert assert_valid(p, r.waypoints) > 0
    assert r.stats["nlp"], "the NLP was not run"


def test_waypoint_limit() -> None:
    p = PlanningProblem(
        "F G[0,5] enter(A) & F enter(B)",
        {"A": A, "B": B},
        [(1, 1)],
        workspace=WS,
        vmax=2.0,
        horizon=40,
    )
    r = STLPlanner(max_waypoints=6).solve(p)
    assert r.solved
    assert all(len(w) <= 6 for w in r.waypoints)
    assert assert_valid(p, r.waypoints) > 0


def test_warm_start_after_a_formula_change() -> None:
    planner = STLPlanner()
    p = PlanningProblem(
        "F enter(A)", {"A": A, "B": B}, [(5, 1)], workspace=WS, vmax=2.0, horizon=30
    )
    first = planner.solve(p)
    assert first.solved
    # a weaker formula that the previous plan already satisfies: reused as it is
    weaker = p.replace(formula="F enter(A) | F enter(B)")
    again = planner.solve(weaker)
    assert again.solved and again.mechanism == "warm-start"
    assert assert_valid(weaker, again.waypoints) > 0
    # a different one: planned afresh, still verified
    other = p.replace(formula="F enter(B) & G !enter(A)")
    third = planner.solve(other)
    assert third.solved and third.mechanism != "warm-start"
    assert assert_valid(other, third.waypoints) > 0


def test_bounded_always_window_is_not_vacuous() -> None:
    p = PlanningProblem("G[3,5] enter(C)", {"C": C}, [(1, 1)], workspace=WS, vmax=2.0, horizon=20)
    # a plan that ends before the window starts does not satisfy it by emptiness
    short = [np.array([[1, 1, 0], [1.5, 1.5, 1]], dtype=float)]
    assert not verify(p, short).ok
    r = solve(p)
    w = r.waypoints[0]
    assert w[-1, 2] >= 5.0
    t = np.linspace(3.0, 5.0, 201)
    x, y = np.interp(t, w[:, 2], w[:, 0]), np.interp(t, w[:, 2], w[:, 1])
    assert np.all((x > C[0]) & (x < C[1]) & (y > C[2]) & (y < C[3]))


def test_hub_between_every_two_rooms() -> None:
    # Each room after the hub H, the others off limits until H again, E last and then no
    # room at all: the search reaches it only through bridge expansions (H alone never
    # scores better) and avoidances re-armed by each room.
    rooms = {"A": [0.5, 2.0, 0.5, 2.0], "B": [8.0, 9.5, 0.5, 2.0], "E": [8.0, 9.5, 8.0, 9.5]}
    hub = {"H": [4.0, 6.0, 4.0, 6.0]}
    others = {n: [m for m in rooms if m != n] for n in rooms}
    parts = ["F enter(A)", "F enter(B)", "F enter(E)", "(!(enter(A) | enter(B)) U enter(H))"]
    for n, rest in others.items():
        away = "(" + " | ".join(f"enter({m})" for m in rest) + ")"
        wait = f"(!{away} U enter(H))"
        parts.append(f"G (enter({n}) -> {f'(G !{away} | {wait})' if n == 'E' else wait})")
    parts.append("F (enter(E) & G !(enter(A) | enter(B) | enter(H)))")
    p = PlanningProblem(
        " & ".join(parts), {**rooms, **hub}, [(5.0, 8.5)], workspace=WS, vmax=2.0, horizon=60
    )
    r = solve(p)
    assert r.mechanism == "search"  # the seed itself verifies: no NLP needed
    order = [first_time_inside(r.waypoints[0], rooms[n]) for n in ("A", "B", "E")]
    assert sorted(order)[-1] == order[-1]  # E is the last room
