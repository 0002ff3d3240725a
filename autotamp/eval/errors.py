"""Errors of the infrastructure, told apart from results of the method.

A pair's row is either a *result* (the method succeeded or failed, including
planner timeouts and the per-case time limit, as the paper counts them) or an
*error*: the pair could not be run fairly because the LLM service was
unreachable or ran out of retries, a replay directory held no answer, the
disk refused a write, or the worker process died. An error row carries
``error_kind``; it is kept in the results file, left out of the success
tables (counted beside them) and retried by the next run of the command.
"""

from __future__ import annotations

from typing import Any

#: Kinds of infrastructure error, as written in a row's ``error_kind``.
ERROR_KINDS = ("llm", "replay_miss", "disk", "worker_crash")


def error_kind(error: BaseException) -> str | None:
    """The infrastructure kind of an exception raised by a pair, or None for the method's own."""
    # Imported here, not at the top: this module is on the path of every command's parser
    # (``autotamp --help``), and ``agents`` loads the methods and CasADi (~1 s).
    from agents.llm.client import LLMError, ReplayMissError

    if isinstance(error, ReplayMissError):
        return "replay_miss"
    if isinstance(error, LLMError):
        return "llm"
    if isinstance(error, OSError) and not isinstance(error, (ConnectionError, TimeoutError)):
        return "disk"
    return None


def is_error(row: dict[str, Any]) -> bool:
    """Whether a row records an infrastructure error rather than a result."""
    return row.get("error_kind") in ERROR_KINDS


def error_counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    """How many of ``rows`` are errors, per kind (kinds with none left out)."""
    counts: dict[str, int] = {}
    for row in rows:
        if is_error(row):
            counts[row["error_kind"]] = counts.get(row["error_kind"], 0) + 1
    return counts


def summary(counts: dict[str, int], total: int) -> str:
    """``3 of 40 pairs could not run (llm: 2, disk: 1)``: one line for the end of a run."""
    n = sum(counts.values())
    kinds = ", ".join(f"{kind}: {k}" for kind, k in sorted(counts.items()))
    return f"{n} of {total} pair{'s' if total != 1 else ''} could not run ({kinds})"
