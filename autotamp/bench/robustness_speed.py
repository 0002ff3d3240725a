"""``autotamp bench stl``: how fast STL robustness is, offline and online.

For every trajectory length N (``--sizes``) and window of w samples
(``--windows``, only w < N) it times, on a random walk sampled every 0.1 s,

* the project's offline monitor (``planners.stl.robustness_signal``: input
  checks, predicates and the robustness at every sample) on ``F[0,w]``,
  ``G[0,w]``, ``!enter(B) U[0,w] enter(A)`` and the nested
  ``G[0,w] (enter(A) -> F[0,w] enter(B))``;
* a plain-numpy baseline written here: the van Herk / Gil-Werman sliding min
  of the predicate signal over w samples (no input checks, fixed window);
* rtamt's discrete-time monitor (when installed) in a child process, given
  ``--rtamt-limit`` seconds (60) before it is stopped;

and the online monitor's cost per sample over a stream of ``--online-samples``
(100,000) samples fed one at a time: the mean over the first and the last 10%
of the stream. Each offline figure is the best of ``--repeats`` runs (3).
Prints a Markdown table (the one docs/robustness.md records), with the commit
and the machine; ``--json PATH`` also writes the rows.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import subprocess
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planners.stl import OnlineMonitor, parse, robustness_signal

DT = 0.1
REGIONS = {"A": [0.0, 1.0, 0.0, 1.0], "B": [1.5, 3.0, 0.0, 1.0]}
KINDS = ("F", "G", "U", "nested")


def formula_text(kind: str, w: int) -> str:
    """The benchmark formula of one kind for a window of w samples (w * DT seconds)."""
    b = f"{w * DT:.10g}"
    return {
        "F": f"F[0,{b}] enter(A)",
        "G": f"G[0,{b}] enter(A)",
        "U": f"!enter(B) U[0,{b}] enter(A)",
        "nested": f"G[0,{b}] (enter(A) -> F[0,{b}] enter(B))",
    }[kind]


def trajectory(n: int, seed: int = 0) -> np.ndarray:
    """A random walk over both regions, ``(n, 3)`` rows of ``(x, y, t)``."""
    rng = np.random.default_rng(seed)
    xy = np.cumsum(rng.normal(scale=0.05, size=(n, 2)), axis=0)
    xy = 1.5 + 1.5 * np.sin(xy)  # stays in [0, 3] x [0, 3]
    return np.column_stack([xy, np.arange(n) * DT])


def sliding_min(v: np.ndarray, w: int) -> np.ndarray:
    """Baseline: min of v over [k, k + w) (clipped at the end), van Herk / Gil-Werman."""
    n = len(v)
    nb = -(-n // w)
    pad = np.full((nb + 1) * w, np.inf)
    pad[:n] = v
    blocks = pad.reshape(nb + 1, w)
    prefix = np.minimum.accumulate(blocks, axis=1).ravel()
    suffix = np.minimum.accumulate(blocks[:, ::-1], axis=1)[:, ::-1].ravel()
    k = np.arange(n)
    return np.minimum(suffix[k], prefix[k + w - 1])


def enter_margin(traj: np.ndarray, box: Sequence[float]) -> np.ndarray:
    x, y = traj[:, 0], traj[:, 1]
    x0, x1, y0, y1 = box
    return np.minimum(np.minimum(x - x0, x1 - x), np.minimum(y - y0, y1 - y))


def best_of(repeats: int, fn: Callable[..., Any], *args: Any) -> float:
    """Shortest wall time of ``fn(*args)`` over ``repeats`` runs."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def rtamt_text(kind: str, w: int) -> str:
    """The same formula for rtamt: a box is four half-planes on x0, y0."""

    def box(name: str) -> str:
        x0, x1, y0, y1 = REGIONS[name]
        return f"((x0 >= {x0}) and (x0 <= {x1}) and (y0 >= {y0}) and (y0 <= {y1}))"

    iv = f"[0:{w * DT:.10g}]"
    return {
        "F": f"eventually{iv}{box('A')}",
        "G": f"always{iv}{box('A')}",
        "U": f"(not {box('B')}) until{iv} {box('A')}",
        "nested": f"always{iv}({box('A')} implies (eventually{iv}{box('B')}))",
    }[kind]


def _rtamt_child(kind: str, w: int, n: int, queue: Any) -> None:
    import rtamt

    traj = trajectory(n)
    spec = rtamt.StlDiscreteTimeSpecification()
    spec.declare_var("x0", "float")
    spec.declare_var("y0", "float")
    spec.set_sampling_period(DT, "s", 0.1)
    spec.spec = rtamt_text(kind, w)
    spec.parse()
    data = {"time": traj[:, 2].tolist(), "x0": traj[:, 0].tolist(), "y0": traj[:, 1].tolist()}
    t0 = time.perf_counter()
    out = spec.evaluate(data)
    queue.put((time.perf_counter() - t0, float(out[0][1])))


def time_rtamt(kind: str, w: int, n: int, limit: float) -> tuple[float | None, float | None]:
    """(seconds, value at t=0) of rtamt, or (None, None) when absent or over the limit."""
    try:
        import rtamt  # noqa: F401
    except ImportError:
        return None, None
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_rtamt_child, args=(kind, w, n, queue))
    proc.start()
    proc.join(limit)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return None, None
    return queue.get() if not queue.empty() else (None, None)


def online_cost(text: str, n: int) -> tuple[float, float]:
    """Mean seconds per one-sample update over the first and the last 10% of n samples."""
    traj = trajectory(n)
    mon = OnlineMonitor(text, REGIONS)
    costs = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        mon.update(traj[i : i + 1])
        costs[i] = time.perf_counter() - t0
    tenth = max(1, n // 10)
    return float(costs[:tenth].mean()), float(costs[-tenth:].mean())


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    return f"{platform.system()} {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        )
        dirty = subprocess.run(["git", "status", "--porcelain"], capture_output=True, text=True)
        return out.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for n in args.sizes:
        traj = trajectory(n)
        margin = enter_margin(traj, REGIONS["A"])
        for w in (w for w in args.windows if w < n):
            base = best_of(args.repeats, sliding_min, margin, w + 1)
            for kind in args.kinds:
                text = formula_text(kind, w)
                f = parse(text)
                ours = best_of(args.repeats, robustness_signal, f, traj, REGIONS)
                row = {"n": n, "window": w, "kind": kind, "formula": text}
                row.update(ours_s=ours, baseline_s=base, ratio=ours / base)
                if args.rtamt and n <= args.rtamt_max:
                    sec, value = time_rtamt(kind, w, n, args.rtamt_limit)
                    row["rtamt_s"] = sec
                    if value is not None:
                        mine = float(robustness_signal(f, traj, REGIONS)[0])
                        row["rtamt_agrees"] = abs(value - mine) <= 1e-9
                rows.append(row)
                print(_line(row), flush=True)
    for kind in args.kinds if args.online_samples else ():
        text = formula_text(kind, args.online_window)
        first, last = online_cost(text, args.online_samples)
        row = {"online": True, "kind": kind, "formula": text, "n": args.online_samples}
        row.update(first_s=first, last_s=last, ratio=last / first)
        rows.append(row)
        print(_line(row), flush=True)
    return rows


def _line(row: dict[str, Any]) -> str:
    if row.get("online"):
        return (
            f"| online | {row['formula']} | {row['n']:,} | {row['first_s'] * 1e6:.1f} us | "
            f"{row['last_s'] * 1e6:.1f} us | last/first {row['ratio']:.2f} |"
        )
    rt = row.get("rtamt_s", "n/a")
    if rt is None:
        rt = "over limit / absent"
    elif isinstance(rt, float):
        rt = f"{rt * 1e3:.0f} ms" + ("" if row.get("rtamt_agrees", True) else " (DIFFERS)")
    return (
        f"| {row['kind']} | {row['n']:,} | {row['window']:,} | {row['ours_s'] * 1e3:.2f} ms | "
        f"{row['baseline_s'] * 1e3:.2f} ms | {row['ratio']:.2f} | {rt} |"
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="autotamp bench stl", description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000, 1_000_000])
    p.add_argument("--windows", type=int, nargs="+", default=[10, 100, 1_000, 10_000, 100_000])
    p.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--no-rtamt", dest="rtamt", action="store_false", help="skip rtamt")
    p.add_argument("--rtamt-limit", type=float, default=60.0, help="seconds per rtamt run")
    p.add_argument("--rtamt-max", type=int, default=100_000, help="largest N given to rtamt")
    p.add_argument("--online-samples", type=int, default=100_000, help="0 skips the online part")
    p.add_argument("--online-window", type=int, default=100, help="window (samples) online")
    p.add_argument("--json", type=Path, help="also write the rows here")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    print(f"commit {commit()}; {machine()}")
    print("| kind | N | window | planners.stl | numpy sliding min | ratio | rtamt |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    rows = run(args)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


__all__ = ["formula_text", "main", "sliding_min", "trajectory"]
