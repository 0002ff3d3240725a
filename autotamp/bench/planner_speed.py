"""``autotamp bench planner``: the STL planner on reference problems, checked in simulation.

For every scenario (or ``--scenario``), every instance, ``--cases`` start (and
goal) draws per instance and every reference task, it builds the planning
problem with ``Scenario.planning_problem``, solves it with ``STLPlanner``,
executes the plan in the environment's pymunk simulation and judges the
executed trajectories with the environment's checker (collisions, vmax, time
limit, goal, STL robustness of the same formula). It prints per scenario:
problems, solved, verified in simulation, median and 95th-percentile solve
time, mean robustness; ``--json`` writes one row per problem.

Reference tasks: each scenario's default task (task 1, ``Scenario.task_formula``:
Chip's Challenge keys before doors and every goal, Overcooked's ingredients
then CookingRoom, Rover's observation/transmit/charge rules, Wall's goals);
for HouseWorld1 also the reference formulas of the dataset's ten HouseWorld
tasks (``autotamp_envs.scenarios.houseworld.TASK_FORMULAS``). When the
dataset of cases exists (``autotamp_envs.dataset.load``) its distinct
planning problems are used instead (``--cases`` of them spread over the list,
0 for all; ``--source`` forces one or the other).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

import autotamp_envs
from autotamp.bench import bench_parser
from autotamp.bench.random_problems import generate
from autotamp.bench.rewrites import rewrites
from autotamp.eval.slices import spread
from autotamp.plugins import add_plugin_option, preload_plugins
from autotamp_envs import dataset, scenario_names
from autotamp_envs.checker import check
from autotamp_envs.scenarios.houseworld import TASK_FORMULAS
from autotamp_envs.sim import execute_plans
from planners.planning import STLPlanner


@dataclass
class BenchProblem:
    """One problem the benchmark plans: a scenario's task and the formula to plan for.

    (Not a dataset case, :class:`autotamp_envs.dataset.Case`: several cases that differ
    only in their paraphrase are one problem here.)"""

    scenario: str
    instance: int
    draw: int
    label: str
    task: Any  # autotamp_envs.scenario.Task
    formula: str


def reference_cases(name: str, cases: int, seed: int, source: str = "auto") -> list[BenchProblem]:
    """The problems of one scenario: dataset cases (``source`` "dataset", or "auto" when the
    dataset is there), else the scenario's default task and the HouseWorld task types on
    ``cases`` start draws per instance."""
    if source in ("auto", "dataset"):
        found = _dataset_cases(name, cases)
        if found is not None:
            return found
        if source == "dataset":
            raise RuntimeError("no dataset of cases (autotamp_envs.dataset) is available")
    sc = autotamp_envs.get_scenario(name)
    out: list[BenchProblem] = []
    for i in range(len(sc.instances)):
        for k in range(cases):
            rng = np.random.default_rng([seed, i, k])
            task = sc.default_task(i, rng)
            out.append(BenchProblem(name, i, k, "default", task, task.formula))
            if name == "HouseWorld1":
                for number, formula in TASK_FORMULAS.items():
                    label = f"task{number:02d}"
                    if formula != task.formula:
                        out.append(BenchProblem(name, i, k, label, task, formula))
    return out


def _dataset_cases(name: str, cases: int) -> list[BenchProblem] | None:
    """Distinct planning problems of the dataset (paraphrases of one task share one),
    ``cases`` of them spread evenly over the list (0: all); None without a dataset."""
    try:
        loaded = dataset.load(name)
    except (OSError, KeyError, ValueError):
        return None
    unique: dict[tuple, Any] = {}
    for c in loaded:
        key = (c.instance, c.task.formula, c.task.starts, c.task.goals, c.task.time_limit)
        unique.setdefault(key, c)
    picked = list(unique.values())
    picked = [picked[k] for k in spread(len(picked), cases or None)]
    return [
        BenchProblem(name, c.instance, c.draw, f"t{c.task_number:02d}", c.task, c.task.formula)
        for c in picked
    ]


def run_case(
    case: BenchProblem, *, timeout: float, seed: int, simulate: bool, polish: bool = False
) -> dict[str, Any]:
    """Plan one case, execute the plan in the simulation, judge it; one JSON-able row."""
    sc = autotamp_envs.get_scenario(case.scenario)
    problem = sc.planning_problem(case.formula, case.task)
    result = STLPlanner(seed=seed, timeout=timeout, polish=polish).solve(problem)
    row: dict[str, Any] = {
        "scenario": case.scenario,
        "instance": sc.instances[case.instance].name,
        "draw": case.draw,
        "task": case.label,
        "formula": case.formula,
        "status": result.status,
        "solved": result.solved,
        "robustness": result.robustness,
        "solve_time": result.solve_time,
        "iterations": result.iterations,
        "mechanism": result.mechanism,
        "duration": result.duration,
        "horizon": problem.horizon,
        "waypoints": [len(w) for w in result.waypoints],
        "message": result.message,
    }
    if simulate and result.waypoints:
        row.update(simulate_plan(sc, case, problem, result.waypoints))
    else:
        row.update({"sim_success": False, "sim_robustness": None, "sim_violations": []})
    return row


def simulate_plan(
    sc: Any, case: BenchProblem, problem: Any, plans: list[np.ndarray]
) -> dict[str, Any]:
    """Execute plans the way an environment step does and judge them with its checker."""
    world = sc.build_world(case.task)
    trajectories = execute_plans(world, plans)
    outcome = check(
        sc, case.task, problem.formula, plans, trajectories, world.contacts, with_states=False
    )
    return {
        "sim_success": bool(outcome.success),
        "sim_robustness": float(outcome.robustness),
        "sim_violations": [v for per in outcome.violations for v in per][:5],
    }


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per scenario: problems, solved, verified in simulation, median/p95 time, mean rho."""
    out = []
    for name in dict.fromkeys(r["scenario"] for r in rows):
        rs = [r for r in rows if r["scenario"] == name]
        times = [r["solve_time"] for r in rs]
        rhos = [r["robustness"] for r in rs if r["solved"]]
        out.append(
            {
                "scenario": name,
                "problems": len(rs),
                "solved": sum(r["solved"] for r in rs),
                "verified_in_sim": sum(bool(r["sim_success"]) for r in rs),
                "median_s": statistics.median(times) if times else math.nan,
                "p95_s": _percentile(times, 95),
                "max_s": max(times) if times else math.nan,
                "mean_robustness": statistics.fmean(rhos) if rhos else math.nan,
            }
        )
    return out


def format_table(summary: list[dict[str, Any]]) -> str:
    head = (
        f"{'scenario':<15} {'problems':>8} {'solved':>7} {'in sim':>7} "
        f"{'median s':>9} {'p95 s':>7} {'max s':>7} {'mean rho':>9}"
    )
    lines = [head, "-" * len(head)]
    for s in summary:
        lines.append(
            f"{s['scenario']:<15} {s['problems']:>8} {s['solved']:>7} {s['verified_in_sim']:>7} "
            f"{s['median_s']:>9.3f} {s['p95_s']:>7.3f} {s['max_s']:>7.3f} "
            f"{s['mean_robustness']:>9.3f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table, write the rows (``--json``)."""
    if preload_plugins(argv, "autotamp bench planner") is None:
        return 2
    parser = bench_parser("autotamp bench planner", __doc__)
    add_plugin_option(parser)
    parser.add_argument(
        "--scenario",
        action="append",
        choices=scenario_names(),
        help="scenario to run (repeatable; default: all)",
    )
    parser.add_argument(
        "--cases",
        type=int,
        default=5,
        help="start draws per instance; with the dataset: distinct cases per scenario, "
        "0 for all [5]",
    )
    parser.add_argument(
        "--source",
        choices=("auto", "dataset", "reference", "random", "rewrites", "recurrences", "depot"),
        default="auto",
        help="dataset cases (auto: when the dataset exists), reference problems, random "
        "satisfiable problems (--cases of them), rewrites of the dataset's reference "
        "formulas (on --cases distinct problems per scenario) or recurring visits mixed "
        "with other goals (--cases problems, judged by rtamt where installed) or depots "
        "(each robot that picks up must reach a drop-off; --cases layouts) [auto]",
    )
    parser.add_argument(
        "--formula",
        help="plan this formula (infix) on every case instead of its reference formula "
        "(the executed plan is judged against it)",
    )
    parser.add_argument("--timeout", type=float, default=30.0, help="planner budget, s [30]")
    parser.add_argument("--seed", type=int, default=0, help="draws and planner seed [0]")
    parser.add_argument(
        "--json",
        default="runs/bench_planner.json",
        help="where to write the rows ('-' for stdout, '' for none)",
    )
    parser.add_argument("--no-sim", action="store_true", help="skip executing the plans")
    parser.add_argument(
        "--polish", action="store_true", help="run the NLP on every seed (planner polish=True)"
    )
    parser.add_argument("--quiet", action="store_true", help="no per-problem lines")
    parser.add_argument(
        "--scale",
        action="store_true",
        help="the scale curves instead: planner time against map size, robots and task "
        "length on generated mazes and depots (--cases seeds per point, default 2)",
    )
    args = parser.parse_args(argv)
    if args.scale:
        return _report(run_scale(args, []), args)
    if args.cases < 0 or (args.cases == 0 and args.source == "reference"):
        parser.error("--cases must be at least 1 (0 = all dataset cases)")
    names = args.scenario or list(scenario_names("fixed"))
    runs = {
        "random": run_random,
        "rewrites": run_rewrites,
        "recurrences": run_recurrences,
        "depot": run_depot,
    }
    if args.source in runs:
        return _report(runs[args.source](args, names), args)
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for name in names:
        for case in reference_cases(name, args.cases, args.seed, args.source):
            if args.formula:
                case = replace(case, formula=args.formula, label=f"{case.label}*")
            row = run_case(
                case,
                timeout=args.timeout,
                seed=args.seed,
                simulate=not args.no_sim,
                polish=args.polish,
            )
            rows.append(row)
            if not args.quiet:
                print(
                    f"{row['scenario']:<15} {row['instance']:<12} draw {row['draw']:<3} "
                    f"{row['task']:<8} {row['status']:<10} "
                    f"sim={'ok' if row['sim_success'] else '--'} "
                    f"{row['solve_time']:7.3f}s rho={row['robustness']:.3f} {row['mechanism']}",
                    flush=True,
                )
    summary = summarize(rows)
    print(format_table(summary))
    print(
        f"total {time.perf_counter() - t0:.1f} s on {platform.machine()} / "
        f"{platform.python_implementation()} {platform.python_version()}"
    )
    return _write({"summary": summary, "rows": rows, "args": vars(args)}, args.json)


def _write(payload: dict[str, Any], where: str) -> int:
    if where == "-":
        json.dump(payload, sys.stdout, indent=1, default=float)
    elif where:
        Path(where).parent.mkdir(parents=True, exist_ok=True)
        with open(where, "w", encoding="utf-8") as fh:
            json.dump(payload, fh, indent=1, default=float)
        print(f"rows written to {where}")
    return 0


# --- formulas of any shape: random satisfiable problems and rewrites of the references ---


def contract(timeout: float) -> float:
    """The longest a ``solve`` call may take: ``timeout + max(1 s, 10%)``."""
    return timeout + max(1.0, 0.1 * timeout)


def solve_row(
    problem: Any,
    timeout: float,
    seed: int,
    options: dict | None = None,
    *,
    keep: list | None = None,
    **labels: Any,
) -> dict[str, Any]:
    """Solve one problem; a JSON-able row with ``labels``, the outcome and the timing (the
    result itself appended to ``keep`` where given)."""
    t0 = time.perf_counter()
    result = STLPlanner(seed=seed, timeout=timeout, **(options or {})).solve(problem)
    wall = time.perf_counter() - t0
    if keep is not None:
        keep.append(result)
    return {
        **labels,
        "agents": problem.n_agents,
        "formula": str(problem.formula),
        "status": result.status,
        "solved": result.solved,
        "robustness": result.robustness,
        "solve_time": wall,
        "over_contract": wall > contract(timeout),
        "mechanism": result.mechanism,
        "message": result.message,
    }


def grouped(rows: list[dict[str, Any]], key: str) -> list[dict[str, Any]]:
    """Per value of ``key``: problems, solved (share), median / p95 / max time, overruns."""
    out = []
    for value in sorted({r[key] for r in rows}, key=str):
        rs = [r for r in rows if r[key] == value]
        times = [r["solve_time"] for r in rs]
        out.append(
            {
                key: value,
                "problems": len(rs),
                "solved": sum(r["solved"] for r in rs),
                "rate": sum(r["solved"] for r in rs) / len(rs),
                "median_s": statistics.median(times),
                "p95_s": _percentile(times, 95),
                "max_s": max(times),
                "over_contract": sum(r["over_contract"] for r in rs),
            }
        )
    return out


def format_groups(groups: list[dict[str, Any]], key: str) -> str:
    head = (
        f"{key:<18} {'problems':>8} {'solved':>7} {'rate':>7} {'median s':>9} "
        f"{'p95 s':>7} {'max s':>7} {'>contract':>9}"
    )
    lines = [head, "-" * len(head)]
    for g in groups:
        lines.append(
            f"{g[key]!s:<18} {g['problems']:>8} {g['solved']:>7} {100 * g['rate']:>6.1f}% "
            f"{g['median_s']:>9.3f} {g['p95_s']:>7.3f} {g['max_s']:>7.3f} {g['over_contract']:>9}"
        )
    return "\n".join(lines)


def _progress(row: dict[str, Any], quiet: bool, *labels: str) -> None:
    if not quiet:
        head = " ".join(f"{row[k]!s:<12}" for k in labels)
        print(
            f"{head} {row['status']:<8} {row['solve_time']:7.3f}s {row['mechanism']:<28} "
            f"{row['formula'][:90]}",
            flush=True,
        )


def run_random(args: argparse.Namespace, names: list[str]) -> tuple[list[dict], dict]:
    """``--cases`` (default 500 when 5 is left) random satisfiable problems, solved."""
    count = 500 if args.cases in (0, 5) else args.cases
    rows = []
    for k, g in enumerate(generate(count, args.seed)):
        row = solve_row(
            g.problem,
            args.timeout,
            args.seed,
            index=k,
            world=g.world,
            op_class=g.op_class,
            depth=g.depth,
            robots="single" if g.problem.n_agents == 1 else "multi",
        )
        rows.append(row)
        _progress(row, args.quiet, "op_class", "depth", "world")
    for r in rows:
        r["map"] = r["world"].split("/")[0]
    tables = {key: grouped(rows, key) for key in ("op_class", "depth", "robots", "map")}
    tables["all"] = grouped([{**r, "all": "all"} for r in rows], "all")
    return rows, tables


def run_recurrences(args: argparse.Namespace, names: list[str]) -> tuple[list[dict], dict]:
    """``--cases`` (default 60 when 5 is left) problems with recurring visits, solved; a
    plan counts as solved when the planner verified it and rtamt (where installed) agrees."""
    from autotamp.bench.recurring_problems import generate, rtamt_robustness
    from planners.planning import STLPlanner

    count = 60 if args.cases in (0, 5) else args.cases
    rows = []
    for k, g in enumerate(generate(count, args.seed)):
        t0 = time.perf_counter()
        result = STLPlanner(seed=args.seed, timeout=args.timeout).solve(g.problem)
        wall = time.perf_counter() - t0
        judged = rtamt_robustness(g.problem, result.waypoints) if result.waypoints else False
        row = {
            "index": k,
            "world": g.world,
            "map": g.world.split("/")[0],
            "shape": g.shape,
            "goals": "+".join(g.goals) or "-",
            "robots": g.problem.n_agents,
            "formula": str(g.problem.formula),
            "status": result.status,
            "verified": result.solved,
            "rtamt": judged,
            "solved": result.solved and judged is not False,
            "robustness": result.robustness,
            "solve_time": wall,
            "over_contract": wall > contract(args.timeout),
            "mechanism": result.mechanism,
            "message": result.message,
        }
        rows.append(row)
        _progress(row, args.quiet, "shape", "robots", "map")
    tables = {key: grouped(rows, key) for key in ("shape", "robots", "map")}
    tables["all"] = grouped([{**r, "all": "all"} for r in rows], "all")
    return rows, tables


def run_depot(args: argparse.Namespace, names: list[str]) -> tuple[list[dict], dict]:
    """``--cases`` (default 40 when 5 is left) depot layouts, 2-8 robots and 4-12 pickups;
    each row also has the pickups per robot and the makespan against a balanced split."""
    from autotamp.bench.depot_problems import generate, pickups_per_robot

    count = 40 if args.cases in (0, 5) else args.cases
    rows = []
    for k, d in enumerate(generate(count, args.seed)):
        kept: list = []
        row = solve_row(
            d.problem,
            args.timeout,
            args.seed,
            keep=kept,
            index=k,
            robots=d.robots,
            pickups=d.pickups,
        )
        result = kept[0]
        split = pickups_per_robot(d.problem, result)
        row.update(
            size=f"{d.robots}x{d.pickups}",
            split=split,
            most=max(split, default=0),
            balanced=math.ceil(d.pickups / d.robots),
            makespan=result.duration if result.solved else math.nan,
        )
        rows.append(row)
        if not args.quiet:
            print(
                f"{row['size']:<6} {row['status']:<8} {row['solve_time']:7.3f}s "
                f"split={split} makespan={row['makespan']:.1f} {row['mechanism']}",
                flush=True,
            )
    tables = {key: grouped(rows, key) for key in ("robots", "pickups")}
    tables["all"] = grouped([{**r, "all": "all"} for r in rows], "all")
    solved = [r for r in rows if r["solved"]]
    if solved:
        even = sum(r["most"] <= r["balanced"] for r in solved)
        print(f"\nsolved depots whose busiest robot has the balanced share: {even}/{len(solved)}")
    return rows, tables


def run_rewrites(args: argparse.Namespace, names: list[str]) -> tuple[list[dict], dict]:
    """Each reference problem (``--cases`` per scenario) with its formula and every rewrite."""
    rows = []
    for name in names:
        sc = autotamp_envs.get_scenario(name)
        for case in reference_cases(name, args.cases, args.seed, "auto"):
            problem = sc.planning_problem(case.formula, case.task)
            variants = {"reference": problem.formula, **rewrites(problem.formula, problem.horizon)}
            for kind, formula in variants.items():
                row = solve_row(
                    problem.replace(formula=formula),
                    args.timeout,
                    args.seed,
                    scenario=name,
                    case=f"{case.instance}/{case.label}/{case.draw}",
                    kind=kind,
                )
                rows.append(row)
                _progress(row, args.quiet, "scenario", "kind")
    tables = {key: grouped(rows, key) for key in ("kind", "scenario")}
    return rows, tables


def run_scale(args: argparse.Namespace, names: list[str]) -> tuple[list[dict], dict]:
    """The scale curves (``autotamp.bench.scale_worlds.CURVES``): planner time against map
    size, robots and task length, on ``--cases`` seeds of generated mazes and depots.
    Plans are not executed (no environment has these maps) and have no waypoint limit."""
    from autotamp.bench.scale_worlds import CURVES, generate

    cases = 2 if args.cases == 5 else max(args.cases, 1)
    rows = []
    for curve, points in CURVES.items():
        for size, robots, tasks in points:
            for family in ("maze", "depot"):
                for k in range(cases):
                    world = generate(family, size, robots, tasks, args.seed + k)
                    row = solve_row(
                        world.problem,
                        args.timeout,
                        args.seed,
                        {"max_waypoints": None},
                        curve=curve,
                        point=f"s{size:02d} r{robots:02d} t{tasks:02d}",
                        family=family,
                        walls=world.walls,
                        size=size,
                    )
                    rows.append(row)
                    _progress(row, args.quiet, "curve", "point", "family", "walls")
    tables = {}
    for curve in CURVES:  # points: map size (cells per side or shelf rows), robots, tasks
        tables[curve] = grouped(
            [{**r, curve: r["point"]} for r in rows if r["curve"] == curve], curve
        )
    tables["family"] = grouped(rows, "family")
    return rows, tables


def _report(result: tuple[list[dict], dict], args: argparse.Namespace) -> int:
    rows, tables = result
    for key, groups in tables.items():
        print()
        print(format_groups(groups, key))
    print(
        f"\ntimeout {args.timeout:g} s (contract {contract(args.timeout):g} s); "
        f"{platform.machine()} / {platform.python_implementation()} {platform.python_version()}"
    )
    return _write({"tables": tables, "rows": rows, "args": vars(args)}, args.json)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
