"""The planner at scale: the grid roadmap, the earliest-finish split among many robots,
collision-aware seed choice, the generated maze and depot worlds."""

from __future__ import annotations

import math

import numpy as np
import pytest

import autotamp_envs
from autotamp.bench.planner_speed import BenchProblem, simulate_plan
from autotamp.bench.scale_worlds import CURVES, generate
from autotamp_envs import dataset
from planners.planning import PlanningProblem, STLPlanner, verify
from planners.planning.allocation import earliest_finish_split
from planners.planning.geometry import segment_box_distance
from planners.planning.reading import read_task
from planners.planning.roadmap import GRID_ABOVE, GridRoadmap, Roadmap, make_roadmap
from planners.planning.seeding import SeedBuilder, conflict_time
from tests.planner.checks import assert_valid

WORKSPACE = np.array([0.0, 10.0, 0.0, 10.0])


def _boxes(rng: np.random.Generator, count: int) -> np.ndarray:
    lo = rng.uniform(0.5, 8.5, size=(count, 2))
    size = rng.uniform(0.2, 1.2, size=(count, 2))
    return np.column_stack([lo[:, 0], lo[:, 0] + size[:, 0], lo[:, 1], lo[:, 1] + size[:, 1]])


def _free_point(rng: np.random.Generator, rm: Roadmap) -> np.ndarray:
    while True:
        p = rng.uniform(0.1, 9.9, size=2)
        if rm.free(p[None, :])[0]:
            return p


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grid_roadmap_paths_are_collision_free_and_near_shortest(seed: int) -> None:
    rng = np.random.default_rng(seed)
    boxes = _boxes(rng, 25)
    exact = Roadmap(boxes, WORKSPACE, 14.1)
    grid = GridRoadmap(boxes, WORKSPACE, 14.1)
    # the grid keeps its cell centres half a diagonal from the boxes, so it may lose gaps
    # narrower than about two cells: compare with the shortest path among boxes grown so
    # (an upper bound for what the grid finds, up to its straightening)
    grown = Roadmap(boxes + 2 * grid.h * np.array([-1, 1, -1, 1]), WORKSPACE, 14.1)
    compared = 0
    for _ in range(8):
        q, goal = _free_point(rng, grown), _free_point(rng, grown)
        best, _ = exact.path(q, goal)
        wide, _ = grown.path(q, goal)
        cost, path = grid.path(q, goal)
        if not math.isfinite(best):
            assert path is None or cost >= best
            continue
        if path is None:  # a gap narrower than a grid cell: the grid may miss it
            continue
        compared += 1
        assert np.allclose(path[0], q) and np.allclose(path[-1], goal)
        d = segment_box_distance(path[:-1], path[1:], boxes)
        assert d.min() >= 0.0, "a grid path touches a box"
        assert not np.any(
            (boxes[None, :, 0] < path[:, None, 0])
            & (path[:, None, 0] < boxes[None, :, 1])
            & (boxes[None, :, 2] < path[:, None, 1])
            & (path[:, None, 1] < boxes[None, :, 3])
        )
        length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
        assert best - 1e-9 <= length <= 1.05 * wide + 0.05, (length, best, wide)
        assert cost >= best - 1e-9
    assert compared >= 4


def test_grid_roadmap_reports_no_path_through_a_closed_wall() -> None:
    wall = np.array([[4.9, 5.1, 0.0, 10.0]])
    grid = GridRoadmap(wall, WORKSPACE, 14.1)
    cost, path = grid.path(np.array([1.0, 5.0]), np.array([9.0, 5.0]))
    assert math.isinf(cost) and path is None
    cost, path = grid.path(np.array([1.0, 5.0]), np.array([1.0, 9.0]))
    assert cost == pytest.approx(4.0) and len(path) == 2


def test_make_roadmap_switches_to_the_grid_for_many_boxes() -> None:
    rng = np.random.default_rng(5)
    assert isinstance(make_roadmap(_boxes(rng, GRID_ABOVE), WORKSPACE, 14.1), Roadmap)
    assert isinstance(make_roadmap(_boxes(rng, GRID_ABOVE + 1), WORKSPACE, 14.1), GridRoadmap)


def test_generated_worlds_are_deterministic_and_refuse_bad_sizes() -> None:
    a = generate("maze", 6, 2, 4, seed=3).problem
    b = generate("maze", 6, 2, 4, seed=3).problem
    c = generate("maze", 6, 2, 4, seed=4).problem
    assert a.obstacles == b.obstacles and a.obstacles != c.obstacles
    # a perfect maze of n x n cells has n^2 - 1 open walls of 2 n (n - 1)
    assert len(generate("maze", 6, 1, 1, 0).problem.obstacles) < 2 * 6 * 5 - 35
    with pytest.raises(ValueError, match="family"):
        generate("cave", 6, 2, 4, 0)
    with pytest.raises(ValueError, match="too few"):
        generate("maze", 2, 3, 3, 0)
    assert set(CURVES) == {"map size", "robots", "task length"}


def test_planner_solves_a_large_maze_on_the_grid_roadmap() -> None:
    world = generate("maze", 12, 2, 4, seed=0)
    assert world.walls > GRID_ABOVE
    result = STLPlanner(timeout=30, max_waypoints=None).solve(world.problem)
    assert result.solved, result.message
    assert assert_valid(world.problem, result.waypoints) > 0


def test_planner_splits_eight_pickups_among_eight_robots() -> None:
    world = generate("maze", 8, 8, 8, seed=0)
    result = STLPlanner(timeout=30, max_waypoints=None).solve(world.problem)
    assert result.solved, result.message
    assert assert_valid(world.problem, result.waypoints) > 0


def test_earliest_finish_split_gives_each_robot_its_near_targets() -> None:
    corners = [(1.0, 1.0), (9.0, 1.0), (1.0, 9.0), (9.0, 9.0)]
    regions = {f"r{k}": [x - 0.4 + 0.8 * (x < 5), x + 0.4 + 0.8 * (x < 5), y - 0.4, y + 0.4]
               for k, (x, y) in enumerate(corners)}  # fmt: skip
    regions.update({f"s{k}": [x - 0.4, x + 0.4, y - 0.4 + 1.2, y + 0.4 + 1.2]
                    for k, (x, y) in enumerate(corners)})  # fmt: skip
    formula = " & ".join(f"F enter({name})" for name in regions)
    problem = PlanningProblem(formula, regions, corners, workspace=[0, 10, 0, 12], horizon=60.0)
    builder = SeedBuilder(
        problem, read_task(problem.formula, 4), clearance=0.1, speed=0.9, avoid_margin=0.05
    )
    split = earliest_finish_split(builder)
    assert split is not None
    names = [{builder.targets[t].region for t in seq} for seq in split]
    assert names == [{f"r{k}", f"s{k}"} for k in range(4)]  # two each: the nearest ones


def test_conflict_time_measures_how_long_robots_are_too_close() -> None:
    times = np.linspace(0.0, 10.0, 1001)
    a = np.column_stack([times, np.zeros_like(times), times])  # along y = 0 at 1 m/s
    b = np.column_stack([10.0 - times, 0.1 * np.ones_like(times), times])  # the other way
    far = np.column_stack([times, 5.0 * np.ones_like(times), times])
    # closer than 1 while |10 - 2t| < sqrt(1 - 0.01): t in 5 -/+ 0.4975
    assert conflict_time([a, b], 1.0) == pytest.approx(0.995, abs=0.02)
    assert conflict_time([a, far], 1.0) == 0.0
    assert conflict_time([a, b, far], 1.0) == pytest.approx(0.995, abs=0.02)


LLM_OVERCOOKED = " & ".join(
    f"(F (enter(ingredient{i}, 0) & F enter(CookingRoom, 0)) | "
    f"F (enter(ingredient{i}, 1) & F enter(CookingRoom, 1)))"
    for i in range(1, 5)
)


@pytest.mark.parametrize("case_id", ["Overcooked/i3/t01/p03/s2", "Overcooked/i3/t01/p15/s2"])
def test_kitchen3_seeds_whose_robots_meet_give_way_to_other_splits(case_id: str) -> None:
    """Every first seed splits the ingredients two and two and the robots meet in the
    narrow passage; the search goes on to a split whose robots get past each other."""
    sc = autotamp_envs.get_scenario("Overcooked")
    case = next(c for c in dataset.load("Overcooked") if c.id == case_id)
    problem = sc.planning_problem(LLM_OVERCOOKED, case.task)
    result = STLPlanner(seed=0, timeout=30).solve(problem)
    assert result.solved, result.message
    assert verify(problem, result.waypoints).ok
    run = BenchProblem("Overcooked", case.instance, case.draw, "", case.task, LLM_OVERCOOKED)
    assert simulate_plan(sc, run, problem, result.waypoints)["sim_success"]


@pytest.mark.parametrize(
    "case_id", ["Overcooked/i1/t01/p02/s3", "Overcooked/i1/t01/p04/s5", "Overcooked/i1/t01/p13/s1"]
)
def test_oracle_kitchen1_cases_where_both_robots_end_in_the_small_room(case_id: str) -> None:
    """The reference formula on the three cases the oracle sweep did not solve: the robots
    start side by side and both end in the CookingRoom; one robot serving every ingredient
    (or a split whose robots never meet) gets both in."""
    case = dataset.get(case_id)
    env = autotamp_envs.parallel_env(case.scenario, instance=None, max_waypoints=256)
    env.reset(options={"case": case_id})
    result = STLPlanner(timeout=30).solve(env.planning_problem(case.reference_stl))
    assert result.solved, result.message
    plan = dict(zip(env.agents, result.waypoints, strict=True))
    _, _, _, _, infos = env.step(plan)
    info = next(iter(infos.values()))
    assert info["success"], (info["violations"], info["task_failures"])


def test_bench_scale_prints_the_curves_and_writes_rows(tmp_path, capsys, monkeypatch) -> None:
    import json

    from autotamp.bench import planner_speed, scale_worlds

    small = {"map size": [(4, 2, 2), (5, 2, 2)], "robots": [(4, 3, 2)]}
    monkeypatch.setattr(scale_worlds, "CURVES", small)
    out = tmp_path / "scale.json"
    assert planner_speed.main(["--scale", "--cases", "1", "--quiet", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "map size" in printed and "robots" in printed and "s05 r02 t02" in printed
    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == 2 * 3  # each point on one maze and one depot
    assert {r["family"] for r in rows} == {"maze", "depot"}
    assert all(r["solved"] for r in rows), [r["message"] for r in rows if not r["solved"]]
