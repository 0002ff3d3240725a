"""``autotamp bench procgen``: the procedural levels: generation time, witnesses, the oracle.

Per level of every family (or ``--family``): the time to generate a case
(fresh, median and max over ``--gen-cases`` dataset seeds, one core), the
witness plan's duration and waypoints, the time limit, and, over
``--cases`` dataset cases spread evenly (0: skipped), the oracle's success
(the planner on the reference formula, judged by the env) with its Wilson
interval and the planner's median time (``--planner-margin`` changes the
planner's clearance, a diagnostic). ``--pictures DIR`` draws each
level's case 0 with its witness (SVG). ``--check-witnesses`` instead runs
every case's witness of every level through the env and its checker and
exits 1 if any is refused; ``--digests`` prints every level's dataset digest.
"""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Sequence
from typing import Any


def _levels(family: str | None) -> list[str]:
    from autotamp_envs.procgen import FAMILIES, levels

    names = [family] if family else list(FAMILIES)
    return [lv for f in names for lv in levels(f)]


def generation(name: str, n: int) -> dict[str, Any]:
    """Generation times (s) of ``n`` dataset cases from scratch, and their witnesses."""
    from autotamp_envs.procgen import generate
    from autotamp_envs.registry import get_scenario

    sc = get_scenario(name)
    times, durations, waypoints, limits = [], [], [], []
    for i in range(n):
        t0 = time.perf_counter()
        case = generate(sc.family, sc.knobs, sc.case_seed(i))
        times.append(time.perf_counter() - t0)
        durations.append(case.witness_duration)
        waypoints.append(case.witness_waypoints)
        limits.append(case.time_limit)
    return {
        "gen_median_s": statistics.median(times),
        "gen_max_s": max(times),
        "witness_s": statistics.median(durations),
        "witness_waypoints": statistics.median(waypoints),
        "limit_s": statistics.median(limits),
        "walls": len(sc.case(0).obstacles),
    }


def oracle(name: str, n: int, timeout: float, margin: float | None = None) -> dict[str, Any]:
    """The oracle on ``n`` evenly spread cases: successes, planner times, why it failed.

    ``margin``: the planner's clearance beyond the radius (``None``: its default, what
    ``autotamp eval`` uses).
    """
    from agents import make_agent
    from agents.episode import make_env, run_episode
    from autotamp.eval.slices import spread
    from planners import STLPlanner

    if margin is None:
        agent = make_agent("oracle", planner_timeout=timeout)
    else:
        agent = make_agent("oracle", planner=STLPlanner(seed=0, timeout=timeout, margin=margin))
    env = make_env(name, agent)
    ok, times, failures = 0, [], []
    for index in spread(len(env.scenario.instances), n):
        t0 = time.perf_counter()
        out = run_episode(agent, env, case=index)
        times.append(time.perf_counter() - t0)
        if out["success"]:
            ok += 1
        else:
            why = [v for vs in out["violations"].values() for v in vs][:1] or out["task_failures"][
                :1
            ]
            failures.append(f"case {index}: {why[0] if why else 'failed'}"[:160])
    return {"ok": ok, "n": len(times), "plan_median_s": statistics.median(times),
            "failures": failures}  # fmt: skip


def check_witnesses(names: Sequence[str]) -> int:
    """Every case's witness of every level through the env; the number refused."""
    from autotamp_envs.procgen.witness import check_witness
    from autotamp_envs.registry import get_scenario

    refused = 0
    for name in names:
        sc = get_scenario(name)
        bad = []
        t0 = time.perf_counter()
        for i in range(sc.cases):
            outcome = check_witness(sc, i)
            if not outcome.success:
                bad.append((i, outcome.violations, outcome.task_failures))
        refused += len(bad)
        print(f"{name:14s} {sc.cases - len(bad):3d}/{sc.cases} witnesses accepted "
              f"({time.perf_counter() - t0:.1f} s)", flush=True)  # fmt: skip
        for item in bad:
            print(f"  refused: case {item[0]}: {item[1]} {item[2]}")
    return refused


def pictures(names: Sequence[str], folder: str) -> list[str]:
    """One SVG per level: dataset case 0's map with its witness plan (the docs' pictures)."""
    from pathlib import Path

    from autotamp.report.pictures import episode_svg
    from autotamp_envs import dataset
    from autotamp_envs.registry import get_scenario

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names:
        sc = get_scenario(name)
        case = dataset.load(name)[0]
        svg = episode_svg(sc, case.task, plans=list(sc.case(0).witness), stamps=False,
                          title=f"{name}, case 0, with its witness plan")  # fmt: skip
        path = out / f"procgen-{name}.svg"
        path.write_text(svg, encoding="utf-8")
        written.append(str(path))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    from autotamp.bench import bench_parser
    from autotamp.eval.tables import wilson_interval
    from autotamp_envs.procgen import FAMILIES

    parser = bench_parser("autotamp bench procgen", __doc__)
    parser.add_argument("--family", choices=sorted(FAMILIES), help="one family (default: all)")
    parser.add_argument("--levels", help="comma-separated level numbers (default: all)")
    parser.add_argument("--gen-cases", type=int, default=20, help="cases timed per level")
    parser.add_argument("--cases", type=int, default=10, help="oracle cases per level (0: none)")
    parser.add_argument("--timeout", type=float, default=30.0, help="planner timeout (s)")
    parser.add_argument(
        "--planner-margin",
        type=float,
        help="the planner's clearance beyond the robot's radius, m (default: the planner's "
        "own, 1%% of the workspace diagonal, as in autotamp eval)",
    )
    parser.add_argument(
        "--check-witnesses", action="store_true", help="check every case's witness instead"
    )
    parser.add_argument("--digests", action="store_true", help="print the dataset digests")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument(
        "--pictures", metavar="DIR", help="write each level's case 0 with its witness as SVG"
    )
    args = parser.parse_args(argv)
    names = _levels(args.family)
    if args.levels:
        wanted = {f"-L{k.strip()}" for k in args.levels.split(",")}
        names = [n for n in names if any(n.endswith(w) for w in wanted)]
    if args.digests:
        from autotamp_envs.procgen import digest

        print(json.dumps({n: digest(n) for n in names}, indent=1))
        return 0
    if args.pictures:
        print("\n".join(pictures(names, args.pictures)))
        return 0
    if args.check_witnesses:
        return 1 if check_witnesses(names) else 0
    head = (f"{'level':14s} {'gen med':>8s} {'gen max':>8s} {'witness':>8s} {'wayp':>5s} "
            f"{'limit':>7s} {'walls':>5s} {'oracle':>18s} {'plan med':>8s}")  # fmt: skip
    print(head)
    figures = {}
    for name in names:
        row = generation(name, args.gen_cases)
        text = (
            f"{name:14s} {row['gen_median_s']:8.3f} {row['gen_max_s']:8.3f} "
            f"{row['witness_s']:7.1f}s {row['witness_waypoints']:5.0f} {row['limit_s']:6.1f}s "
            f"{row['walls']:5d}"
        )
        if args.cases:
            o = oracle(name, args.cases, args.timeout, args.planner_margin)
            lo, hi = wilson_interval(o["ok"], o["n"])
            row.update(o)
            text += f" {o['ok']:3d}/{o['n']:<3d}[{lo:4.0%},{hi:4.0%}] {o['plan_median_s']:7.1f}s"
        print(text, flush=True)
        for f in row.get("failures", []):
            print(f"    {f}")
        figures[name] = row
    if args.json:
        with open(args.json, "w", encoding="utf-8") as sink:
            json.dump(figures, sink, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
