"""``autotamp eval`` and ``autotamp report``: the benchmark as one command.

Every argument is checked before any work starts, and a bad one ends the
command with a one-line message and exit status 2. The run writes
``OUT/results.jsonl`` (one line per finished pair), ``OUT/episodes/`` (each
pair's trajectories and full trace) and, at the end, the tables.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

JOB_FUNCTION = "agents.eval.pair:run_pair"


class UsageError(Exception):
    """A bad argument: reported in one line, exit status 2."""


def add_eval_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--method", default="oracle", help="method(s), comma-separated")
    parser.add_argument("--scenario", default="all", help="scenario(s), comma-separated, or 'all'")
    parser.add_argument(
        "--cases", help="cases of each scenario: a slice (0:20, ::10) or ids (3,8,13)"
    )
    parser.add_argument(
        "--llm",
        help="anthropic:MODEL, openai:URL#MODEL, replay:DIR, scripted:FILE, "
        "human (answers typed at the terminal; --workers 1), files:DIR (answers as files)",
    )
    parser.add_argument("--cache", help="record every LLM answer in this directory (replayable)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--backend", choices=("local", "ray"), default="local")
    parser.add_argument("--ray-address", help="a running Ray cluster (default: start a local one)")
    parser.add_argument("--out", default="runs/eval", help="results directory (resumable)")
    parser.add_argument(
        "--case-timeout", type=float, default=5400.0, help="seconds per pair (paper: 90 min)"
    )
    parser.add_argument("--planner-timeout", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-pictures", action="store_true", help="skip the HTML pictures")
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="import this module first (and in every worker): it may register scenarios "
        "of its own with autotamp_envs.register_scenario (repeatable)",
    )


def _split(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def build_jobs(args: argparse.Namespace) -> tuple[list[dict[str, Any]], str | None]:
    """The (method, case) jobs the arguments ask for, or a UsageError naming the problem."""
    from agents import METHODS
    from agents.eval.slices import select
    from agents.llm.spec import is_interactive
    from autotamp_envs import scenario_names

    plugins = [m for arg in args.plugin for m in _split(arg)]
    try:
        load_plugins(plugins)
    except ImportError as error:
        raise UsageError(f"--plugin: {error}") from None
    known = scenario_names()
    methods = _split(args.method)
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise UsageError(
            f"unknown method {unknown[0] if unknown else '(none)'!r}; known: {', '.join(METHODS)}"
        )
    scenarios = list(known) if args.scenario == "all" else _split(args.scenario)
    bad = [s for s in scenarios if s not in known]
    if bad or not scenarios:
        raise UsageError(
            f"unknown scenario {bad[0] if bad else '(none)'!r}; known: {', '.join(known)} or 'all'"
        )
    if args.workers < 1:
        raise UsageError(f"--workers must be at least 1, not {args.workers}")
    if args.case_timeout <= 0:
        raise UsageError("--case-timeout must be positive")
    model = None
    if args.llm:
        model = _check_llm(args.llm, args.cache)
        if is_interactive(args.llm) and args.workers > 1:
            raise UsageError("--llm human answers one prompt at a time: add --workers 1")
    needing = [m for m in methods if METHODS[m].needs_llm]
    if needing and not args.llm:
        raise UsageError(
            f"method {needing[0]!r} needs an LLM: add --llm anthropic:MODEL (with "
            "ANTHROPIC_API_KEY set), openai:URL#MODEL, replay:DIR or scripted:FILE"
        )
    from autotamp_envs import dataset

    jobs = []
    for scenario in scenarios:
        cases = dataset.load(scenario)
        try:
            chosen = select(list(range(len(cases))), args.cases)
        except ValueError as error:
            raise UsageError(str(error)) from None
        for method in methods:
            uses_llm = METHODS[method].needs_llm
            for index in chosen:
                if METHODS[method].multi_agent is False and len(cases[index].starts) > 1:
                    continue  # single-agent methods are not run on multi-robot scenarios
                jobs.append(
                    {
                        "method": method,
                        "scenario": scenario,
                        "case": index,
                        "case_id": cases[index].id,
                        "model": model if uses_llm else None,
                        "llm": args.llm if uses_llm else None,
                        "cache": args.cache if uses_llm else None,
                        "out": args.out,
                        "seed": args.seed,
                        "planner_timeout": args.planner_timeout,
                        "plugins": plugins,
                    }
                )
    return jobs, model


def load_plugins(modules: list[str]) -> None:
    """Import each module (a plugin registers its scenarios at import)."""
    import importlib

    for name in modules:
        importlib.import_module(name)


def _check_llm(spec: str, cache: str | None) -> str:
    """Builds the client once here, so a bad spec or a missing key fails before any work."""
    from agents.llm import MissingAPIKeyError, make_client

    try:
        client = make_client(spec, cache_dir=cache)
    except MissingAPIKeyError as error:
        raise UsageError(str(error)) from None
    except (ValueError, ImportError) as error:
        raise UsageError(str(error)) from None
    return str(client.model)


def run_eval(args: argparse.Namespace) -> int:
    from agents.eval.progress import Progress
    from agents.eval.runner import execute
    from agents.eval.store import ResultStore

    try:
        jobs, _ = build_jobs(args)
    except UsageError as error:
        print(f"autotamp eval: {error}", file=sys.stderr)
        return 2
    if not jobs:
        print("autotamp eval: no pairs to run for these arguments", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "command.json").write_text(json.dumps({"argv": sys.argv[1:]}, indent=1))
    store = ResultStore(out / "results.jsonl")
    progress = Progress(len(jobs))
    try:
        execute(
            jobs,
            JOB_FUNCTION,
            store,
            workers=args.workers,
            timeout=args.case_timeout,
            backend=args.backend,
            ray_address=args.ray_address,
            progress=progress,
        )
    except ImportError as error:
        print(f"autotamp eval: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "\ninterrupted: finished pairs are saved; rerun the same command to resume",
            file=sys.stderr,
        )
        return 130
    print(write_report(out, pictures=not args.no_pictures))
    return 0


def write_report(out: Path, *, pictures: bool = True) -> str:
    from agents.eval.report import Report
    from agents.eval.store import ResultStore

    rows = list(ResultStore(out / "results.jsonl").rows())
    report = Report(rows)
    paths = report.write(out)
    if pictures:
        from agents.eval.pictures import write_html

        paths["html"] = write_html(out, rows)
    listing = ", ".join(str(p) for p in paths.values())
    return f"{report.markdown()}\nWritten: {listing}"


def run_report(args: argparse.Namespace) -> int:
    out = Path(args.directory)
    if not (out / "results.jsonl").exists():
        print(f"autotamp report: no results.jsonl in {out}", file=sys.stderr)
        return 2
    print(write_report(out, pictures=not args.no_pictures))
    return 0
