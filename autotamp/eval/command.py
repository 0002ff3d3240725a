"""``autotamp eval`` and ``autotamp report``: the benchmark as one command.

Every argument is checked before any work starts, and a bad one ends the
command with a one-line message and exit status 2, as does an output
directory that another run holds or that an earlier run filled with other
arguments (unless ``--force``). The run writes ``OUT/results.jsonl`` (one line
per finished pair), ``OUT/episodes/`` (each pair's trajectories and full
trace), ``OUT/command.json`` (every run's arguments) and, at the end, the
tables. A run with pairs that could not run (infrastructure errors), or that
had to stop, ends with one line saying so and exit status 1. ``command.json``
also records the digests of the code and of each scenario
(:mod:`autotamp.eval.identity`): resuming after either changed is refused the
same way. The options themselves are in :mod:`autotamp.eval.arguments`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from agents import METHODS
from agents.llm import LLMError, make_client
from agents.llm.spec_string import is_interactive
from autotamp.eval import run_folder
from autotamp.eval.arguments import RESULT_ARGUMENTS, UsageError, split_list
from autotamp.eval.errors import error_counts, summary
from autotamp.eval.identity import identity_changes, run_identity
from autotamp.eval.lock import DirectoryBusyError, RunLock
from autotamp.eval.pool import BackendError
from autotamp.eval.progress_bar import Progress
from autotamp.eval.runner import RunStopped, execute
from autotamp.eval.slices import case_ids, select
from autotamp.eval.store import ResultStore, row_key, settled
from autotamp.eval.tables import Report
from autotamp.plugins import plugin_names
from autotamp.report.compare import compare, write_comparison
from autotamp.report.site import write_site
from autotamp_envs import dataset, load_plugins, scenario_class, scenario_names

JOB_FUNCTION = "autotamp.eval.pair:run_pair"


def choices_text() -> str:
    """The methods and scenarios ``eval`` knows, for its help (read from the registries)."""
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
    plugins = plugin_names(args.plugin)
    try:
        load_plugins(plugins)
    except ImportError as error:
        raise UsageError(f"--plugin: {error}") from None
    known = scenario_names()
    methods = split_list(args.method)
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise UsageError(
            f"unknown method {unknown[0] if unknown else '(none)'!r}; known: {', '.join(METHODS)}"
        )
    # "all": the paper's tables (procedural levels are named, or a family as "<Family>-L*")
    scenarios = (
        list(scenario_names("fixed")) if args.scenario == "all" else split_list(args.scenario)
    )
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
    if args.planner_expansions is not None and args.planner_expansions <= 0:
        raise UsageError(
            f"--planner-expansions must be a positive number of states, not "
            f"{args.planner_expansions}"
        )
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
    jobs = []
    chosen_any = False
    found_ids: set[str] = set()
    skipped: dict[str, list[str]] = {}
    for scenario in scenarios:
        try:
            cases = dataset.load(scenario)
        except dataset.MissingCases as error:
            raise UsageError(str(error)) from None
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
                        "planner_expansions": args.planner_expansions,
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


def _check_llm(spec: str, cache: str | None) -> str:
    """Builds the client once here, so a bad spec or a missing key fails before any work."""
    return str(_client(spec, cache).model)


def _client(spec: str, cache: str | None) -> Any:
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
    try:
        record_command(out, args, list(dict.fromkeys(job["scenario"] for job in jobs)))
        store = ResultStore(run_folder.results_path(out))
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


def record_command(out: Path, args: argparse.Namespace, scenarios: list[str]) -> None:
    """Appends this run's arguments and identity to ``OUT/command.json``; refuses a change.

    Resuming a directory with arguments that change what its rows mean, or
    after the code or one of its scenarios changed, would mix two experiments
    in one table, so it needs ``--force``.
    """
    path = out / run_folder.COMMAND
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
    # a setting an earlier run did not record had its default (None) then
    if (
        earlier is not None
        and any(earlier.get(name) != settings[name] for name in RESULT_ARGUMENTS)
        and not args.force
    ):
        changed = ", ".join(
            f"--{name.replace('_', '-')} {earlier.get(name)!r} -> {settings[name]!r}"
            for name in RESULT_ARGUMENTS
            if earlier.get(name) != settings[name]
        )
        raise UsageError(
            f"{out} holds a run with other arguments ({changed}); use another --out, "
            "or --force to add these pairs to it"
        )
    identity = run_identity(scenarios)
    recorded_identity = next((r["identity"] for r in reversed(runs) if "identity" in r), None)
    changes = identity_changes(recorded_identity, identity) if recorded_identity else []
    if changes and not args.force:
        raise UsageError(
            f"{out} holds results of other code or scenarios ({'; '.join(changes)}); "
            "use another --out, or --force to add these pairs to it"
        )
    arguments = {k: v for k, v in vars(args).items() if k != "run" and _plain_json(v)}
    runs.append(
        {
            "settings": settings,
            "identity": identity,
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
    if isinstance(value, list):
        return all(_plain_json(v) for v in value)
    return value is None or isinstance(value, (str, int, float, bool))


def _fail(message: object, status: int) -> int:
    """One line on stderr, then the exit status."""
    print(f"autotamp eval: {message}", file=sys.stderr)
    return status


def write_report(out: Path, *, pictures: bool = True) -> str:
    rows = list(ResultStore(run_folder.results_path(out)).rows())
    from autotamp.eval.curves import curves_markdown

    report = Report(rows)
    paths = report.write(out)
    curves = curves_markdown(report)  # procedural levels: success against level, per family
    if curves:
        paths["markdown"].write_text(paths["markdown"].read_text() + "\n" + curves)
    paths["html"] = write_site(out, rows, pictures=pictures)
    listing = ", ".join(str(p) for p in paths.values())
    text = report.markdown() + ("\n" + curves if curves else "")
    return f"{text}\nWritten: {listing}"


def run_report(
    directories: list[str], *, out: str, pictures: bool = True, plugins: list[str] | None = None
) -> int:
    """``autotamp report DIR...``: one run's tables and site, or several runs compared.

    ``plugins`` are imported first, so the pictures of a plugin's scenarios can be drawn.
    """
    try:
        load_plugins(plugins or [])
    except ImportError as error:
        print(f"autotamp report: --plugin: {error}", file=sys.stderr)
        return 2
    for directory in directories:
        if not run_folder.has_results(directory):
            print(f"autotamp report: no {run_folder.RESULTS} in {directory}", file=sys.stderr)
            return 2
    for directory in directories:
        print(write_report(Path(directory), pictures=pictures))
    if len(directories) > 1:
        comparison = compare(directories)
        path = write_comparison(comparison, out)
        print(f"{comparison.markdown()}\nWritten: {path}")
    return 0
