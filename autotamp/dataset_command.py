"""``autotamp dataset``: the benchmark's cases (counts, one case, ids), their build and sweep."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from autotamp.plugins import add_plugin_option, preload_plugins
from autotamp_envs import dataset, scenario_class, scenario_names
from autotamp_envs.dataset.build import build

PROG = "autotamp dataset"


def _table() -> str:
    rows = [("scenario", "cases", "time limits (s)")]
    for name in scenario_names():
        cases = dataset.load(name)
        limits = [c.time_limit for c in cases if c.time_limit is not None]
        text = "none" if not limits else f"{min(limits):g} to {max(limits):g}"
        rows.append((name, str(len(cases)), text))
    shared = [", ".join(m) for m in dataset.groups().values() if len(m) > 1]
    note = "distinct cases" + (f" ({'; '.join(shared)} share theirs)" if shared else "")
    rows.append(("total", str(dataset.total()), note))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b:>{w1}}  {c}".rstrip() for a, b, c in rows)


def build_parser() -> argparse.ArgumentParser:
    """The options (``--scenario`` lists the registered names: load plugins first)."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="The benchmark's test cases (docs/dataset.md). Without options: the "
        "number of cases per scenario.",
    )
    parser.add_argument(
        "--case", metavar="ID", help="show one case (an id, e.g. Wall/i1/t01/p01/s1)"
    )
    parser.add_argument(
        "--scenario",
        choices=scenario_names(),
        help="with --ids or --sweep: this scenario only; with --build: its group only "
        "(a scenario of your own: add --plugin MODULE)",
    )
    add_plugin_option(parser)
    parser.add_argument("--ids", action="store_true", help="list case ids (index and id)")
    parser.add_argument(
        "--build",
        action="store_true",
        help="regenerate data/dataset.json (draws and time limits; slow: plans every case); "
        "a plugin's scenario: its own file (--path, default its dataset_file)",
    )
    parser.add_argument("--path", help="--build: write here instead of the package's file")
    parser.add_argument(
        "--sweep",
        action="store_true",
        help="plan every case's reference STL and execute it in its environment (slow)",
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes for --build/--sweep")
    parser.add_argument(
        "--out", default="runs/sweep", help="--sweep: results directory (resumable)"
    )
    parser.add_argument(
        "--cache", help="--build: JSON-lines file of reference durations to reuse and extend"
    )
    parser.add_argument(
        "--limit", type=int, help="--sweep: at most this many cases per scenario (spread out)"
    )
    return parser


def _build(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """``--build``: the package's file, or one plugin group's own file."""
    plugins = [
        scenario_class(n).group()
        for n in ([args.scenario] if args.scenario else scenario_names())
        if not scenario_class(n).built_in()
    ]
    if plugins and not args.scenario:
        parser.error("--build of a plugin's cases needs --scenario NAME (and --path FILE)")
    path = args.path
    if plugins and path is None:
        cls = scenario_class(args.scenario)
        if cls.cases_path() is None:
            parser.error(f"--build --scenario {args.scenario}: say where with --path FILE")
        path = str(cls.cases_path())
    groups = [scenario_class(args.scenario).group()] if args.scenario else None
    build(jobs=args.jobs, cache=args.cache, path=path, groups=groups)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``autotamp dataset`` with ``argv``; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--"]:  # `autotamp dataset -- --case ID`
        argv = argv[1:]
    if preload_plugins(argv, PROG) is None:
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.build:
        return _build(parser, args)
    try:
        if args.sweep:
            # Imported here: the sweep loads the planner and CasADi, which listing cases does not.
            from autotamp.eval.sweep import sweep

            scenarios = [args.scenario] if args.scenario else list(scenario_names())
            return sweep(scenarios, jobs=args.jobs, out=args.out, limit=args.limit)
        if args.case:
            print(dataset.describe_case(dataset.get(args.case)))
            return 0
        if args.ids:
            for name in [args.scenario] if args.scenario else scenario_names():
                for c in dataset.load(name):
                    print(f"{c.index}\t{c.id}")
            return 0
        print(_table())
    except ValueError as error:  # an unknown case id, or cases that need building first
        print(f"{PROG}: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
