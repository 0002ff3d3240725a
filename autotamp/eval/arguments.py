"""The options of ``autotamp eval``, apart from the run itself.

The command line builds its parser from this module for every command, even
``autotamp --help``, so it imports nothing heavy: the methods, the scenarios
and the run live in :mod:`autotamp.eval.command`, imported when ``eval`` runs.
"""

from __future__ import annotations

import argparse
import os

from autotamp.eval.runner import ERROR_STREAK
from autotamp.plugins import add_plugin_option

#: The arguments that decide what a row means: a resumed run must repeat them.
RESULT_ARGUMENTS = (
    "method",
    "scenario",
    "cases",
    "llm",
    "seed",
    "planner_timeout",
    "planner_expansions",
    "case_timeout",
)


class UsageError(Exception):
    """A bad argument: reported in one line, exit status 2."""


def add_eval_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``autotamp eval`` (checked later, by ``build_jobs``)."""
    parser.add_argument(
        "--method",
        default="oracle",
        help="method(s), comma-separated; listed below (default: %(default)s)",
    )
    parser.add_argument(
        "--scenario",
        default="all",
        help="scenario(s), comma-separated, or 'all'; listed below (default: %(default)s)",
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
        "--planner-expansions",
        type=int,
        default=None,
        metavar="N",
        help="a work budget for the planner: its search evaluates at most N states per pass "
        "and its NLP stops on iteration counts, never on the clock, so results do not depend "
        "on the machine's speed or load (--planner-timeout then only stops a call that "
        "overruns it; default: time-driven)",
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
    add_plugin_option(parser)


def split_list(text: str) -> list[str]:
    """The items of a comma-separated option value."""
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
