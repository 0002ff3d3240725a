"""``autotamp bench limits``: the planner's time and memory contract on very large problems.

Each problem runs in a fresh process (so its peak resident memory is its
own) with ``STLPlanner(timeout=T)``; the benchmark prints the wall time of
``solve``, the bound ``T + max(1 s, 10% of T)``, the status and the peak
memory. The problems, on a grid of 0.8 m square regions 2 m apart:

- ``robots N``: N robots, each to reach its own region (``F enter(r_i, i)``);
- ``visit N``: one robot, N regions to visit (``F enter(r_i)`` conjuncts);
- ``avoid N``: one robot to the far corner, avoiding N regions (``G !enter(r_i)``).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from typing import Any

from planners import PlanningProblem, STLPlanner
from planners.stl import And, Enter, Finally, Globally, Not

PROBLEMS = (("robots", 50), ("visit", 150), ("avoid", 200), ("avoid", 1000))


def _conjunction(parts: list) -> Any:
    """A balanced conjunction: its depth grows with log N, not N."""
    if len(parts) == 1:
        return parts[0]
    mid = len(parts) // 2
    return And(_conjunction(parts[:mid]), _conjunction(parts[mid:]))


def large_problem(kind: str, n: int) -> Any:
    """One of the benchmark's planning problems (see the module docstring)."""
    if kind not in ("robots", "visit", "avoid") or n < 1:
        raise ValueError(f"unknown problem {kind!r} {n}; expected robots, visit or avoid, N >= 1")
    side = math.ceil(math.sqrt(n))
    size = 2.0 * side + 2
    regions = {
        f"r{i}": [2.0 * (i % side) + 1, 2.0 * (i % side) + 1.8, 2.0 * (i // side) + 1,
                  2.0 * (i // side) + 1.8]
        for i in range(n)
    }  # fmt: skip
    common = {"radius": 0.1, "vmax": 1.0, "workspace": [0, size, 0, size]}
    if kind == "robots":
        starts = [[0.5 + 2.0 * (i % side), 0.5 + 2.0 * (i // side)] for i in range(n)]
        formula = _conjunction([Finally(Enter(f"r{i}", i)) for i in range(n)])
        return PlanningProblem(formula, regions, starts, horizon=30.0, **common)
    if kind == "visit":
        formula = _conjunction([Finally(Enter(f"r{i}")) for i in range(n)])
        return PlanningProblem(formula, regions, [[0.2, 0.2]], horizon=2000.0, **common)
    regions["goal"] = [size - 1.0, size - 0.2, size - 1.0, size - 0.2]
    avoid = [Globally(Not(Enter(f"r{i}"))) for i in range(n)]
    formula = _conjunction([Finally(Enter("goal")), *avoid])
    return PlanningProblem(formula, regions, [[0.2, 0.2]], horizon=200.0, **common)


def measure(kind: str, n: int, timeout: float) -> dict[str, Any]:
    """Solves one problem in this process; its figures (peak memory: this process's)."""
    problem = large_problem(kind, n)
    start = time.perf_counter()
    result = STLPlanner(timeout=timeout).solve(problem)
    wall = time.perf_counter() - start
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {
        "problem": f"{kind} {n}",
        "timeout_s": timeout,
        "bound_s": timeout + max(1.0, 0.1 * timeout),
        "wall_s": wall,
        "status": result.status,
        "robustness": result.robustness,
        "peak_rss_mb": peak_kib / 1024,
        "message": result.message[:100],
    }


def measure_in_child(kind: str, n: int, timeout: float) -> dict[str, Any]:
    """``measure`` in a fresh interpreter, so the peak memory is the problem's alone."""
    code = (
        "import json, sys; from autotamp.bench.limits import measure; "
        f"print(json.dumps(measure({kind!r}, {n}, {timeout})))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout * 10 + 120
    )
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"{kind} {n} failed: {tail}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="autotamp bench limits", description=__doc__)
    parser.add_argument("--timeout", type=float, default=5.0, help="planner timeout (s)")
    parser.add_argument(
        "--problem", action="append", help="KIND:N, e.g. avoid:1000 (default: the four above)"
    )
    args = parser.parse_args(argv)
    chosen = PROBLEMS
    if args.problem:
        try:
            chosen = tuple((k, int(n)) for k, _, n in (p.partition(":") for p in args.problem))
        except ValueError:
            parser.error("--problem takes KIND:N, e.g. avoid:1000")
    print(f"{'problem':<12} {'wall s':>7} {'bound s':>8} {'status':<9} {'peak MB':>8}  message")
    for kind, n in chosen:
        row = measure_in_child(kind, n, args.timeout)
        print(
            f"{row['problem']:<12} {row['wall_s']:7.2f} {row['bound_s']:8.2f} "
            f"{row['status']:<9} {row['peak_rss_mb']:8.0f}  {row['message']}",
            flush=True,
        )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
