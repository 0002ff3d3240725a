"""The ``autotamp`` command line.

Each subcommand imports what it needs only when it runs (the imports inside
the functions below are deliberate): the methods, the scenarios and CasADi
take about 1 s to import, which ``autotamp --help`` (about 0.5 s without
them, measured with ``time python -m autotamp --help``) and ``autotamp stl
check`` do not need; and a missing optional extra only affects the command
using it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Callable, Sequence
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from autotamp.eval.arguments import add_eval_arguments, attach_dash_values
from autotamp.plugins import add_plugin_option, plugin_names, preload_plugins

BENCHMARKS = {
    "planner": (
        "autotamp.bench.planner_speed",
        "the STL planner on each scenario's reference tasks",
    ),
    "env": ("autotamp.bench.env_speed", "simulation speed of the environments"),
    "limits": ("autotamp.bench.limits", "the planner's time and memory on very large problems"),
    "report": ("autotamp.bench.report_speed", "time to write the report site of a run"),
    "stl": (
        "autotamp.bench.robustness_speed",
        "STL robustness offline and online against baselines",
    ),
}


def _stl_check(args: argparse.Namespace) -> int:
    from planners.stl import as_formula, check_syntax, parse, parse_preorder, to_infix, to_preorder

    regions = None
    if args.regions:
        regions = [name.strip() for name in args.regions.split(",") if name.strip()]
    problems = check_syntax(args.formula, regions, n_agents=args.agents, form=args.form)
    if problems:
        print(f"{len(problems)} problem{'s' if len(problems) > 1 else ''}:")
        for problem in problems:
            print(f"  - {problem.message}")
        return 1
    read = {"auto": as_formula, "infix": parse, "preorder": parse_preorder}[args.form]
    formula = read(args.formula)
    print(f"infix:     {to_infix(formula)}")
    print(f"pre-order: {to_preorder(formula)}")
    return 0


class _Parser(argparse.ArgumentParser):
    """A parser whose epilog may be computed only when its help is shown.

    ``eval --help`` lists the registered methods and scenarios; importing the
    registries for every command would slow down all of them.
    """

    def __init__(self, *args: Any, epilog_source: Callable[[], str] | None = None, **kw: Any):
        super().__init__(*args, **kw)
        self.epilog_source = epilog_source

    def format_help(self) -> str:
        if self.epilog_source is not None:
            self.epilog = self.epilog_source()
        return super().format_help()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="autotamp",
        description="AutoTAMP benchmark: environments, STL planner and LLM planning methods.",
    )
    parser.add_argument("--version", action="version", version=_version())
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    stl = commands.add_parser("stl", help="the STL language")
    stl.set_defaults(run=lambda _args: _usage(stl))
    stl_commands = stl.add_subparsers(dest="stl_command", metavar="STL_COMMAND")
    check = stl_commands.add_parser(
        "check",
        help="check a formula's syntax; print its problems or both text forms",
        description="Exit status: 0 when the formula is fine, 1 when it has problems.",
    )
    check.add_argument(
        "formula",
        help='infix text, e.g. "F[0,10] enter(Kitchen) & G !enter(LivingRoom)", '
        "or a pre-order list, e.g. \"['and', 'finally', 'enter(a)', 'enter(b)']\"",
    )
    check.add_argument("--regions", help="comma-separated region names to check against")
    check.add_argument("--agents", type=int, help="number of agents, to check agent indices")
    check.add_argument("--form", choices=("auto", "infix", "preorder"), default="auto")
    check.set_defaults(run=_stl_check)

    evaluate = commands.add_parser(
        "eval",
        help="run methods on dataset cases and print the paper's tables",
        description="Runs every (method, case) pair, in parallel, resumably: rerun the same "
        "command to continue. Without --llm only the oracle (no LLM) can run. Writes "
        "OUT/results.jsonl, OUT/episodes/, the tables and the report site OUT/index.html.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog_source=_choices_text,
    )
    add_eval_arguments(evaluate)
    evaluate.set_defaults(run=_eval)

    report = commands.add_parser(
        "report",
        help="the tables and the report site of a run, or several runs compared",
        description="With one directory: writes its tables and DIR/index.html (a page per "
        "pair). With several: also writes each run's site and, in --out, one page comparing "
        "them (success rates side by side, head to head, the cases where they disagree).",
    )
    report.add_argument("directories", nargs="+", metavar="DIR", help="--out directories of runs")
    report.add_argument(
        "--out",
        default="runs/compare",
        help="where the comparison of several runs goes (default: %(default)s)",
    )
    report.add_argument(
        "--no-pictures", action="store_true", help="skip drawing the episodes' pictures"
    )
    add_plugin_option(report)
    report.set_defaults(run=_report)

    dataset = commands.add_parser("dataset", help="the benchmark's test cases")
    dataset.add_argument("args", nargs=argparse.REMAINDER, help="--case ID to show one case")
    dataset.set_defaults(run=_dataset)

    bench = commands.add_parser("bench", help="benchmarks that print measured figures")
    bench.add_argument("benchmark", choices=sorted(BENCHMARKS), help="which benchmark")
    bench.add_argument("args", nargs=argparse.REMAINDER, help="its own options (see --help)")
    bench.set_defaults(run=_bench)
    return parser


def _choices_text() -> str:
    from autotamp.eval.command import choices_text

    return choices_text()


def _eval(args: argparse.Namespace) -> int:
    from autotamp.eval.command import run_eval

    return run_eval(args)


def _report(args: argparse.Namespace) -> int:
    from autotamp.eval.command import run_report

    return run_report(
        args.directories,
        out=args.out,
        pictures=not args.no_pictures,
        plugins=plugin_names(args.plugin),
    )


def _version() -> str:
    try:
        return f"autotamp {version('autotamp')}"
    except PackageNotFoundError:  # run from a checkout that is not installed
        return "autotamp (not installed)"


def _dataset(args: argparse.Namespace) -> int:
    from autotamp.dataset_command import main as dataset_main

    return int(dataset_main(args.args) or 0)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _bench(args: argparse.Namespace) -> int:
    module_name, _ = BENCHMARKS[args.benchmark]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        print(f"autotamp bench {args.benchmark}: not available ({error})", file=sys.stderr)
        return 2
    return int(module.main(args.args) or 0)


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return _main(argv)
    except BrokenPipeError:
        # The reader went away (``autotamp dataset --ids | head``): not an error of ours.
        # Point stdout at /dev/null so the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # as a shell reports a process ended by SIGPIPE


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["dataset"]:  # its own options, e.g. --case ID, go straight through
        from autotamp.dataset_command import main as dataset_main

        return int(dataset_main(argv[1:]) or 0)
    # A plugin's scenarios belong in ``eval --help``'s list: import it before the help is built.
    if preload_plugins(argv, "autotamp") is None:
        return 2
    parser = build_parser()
    args = parser.parse_args(attach_dash_values(argv))
    if not hasattr(args, "run"):
        return _usage(parser)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
