"""Reading what an LLM wrote: STL formulas, sub-task sequences and timed waypoints.

LLM answers mix prose, code fences and the structure asked for. Each reader
here finds the structure, and on failure raises :class:`ResponseParseError`
whose message says what was expected, ready to be sent back in a re-prompt.
A reader never guesses: an answer with two different candidate formulas, say,
takes the last one (models put the final answer last) and records that in
the error only if none parses.
"""

from __future__ import annotations

import ast
import re

import numpy as np

from planners.stl import Formula, STLSyntaxError, as_formula, check_syntax
from planners.stl.parser import Problem, Regions


class ResponseParseError(ValueError):
    """The answer holds nothing of the expected form; the message says what was expected."""


_FENCE_RE = re.compile(r"```[A-Za-z0-9_-]*\n?(.*?)```", re.DOTALL)
_LIST_RE = re.compile(r"\[(?:[^\[\]]|\[[^\[\]]*\])*\]", re.DOTALL)
_LABEL_RE = re.compile(r"(?im)^\s*(?:final\s+)?(?:stl|answer|formula|output)\s*[:=]\s*(.+)$")


def _candidates(text: str) -> list[str]:
    """Places an answer may sit, most explicit first: labelled lines, fences, bracketed lists."""
    found: list[str] = []
    for m in _LABEL_RE.finditer(text):
        found.append(m.group(1).strip())
    for m in _FENCE_RE.finditer(text):
        found.append(m.group(1).strip())
    for m in _LIST_RE.finditer(text):
        if "'" in m.group() or '"' in m.group():
            found.append(m.group())
    return found


def extract_stl(
    text: str, regions: Regions = None, *, n_agents: int | None = None
) -> tuple[Formula, str]:
    """The formula an answer gives (pre-order list or infix), and the text it was read from.

    Candidates are tried last first; the first that parses wins. If none
    parses, the error carries the syntax problems of the most promising one
    so that a syntax-correction loop can quote them.
    """
    if not isinstance(text, str) or not text.strip():
        raise ResponseParseError("the answer is empty; write the STL formula")
    candidates = _candidates(text) or [text.strip()]
    best: tuple[str, list[Problem]] | None = None
    for candidate in reversed(candidates):
        candidate = candidate.strip().rstrip(".").strip()
        problems = check_syntax(candidate, regions, n_agents=n_agents)
        if not problems:
            return as_formula(candidate), candidate
        if best is None or len(problems) < len(best[1]):
            best = (candidate, problems)
    assert best is not None
    detail = "; ".join(p.message for p in best[1])
    raise ResponseParseError(f"the STL formula {best[0][:200]!r} has problems: {detail}")


def syntax_problems(
    text: str, regions: Regions = None, *, n_agents: int | None = None
) -> list[str]:
    """The checker's messages for an answer, empty when it holds a valid formula."""
    try:
        extract_stl(text, regions, n_agents=n_agents)
    except ResponseParseError as error:
        return [str(error)]
    return []


_SUBTASK_RE = re.compile(r"\benter\s*\(\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:,\s*(\d+)\s*)?\)")


def extract_subtasks(text: str, regions: Regions = None) -> list[tuple[str, int | None]]:
    """The ordered ``enter(R)`` sub-tasks of a task-planning answer, as (region, agent) pairs.

    ``not_enter`` items are not navigation goals and are skipped. Unknown regions
    are an error naming them, since the motion planner could not plan for them.
    """
    if not isinstance(text, str):
        raise ResponseParseError("the answer is not text")
    body = _candidates(text)
    source = body[-1] if body else text
    tasks = [
        (m.group(1), None if m.group(2) is None else int(m.group(2)))
        for m in _SUBTASK_RE.finditer(source)
        if not source[max(0, m.start() - 4) : m.start()].endswith("not_")
    ]
    if not tasks:
        raise ResponseParseError(
            "no sub-tasks found; answer with a list such as ['enter(room1)', 'enter(room2)']"
        )
    if regions is not None:
        known = set(regions)
        unknown = sorted({r for r, _ in tasks if r not in known})
        if unknown:
            raise ResponseParseError(
                f"unknown region(s) {', '.join(unknown)}; use only: {', '.join(sorted(known))}"
            )
    return tasks


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_TRIPLE_RE = re.compile(rf"[\[(]\s*({_NUMBER})\s*,\s*({_NUMBER})\s*,\s*({_NUMBER})\s*[\])]")


def extract_waypoints(text: str, agents: list[str] | None = None) -> dict[str, np.ndarray]:
    """Timed waypoints ``(x, y, t)`` per agent from an end-to-end planning answer.

    With one agent (``agents`` None or of length 1) every ``(x, y, t)`` triple of
    the answer is a waypoint, in order. With several, each agent's waypoints
    follow a line naming it (``robot_0: [(..), ..]``) or sit in a dict literal
    keyed by agent name. Shape and timing are checked by the environment, not
    here: this only reads numbers.
    """
    if not isinstance(text, str) or not text.strip():
        raise ResponseParseError("the answer is empty; write the waypoints as (x, y, t) triples")
    names = agents or ["agent_0"]
    if len(names) == 1:
        rows = [tuple(float(v) for v in m.groups()) for m in _TRIPLE_RE.finditer(text)]
        if not rows:
            raise ResponseParseError(
                "no waypoints found; write them as a list of (x, y, t) triples, "
                "e.g. [(0.1, 0.2, 0.0), (1.0, 0.5, 1.2)]"
            )
        return {names[0]: np.array(rows, dtype=float)}
    plans = _waypoints_by_dict(text, names) or _waypoints_by_label(text, names)
    missing = [n for n in names if n not in plans]
    if missing:
        raise ResponseParseError(
            f"no waypoints found for {', '.join(missing)}; give each agent its own line, "
            f"e.g. '{names[0]}: [(x, y, t), ...]'"
        )
    return plans


def _waypoints_by_dict(text: str, names: list[str]) -> dict[str, np.ndarray]:
    for m in re.finditer(r"\{.*\}", text, re.DOTALL):
        try:
            value = ast.literal_eval(m.group())
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            continue
        if isinstance(value, dict) and all(n in value for n in names):
            try:
                return {n: np.array(value[n], dtype=float).reshape(-1, 3) for n in names}
            except (TypeError, ValueError):
                continue
    return {}


def _waypoints_by_label(text: str, names: list[str]) -> dict[str, np.ndarray]:
    positions = sorted(
        (m.start(), name)
        for name in names
        for m in re.finditer(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", text)
    )
    plans: dict[str, np.ndarray] = {}
    for i, (start, name) in enumerate(positions):
        end = positions[i + 1][0] if i + 1 < len(positions) else len(text)
        rows = [tuple(float(v) for v in m.groups()) for m in _TRIPLE_RE.finditer(text, start, end)]
        if rows:
            plans[name] = np.array(rows, dtype=float)
    return plans


__all__ = [
    "ResponseParseError",
    "STLSyntaxError",
    "extract_stl",
    "extract_subtasks",
    "extract_waypoints",
    "syntax_problems",
]
