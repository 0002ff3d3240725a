"""``autotamp eval`` and ``autotamp report``: the benchmark as one command.

Every argument is checked before any work starts, and a bad one ends the
command with a one-line message and exit status 2, as does an output
directory that another run holds or that an earlier run filled with other
arguments (unless ``--force``). The run writes ``OUT/results.jsonl`` (one line
per finished pair), ``OUT/episodes/`` (each pair's trajectories and full
trace), ``OUT/command.json`` (every run's arguments) and, at the end, the
tables. A run with pairs that could not run (infrastructure errors), or that
had to stop, ends with one line saying so and exit status 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from autotamp.eval.lock import DirectoryBusyError, RunLock
from autotamp.eval.pool import BackendError
from autotamp.eval.runner import ERROR_STREAK

JOB_FUNCTION = "autotamp.eval.pair:run_pair"
#: The arguments that decide what a row means: a resumed run must repeat them.
RESULT_ARGUMENTS = ("method", "scenario", "cases", "llm", "seed", "planner_timeout", "case_timeout")


class UsageError(Exception):
    """A bad argument: reported in one line, exit status 2."""


def add_eval_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--method",
        default="oracle",
        help="method(s), comma-separated; listed below (default: %(default)s)",
    )
    parser.add_argument(
        "--scenario",
        default="all",
        help="scenario(s), comma-separated, or 'all' (the paper's tables); a procedural "
        "family's levels as FAMILY-L* (Maze-L*); listed below (default: %(default)s)",
    )
    parser.add_argument(
        "--cases",
        metavar="SELECTION",
        help="cases of each scenario: a slice (0:20, ::10, -5:), indices (3,8,13) or case "
        "ids (Wall/i1/t01/p01/s1), mixed freely in a list (default: every case)",
    )
    parser.add_argument(
        "--llm",
        metavar="SPEC",
        help="anthropic:MODEL, openai:URL#MODEL, replay:DIR[#MODEL], scripted:FILE, "
        "human (answers typed at the terminal; --workers 1), files:DIR (answers as files)",
    )
    parser.add_argument("--cache", help="record every LLM answer in this directory (replayable)")
    parser.add_argument(
        "--llm-retries",
        type=int,
        help="retries of a failed LLM request, with exponential backoff (default: 6)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="pairs run in parallel (default: the machine's cores, %(default)s here)",
    )
    parser.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local processes or Ray tasks (default: %(default)s)",
    )
    parser.add_argument("--ray-address", help="a running Ray cluster (default: start a local one)")
    parser.add_argument(
        "--out", default="runs/eval", help="results directory, resumable (default: %(default)s)"
    )
    parser.add_argument(
        "--case-timeout",
        type=float,
        default=5400.0,
        metavar="SEC",
        help="seconds per pair before it is stopped and failed (default: %(default)g, the "
        "paper's 90 minutes)",
    )
    parser.add_argument(
        "--planner-timeout",
        type=float,
        default=30.0,
        metavar="SEC",
        help="seconds per planner call (default: %(default)g)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the methods and of the episodes' resets (default: %(default)s)",
    )
    parser.add_argument(
        "--progress-every",
        type=float,
        default=30.0,
        metavar="SEC",
        help="when the output is not a terminal (a log), a progress line every SEC seconds "
        "(default: %(default)g)",
    )
    parser.add_argument(
        "--no-pictures", action="store_true", help="skip drawing the episodes for the report site"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="resume into --out even though its earlier run used other arguments",
    )
    parser.add_argument(
        "--max-error-streak",
        type=int,
        default=ERROR_STREAK,
        help="stop after this many pairs in a row could not run (0: never stop)",
    )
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


#: Options whose value may start with a dash (``--cases -5:``).
DASH_VALUES = ("--cases",)


def attach_dash_values(argv: list[str]) -> list[str]:
    """``--cases -5:`` as ``--cases=-5:``: argparse would take ``-5:`` for an option."""
    out: list[str] = []
    k = 0
    while k < len(argv):
        value = argv[k + 1] if k + 1 < len(argv) else ""
        if argv[k] in DASH_VALUES and value.startswith("-") and not value.startswith("--"):
            out.append(f"{argv[k]}={value}")
            k += 2
            continue
        out.append(argv[k])
        k += 1
    return out


def choices_text() -> str:
    """The methods and scenarios ``eval`` knows, for its help (read from the registries)."""
    from agents import METHODS
    from autotamp_envs import scenario_class, scenario_names

    lines = ["methods:"]
    for name, cls in METHODS.items():
        notes = [cls.family]
        if not cls.needs_llm:
            notes.append("no LLM")
        if cls.multi_agent is False:
            notes.append("single-robot")
        lines.append(f"  {name:18s}{cls.label or name:32s} {', '.join(notes)}")
    lines.append("scenarios:")
    for name in scenario_names():
        cls = scenario_class(name)
        robots = f"{cls.n_agents} robot{'s' if cls.n_agents > 1 else ''}"
        constraint = f", {cls.constraint}" if cls.constraint else ""
        lines.append(f"  {name:18s}{robots}{constraint}")
    return "\n".join(lines)


def _levels(name: str, known: tuple[str, ...]) -> list[str]:
    """``Maze-L*`` -> every level of the family, in order; any other name as it is."""
    if name.endswith("-L*"):
        return [n for n in known if n.startswith(name[:-1]) and n[len(name) - 1 :].isdigit()]
    return [name]


def build_jobs(args: argparse.Namespace) -> tuple[list[dict[str, Any]], str | None]:
    """The (method, case) jobs the arguments ask for, or a UsageError naming the problem."""
    from agents import METHODS
    from agents.llm.spec_string import is_interactive
    from autotamp.eval.slices import case_ids, select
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
    # "all": the paper's tables (procedural levels are named, or a family as "<Family>-L*")
    scenarios = list(scenario_names("fixed")) if args.scenario == "all" else _split(args.scenario)
    scenarios = [n for s in scenarios for n in _levels(s, known)]
    bad = [s for s in scenarios if s not in known]
    if bad or not scenarios:
        raise UsageError(
            f"unknown scenario {bad[0] if bad else '(none)'!r}; known: {', '.join(known)} or 'all'"
        )
    if args.workers < 1:
        raise UsageError(f"--workers must be at least 1, not {args.workers}")
    if args.case_timeout <= 0:
        raise UsageError("--case-timeout must be positive")
    if args.progress_every <= 0:
        raise UsageError(f"--progress-every must be positive, not {args.progress_every:g}")
    if args.llm_retries is not None and args.llm_retries < 0:
        raise UsageError(f"--llm-retries must be 0 or more, not {args.llm_retries}")
    if args.max_error_streak < 0:
        raise UsageError(f"--max-error-streak must be 0 or more, not {args.max_error_streak}")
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
    chosen_any = False
    found_ids: set[str] = set()
    skipped: dict[str, list[str]] = {}
    for scenario in scenarios:
        cases = dataset.load(scenario)
        ids = [case.id for case in cases]
        try:
            chosen = select(list(range(len(cases))), args.cases, ids)
        except ValueError as error:
            raise UsageError(f"--cases: {error}") from None
        chosen_any = chosen_any or bool(chosen)
        found_ids.update(ids[i] for i in chosen)
        for method in methods:
            uses_llm = METHODS[method].needs_llm
            several = any(len(cases[i].starts) > 1 for i in chosen)
            if METHODS[method].multi_agent is False and several:
                # Single-robot methods (as in the paper) are not run on multi-robot cases.
                skipped.setdefault(method, []).append(scenario)
                continue
            for index in chosen:
                jobs.append(
                    {
                        "method": method,
                        "scenario": scenario,
                        "case": index,
                        "case_id": cases[index].id,
                        "model": model if uses_llm else None,
                        "llm": args.llm if uses_llm else None,
                        "cache": args.cache if uses_llm else None,
                        "llm_retries": args.llm_retries if uses_llm else None,
                        "out": args.out,
                        "seed": args.seed,
                        "planner_timeout": args.planner_timeout,
                        "plugins": plugins,
                    }
                )
    missing = [i for i in case_ids(args.cases) if i not in found_ids]
    if missing:
        raise UsageError(
            f"--cases: no case {missing[0]!r} in {', '.join(scenarios)} "
            "(autotamp dataset --ids lists them)"
        )
    if not chosen_any:
        raise UsageError(f"--cases {args.cases!r} selects no case of {', '.join(scenarios)}")
    for method, where in skipped.items():
        note = f"{method} is single-robot: it does not run on {', '.join(where)} (several robots)"
        if not jobs:
            raise UsageError(note)
        print(f"autotamp eval: note: {note}", file=sys.stderr)
    return jobs, model


def load_plugins(modules: list[str]) -> None:
    """Import each module (a plugin registers its scenarios at import)."""
    import importlib

    for name in modules:
        importlib.import_module(name)


def _check_llm(spec: str, cache: str | None) -> str:
    """Builds the client once here, so a bad spec or a missing key fails before any work."""
    return str(_client(spec, cache).model)


def _client(spec: str, cache: str | None) -> Any:
    from agents.llm import LLMError, make_client

    try:
        return make_client(spec, cache_dir=cache)
    except (LLMError, ValueError, ImportError) as error:
        raise UsageError(str(error)) from None


def preflight(spec: str, cache: str | None) -> None:
    """One cheap request (or a look at the replay directory) before the first pair.

    A dead service then costs one failed call, not a run of retries per pair.
    Backends without a ``ping`` (scripted ones) are not checked.
    """
    ping = getattr(_client(spec, cache), "ping", None)
    if ping is not None:
        ping()


def run_eval(args: argparse.Namespace) -> int:
    try:
        jobs, _ = build_jobs(args)
    except UsageError as error:
        return _fail(error, 2)
    if not jobs:
        return _fail("no pairs to run for these arguments", 2)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = RunLock(out)
        lock.acquire()
    except DirectoryBusyError as error:
        return _fail(error, 2)
    except OSError as error:
        return _fail(f"cannot write to --out {str(out)!r}: {error.strerror or error}", 2)
    try:
        return _run_locked(args, jobs, out)
    finally:
        lock.release()


def _run_locked(args: argparse.Namespace, jobs: list[dict[str, Any]], out: Path) -> int:
    from agents.llm import LLMError
    from autotamp.eval.errors import error_counts, summary
    from autotamp.eval.progress_bar import Progress
    from autotamp.eval.runner import RunStopped, execute
    from autotamp.eval.store import ResultStore, row_key, settled

    try:
        record_command(out, args)
        store = ResultStore(out / "results.jsonl")
        done = store.done()
    except UsageError as error:
        return _fail(error, 2)
    except OSError as error:
        return _fail(f"cannot write to --out {str(out)!r}: {error.strerror or error}", 2)
    if args.llm and any(job["llm"] and row_key(job) not in done for job in jobs):
        try:
            preflight(args.llm, args.cache)
        except (LLMError, UsageError) as error:
            return _fail(f"the LLM backend {args.llm!r} does not answer, nothing run: {error}", 1)
    progress = Progress(len(jobs), every=args.progress_every)
    stopped = None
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
            error_streak=args.max_error_streak,
        )
    except (ImportError, BackendError) as error:
        return _fail(error, 2)
    except RunStopped as error:
        stopped = error
    except KeyboardInterrupt:
        print(
            "\ninterrupted: finished pairs are saved; rerun the same command to resume",
            file=sys.stderr,
        )
        return 130
    try:
        print(write_report(out, pictures=not args.no_pictures))
    except OSError as error:
        return _fail(f"cannot write the report into {str(out)!r}: {error}", 1)
    wanted = {row_key(job) for job in jobs}
    mine = [row for row in settled(store.rows()) if row_key(row) in wanted]
    counts = error_counts(mine)
    if stopped is not None or counts:
        line = summary(counts, len(jobs)) if counts else "the run stopped"
        if stopped is not None:
            line += f"; {stopped}"
        return _fail(f"{line}; rerun the same command to retry them", 1)
    return 0


def record_command(out: Path, args: argparse.Namespace) -> None:
    """Appends this run's arguments to ``OUT/command.json``; refuses other arguments.

    Resuming a directory with arguments that change what its rows mean would
    mix two experiments in one table, so it needs ``--force``.
    """
    path = out / "command.json"
    runs: list[dict[str, Any]] = []
    if path.exists():
        try:
            recorded = json.loads(path.read_text())
        except ValueError:
            recorded = None
        if not isinstance(recorded, dict):
            raise UsageError(f"{path} is not a run record; move it away to start afresh")
        runs = recorded.get("runs", [recorded] if "argv" in recorded else [])
    settings = {name: getattr(args, name) for name in RESULT_ARGUMENTS}
    earlier = next((r["settings"] for r in reversed(runs) if "settings" in r), None)
    if earlier is not None and earlier != settings and not args.force:
        changed = ", ".join(
            f"--{name.replace('_', '-')} {earlier.get(name)!r} -> {settings[name]!r}"
            for name in RESULT_ARGUMENTS
            if earlier.get(name) != settings[name]
        )
        raise UsageError(
            f"{out} holds a run with other arguments ({changed}); use another --out, "
            "or --force to add these pairs to it"
        )
    arguments = {k: v for k, v in vars(args).items() if k != "run" and _plain_json(v)}
    runs.append(
        {
            "settings": settings,
            "arguments": arguments,
            "argv": sys.argv[1:],
            "pid": os.getpid(),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
    )
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"runs": runs}, indent=1))
    os.replace(tmp, path)


def _plain_json(value: Any) -> bool:
    return value is None or isinstance(value, (str, int, float, bool))


def _fail(message: object, status: int) -> int:
    """One line on stderr, then the exit status."""
    print(f"autotamp eval: {message}", file=sys.stderr)
    return status


def write_report(out: Path, *, pictures: bool = True) -> str:
    from autotamp.eval.store import ResultStore
    from autotamp.eval.tables import Report

    rows = list(ResultStore(out / "results.jsonl").rows())
    report = Report(rows)
    paths = report.write(out)
    from autotamp.report.site import write_site

    paths["html"] = write_site(out, rows, pictures=pictures)
    listing = ", ".join(str(p) for p in paths.values())
    return f"{report.markdown()}\nWritten: {listing}"


def run_report(directories: list[str], *, out: str, pictures: bool = True) -> int:
    """``autotamp report DIR...``: one run's tables and site, or several runs compared."""
    from autotamp.report.compare import compare, write_comparison

    for directory in directories:
        if not (Path(directory) / "results.jsonl").exists():
            print(f"autotamp report: no results.jsonl in {directory}", file=sys.stderr)
            return 2
    for directory in directories:
        print(write_report(Path(directory), pictures=pictures))
    if len(directories) > 1:
        comparison = compare(directories)
        path = write_comparison(comparison, out)
        print(f"{comparison.markdown()}\nWritten: {path}")
    return 0
