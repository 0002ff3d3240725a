"""Reading what an LLM wrote, by the response conventions every prompt states.

- Translators: the formula is on the last line that starts with ``STL:``
  (infix, or the paper's pre-order list, which may run over several lines).
- Task planners: the last line that starts with ``PLAN:`` holds comma-separated
  region names; with several agents, one ``PLAN <agent>:`` line per agent.
- End-to-end planners: lines of three numbers ``x, y, t``; with several agents,
  one block per agent headed by the agent's name and a colon.

Prose, code fences, Markdown emphasis and extra whitespace around these are
tolerated. On failure each reader raises :class:`ResponseParseError` whose
message says what was expected, ready to be sent back in a re-prompt.
"""

from __future__ import annotations

import re

import numpy as np

from planners.stl import Formula, as_formula, check_syntax
from planners.stl.parser import Regions

# Every pattern here is unambiguous (no two quantifiers can share a character), so
# matching takes linear time whatever an answer holds: an LLM's text is untrusted input.
_NUMBER = r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"


class ResponseParseError(ValueError):
    """The answer holds nothing of the expected form; the message says what was expected.

    ``source`` is the text that was read as the answer (e.g. the formula after
    ``STL:``) when there was one; ``problems`` the individual messages.
    """

    def __init__(self, message: str, *, source: str | None = None, problems=None):
        super().__init__(message)
        self.source = source
        self.problems = list(problems) if problems else [message]


def _clean_lines(text: str) -> list[str]:
    """Lines without code-fence markers, Markdown emphasis or bullet marks around a label."""
    lines = []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("```"):
            continue
        # Quote marks, headings and bullets ("- ", "* "), but not a minus sign: "-1.2, 0, 0".
        unmarked = re.sub(r"^(?:[>#]+\s*|[-*+]\s+)+", "", stripped)
        lines.append(unmarked.replace("**", "").replace("__", "").replace("`", ""))
    return lines


def _labelled(text: str, label: str) -> list[tuple[int, str, str]]:
    """``(line index, suffix, value)`` of every line starting ``LABEL:`` or ``LABEL suffix:``."""
    pattern = re.compile(rf"{label}\b([^:\n]*):(.*)\Z", re.IGNORECASE)
    found = []
    for i, line in enumerate(_clean_lines(text)):
        m = pattern.match(line)
        if m:
            found.append((i, m.group(1).strip(), m.group(2).strip()))
    return found


def _balanced_from(lines: list[str], index: int, first: str) -> str:
    """A bracketed list that starts on ``first`` and may continue on the following lines."""
    text = first
    depth = text.count("[") - text.count("]")
    j = index + 1
    while depth > 0 and j < len(lines):
        text += " " + lines[j]
        depth += lines[j].count("[") - lines[j].count("]")
        j += 1
    return text


def extract_stl(
    text: str, regions: Regions = None, *, n_agents: int | None = None
) -> tuple[Formula, str]:
    """The formula on the last ``STL:`` line, and the text it was read from.

    Raises :class:`ResponseParseError` with the syntax checker's problems when
    the formula is malformed, so a syntax-correction loop can quote them.
    """
    if not isinstance(text, str) or not text.strip():
        raise ResponseParseError("the answer is empty; end it with a line 'STL: <formula>'")
    found = _labelled(text, "STL")
    if not found:
        raise ResponseParseError(
            "no line starts with 'STL:'; end the answer with a line 'STL: <formula>'"
        )
    index, _, value = found[-1]
    lines = _clean_lines(text)
    value = _balanced_from(lines, index, value).strip().rstrip(".").strip()
    if not value:
        raise ResponseParseError("the 'STL:' line is empty; write the formula after 'STL:'")
    problems = check_syntax(value, regions, n_agents=n_agents)
    if problems:
        detail = "; ".join(p.message for p in problems)
        raise ResponseParseError(
            f"the STL formula {value[:300]!r} has problems: {detail}",
            source=value,
            problems=[p.message for p in problems],
        )
    return as_formula(value), value


def extract_lifting(text: str) -> tuple[dict[str, Formula], str]:
    """NL2TL stage 1: the ``prop_k: enter(R)`` lines and the final ``LIFTED:`` sentence."""
    if not isinstance(text, str) or not text.strip():
        raise ResponseParseError("the answer is empty; list 'prop_k: enter(R)' lines, then LIFTED:")
    lifted = _labelled(text, "LIFTED")
    if not lifted:
        raise ResponseParseError("no line starts with 'LIFTED:'; end with 'LIFTED: <sentence>'")
    sentence = lifted[-1][2]
    props: dict[str, Formula] = {}
    for line in _clean_lines(text):
        m = re.match(r"(prop_?[0-9]+)\s*[:=]\s*(.+)\Z", line, re.IGNORECASE)
        if not m:
            continue
        name, value = m.group(1), m.group(2).strip().strip("'\"").rstrip(".;,")
        problems = check_syntax(value, form="infix")
        if problems:
            raise ResponseParseError(
                f"'{name}: {value}' is not a predicate: {problems[0].message}", source=value
            )
        props[name] = as_formula(value)
    if not props:
        raise ResponseParseError("no 'prop_k: enter(R)' lines found before LIFTED:")
    return props, sentence


def extract_ratings(text: str, n: int) -> list[float]:
    """SayCan: one ``k: p`` line per numbered candidate (1..n); missing ones rate 0."""
    if not isinstance(text, str):
        raise ResponseParseError("the answer is not text")
    ratings = [0.0] * n
    found = 0
    for line in _clean_lines(text):
        m = re.match(rf"([0-9]+)\s*[:.)]\s*({_NUMBER})\s*\Z", line)
        if m and 1 <= int(m.group(1)) <= n:
            ratings[int(m.group(1)) - 1] = min(1.0, max(0.0, float(m.group(2))))
            found += 1
    if not found:
        raise ResponseParseError(f"no ratings found; write one line 'k: p' for k = 1..{n}")
    return ratings


_REGION_ITEM_RE = re.compile(r"^(?:enter\s*\(\s*)?([A-Za-z_][A-Za-z0-9_]*)\s*\)?$")


def _plan_items(value: str, regions: Regions, where: str) -> list[str]:
    items = [p.strip().strip("'\"[]() ").strip() for p in value.split(",")]
    items = [p for p in items if p]
    if not items:
        raise ResponseParseError(f"the {where} line is empty; list region names after it")
    names = []
    for item in items:
        m = _REGION_ITEM_RE.match(item)
        if not m:
            raise ResponseParseError(f"'{item}' in the {where} line is not a region name")
        names.append(m.group(1))
    if regions is not None:
        known = sorted(set(regions))
        unknown = [n for n in dict.fromkeys(names) if n not in known]
        if unknown:
            raise ResponseParseError(
                f"unknown region(s) {', '.join(unknown)} in the {where} line; "
                f"use only: {', '.join(known)}"
            )
    return names


def extract_plan(
    text: str, regions: Regions = None, agents: list[str] | None = None
) -> dict[str, list[str]]:
    """Region sequences per agent from ``PLAN:`` lines (the last one per agent counts).

    With ``agents`` None or a single agent, the last ``PLAN:`` line (with or
    without the agent's name) is that agent's plan.
    """
    if not isinstance(text, str) or not text.strip():
        raise ResponseParseError("the answer is empty; end it with a line 'PLAN: region, region'")
    names = agents or ["agent_0"]
    found = _labelled(text, "PLAN")
    if not found:
        raise ResponseParseError(
            "no line starts with 'PLAN:'; end the answer with 'PLAN: region1, region2, ...'"
        )
    if len(names) == 1:
        _, _, value = found[-1]
        return {names[0]: _plan_items(value, regions, "'PLAN:'")}
    plans: dict[str, list[str]] = {}
    for _, who, value in found:
        if who in names:
            plans[who] = _plan_items(value, regions, f"'PLAN {who}:'")
    missing = [n for n in names if n not in plans]
    if missing:
        raise ResponseParseError(
            f"no plan for {', '.join(missing)}; write one line per agent, "
            f"e.g. 'PLAN {names[0]}: region1, region2'"
        )
    return plans


_SEP = r"(?:\s*,\s*|\s+)"
_TRIPLE_LINE_RE = re.compile(
    rf"[\[(]?\s*({_NUMBER}){_SEP}({_NUMBER}){_SEP}({_NUMBER})(?:\s*[\])])?\s*,?\Z"
)
_TRIPLE_RE = re.compile(rf"[\[(]\s*({_NUMBER})\s*,\s*({_NUMBER})\s*,\s*({_NUMBER})\s*[\])]")


_WAYPOINTS_LABEL = re.compile(r"\s*waypoints\s*:\s*", re.IGNORECASE)


def _triples(line: str) -> list[tuple[float, float, float]]:
    m = _TRIPLE_LINE_RE.match(line)
    if m:
        return [tuple(float(v) for v in m.groups())]
    return [tuple(float(v) for v in t.groups()) for t in _TRIPLE_RE.finditer(line)]


def extract_waypoints(text: str, agents: list[str] | None = None) -> dict[str, np.ndarray]:
    """Timed waypoints ``(x, y, t)`` per agent from an end-to-end planning answer.

    A waypoint is a line of three numbers (``x, y, t``, bracketed or not) or a
    bracketed triple inside a line. Where the answer has a line ``Waypoints:``,
    only the lines after the last one are read, so the reasoning before it may
    hold any numbers. With several agents, a line ``<agent>:`` starts that
    agent's block. Shape and timing are the environment's to check: this only
    reads numbers.
    """
    if not isinstance(text, str) or not text.strip():
        raise ResponseParseError("the answer is empty; write one waypoint 'x, y, t' per line")
    names = agents or ["agent_0"]
    rows: dict[str, list[tuple[float, float, float]]] = {n: [] for n in names}
    current: str | None = names[0] if len(names) == 1 else None
    header = re.compile(r"^(\S+?)\s*:\s*(.*)$")
    lines = _clean_lines(text)
    marks = [i for i, line in enumerate(lines) if _WAYPOINTS_LABEL.fullmatch(line)]
    if marks:
        lines = lines[marks[-1] + 1 :]
    for line in lines:
        m = header.match(line)
        if m and m.group(1) in rows:
            current, line = m.group(1), m.group(2)
        if current is not None:
            rows[current].extend(_triples(line))
    missing = [n for n in names if not rows[n]]
    if missing:
        if len(names) == 1:
            raise ResponseParseError(
                "no waypoints found; write one waypoint per line as three numbers 'x, y, t'"
            )
        raise ResponseParseError(
            f"no waypoints found for {', '.join(missing)}; start each agent's block with a "
            f"line '<agent>:' (e.g. '{names[0]}:') followed by lines 'x, y, t'"
        )
    return {n: np.array(rows[n], dtype=float) for n in names}


__all__ = [
    "ResponseParseError",
    "extract_lifting",
    "extract_plan",
    "extract_ratings",
    "extract_stl",
    "extract_waypoints",
]
