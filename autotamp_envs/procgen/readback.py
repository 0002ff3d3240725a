"""Reading a task back, from its English and from its formula, into the same atomic constructs.

Two independent decoders: :func:`constructs_of_instruction` parses the
phrasings of :data:`autotamp_envs.procgen.task.PHRASES` (resolving every
region phrase against the layout's regions, and refusing a phrase that picks
more or fewer regions than its wording says), and
:func:`constructs_of_formula` pattern-matches the parsed STL. A generated case
is consistent when both give the same multiset of constructs; the tests check
that on every family and level.

Atomic constructs (tuples; ``S`` = a frozenset of region names):
``("seq", ((kind, S, duration, within), ...))`` with kind ``"visit"`` or
``"stay"``; ``("avoid", S1)`` per avoided region; ``("until", S, S)``;
``("either", frozenset of two seqs)``; ``("ifthen", S, S)``;
``("guard", S_a, S_x, S_b)`` (the "between" rule) beside the ``seq`` of a and b.
Several robots: ``("robot", i, seq)`` (robot ``i`` does the sequence; "some robot
reaches S" is the plain one-step ``seq``), ``("respond", S_cond, S_then, within)``
and ``("recharge", S, within)`` (each robot), ``("joint", frozenset of (i, S), hold)``.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from functools import cache
from typing import Any

from autotamp_envs.procgen.task import PHRASES, plural
from autotamp_envs.scenario import Region
from planners.stl import (
    And,
    EachAgent,
    Enter,
    Finally,
    Globally,
    Implies,
    Not,
    NotEnter,
    Or,
    Until,
    parse,
)


class ReadbackError(ValueError):
    """An instruction (or formula) that does not read as the grammar's constructs."""


# --- from the instruction ---------------------------------------------------------------

_SLOT_REGION = "abcsx"
_SLOT_TIME = "dtw"


@cache
def _pattern(template: str) -> re.Pattern[str]:
    out = ""
    seen: set[str] = set()
    for piece in re.split(r"(\{[a-z]\})", template):
        if re.fullmatch(r"\{[a-z]\}", piece):
            name = piece[1]
            if name in seen:  # a slot said twice must say the same both times
                out += rf"(?P={name})"
            elif name in _SLOT_TIME:
                out += rf"(?P<{name}>[0-9]+(?:\.[0-9]+)?) s"
            elif name == "n":  # a robot, by its agent name
                out += r"agent_(?P<n>[0-9]+)"
            else:
                out += rf"(?P<{name}>.+?)"
            seen.add(name)
        else:
            out += re.escape(piece)
    return re.compile(out, re.IGNORECASE)


def _match(key: str, text: str) -> re.Match[str] | None:
    for template in PHRASES[key]:
        m = _pattern(template).fullmatch(text)
        if m:
            return m
    return None


def read_ref(phrase: str, regions: Sequence[Region], *, many_ok: bool) -> frozenset[str]:
    """The regions a phrase picks; ``ReadbackError`` if it picks none, or its number does
    not agree with its wording ("the X" = exactly one, "one of the X"/"any X" = several)."""
    names = {r.name for r in regions}
    if phrase in names:
        return frozenset([phrase])

    def pick(words: str, single: bool) -> frozenset[str]:
        found: set[str] = set()
        for r in regions:
            nouns = {
                f"{r.color} room" if single else f"{r.color} {plural('room')}",
                r.function if single else plural(r.function),
                f"{r.color} {r.function}" if single else f"{r.color} {plural(r.function)}",
            }
            if words in nouns:
                found.add(r.name)
        if not found:
            raise ReadbackError(f"{phrase!r} names no region")
        if single and len(found) != 1:
            raise ReadbackError(f"{phrase!r} is ambiguous: it fits {sorted(found)}")
        if not single and len(found) < 2:
            raise ReadbackError(f"{phrase!r} speaks of several regions but fits {sorted(found)}")
        return frozenset(found)

    for prefix, single in (("one of the ", False), ("any ", True), ("the ", True)):
        if phrase.startswith(prefix):
            words = phrase[len(prefix) :]
            if prefix == "any ":
                # "any blue room" / "any key": a singular noun with a plural meaning
                hits = {
                    r.name
                    for r in regions
                    if words in (f"{r.color} room", r.function, f"{r.color} {r.function}")
                }
                if len(hits) < 2:
                    raise ReadbackError(f"{phrase!r} speaks of several regions but fits {hits}")
                return frozenset(hits)
            if not many_ok and not single:
                raise ReadbackError(f"{phrase!r}: a set where one region is expected")
            return pick(words, single)
    raise ReadbackError(f"cannot read the region phrase {phrase!r}")


def _seconds(m: re.Match[str], slot: str) -> float:
    return float(m.group(slot))


def _step(text: str, first: bool, regions: Sequence[Region]) -> tuple[Any, ...]:
    within = None
    for template in PHRASES["within"]:
        m = re.search(" " + _pattern(template).pattern + "$", text, re.IGNORECASE)
        if m:
            within = float(m.group("w"))
            text = text[: m.start()]
            break
    for key, kind in (
        ("stay_first" if first else "stay_then", "stay"),
        ("first" if first else "then", "visit"),
    ):
        m = _match(key, text)
        if m:
            ref = read_ref(m.group("a"), regions, many_ok=True)
            duration = _seconds(m, "d") if kind == "stay" else None
            return (kind, ref, duration, within)
    raise ReadbackError(f"cannot read the step {text!r}")


def _seq(text: str, regions: Sequence[Region], *, inner: bool = False) -> tuple[Any, ...]:
    steps = text.split(", ")
    if inner:
        steps[0] = steps[0][0].upper() + steps[0][1:]
    return ("seq", tuple(_step(s, i == 0, regions) for i, s in enumerate(steps)))


def _sentence(text: str, regions: Sequence[Region]) -> list[tuple[Any, ...]]:
    def ref(m: re.Match[str], slot: str) -> frozenset[str]:
        return read_ref(m.group(slot), regions, many_ok=True)

    if m := _match("avoid", text):
        return [("avoid", frozenset([n])) for n in sorted(ref(m, "s"))]
    if m := _match("deadline", text):
        return [("seq", (("visit", ref(m, "a"), None, _seconds(m, "t")),))]
    if m := _match("until", text):
        return [("until", ref(m, "s"), ref(m, "a"))]
    if m := _match("ifthen", text):
        return [("ifthen", ref(m, "c"), ref(m, "a"))]
    if m := _match("between", text):
        a, x, b = ref(m, "a"), ref(m, "x"), ref(m, "b")
        return [("seq", (("visit", a, None, None), ("visit", b, None, None))), ("guard", a, x, b)]
    if m := _match("some", text):
        return [("seq", (("visit", ref(m, "a"), None, None),))]
    if m := _match("respond_within", text):
        return [("respond", ref(m, "c"), ref(m, "a"), _seconds(m, "w"))]
    if m := _match("respond", text):
        return [("respond", ref(m, "c"), ref(m, "a"), None)]
    if m := _match("recharge", text):
        return [("recharge", ref(m, "a"), _seconds(m, "w"))]
    if m := _match("joint_hold", text):
        return [("joint", _robots_in(m.group("g"), regions), _seconds(m, "d"))]
    if m := _match("joint", text):
        return [("joint", _robots_in(m.group("g"), regions), None)]
    if m := _match("assigned", text):
        return [("robot", int(m.group("n")), _seq(m.group("q"), regions, inner=True))]
    if m := _match("either", text):
        left = _seq(m.group("l"), regions, inner=True)
        right = _seq(m.group("r"), regions, inner=True)
        return [("either", frozenset([left, right]))]
    return [_seq(text, regions)]


def _robots_in(text: str, regions: Sequence[Region]) -> frozenset[tuple[int, frozenset[str]]]:
    """``agent_0 is in A, agent_1 is in B and agent_2 is in C`` -> {(0, {A}), ...}."""
    out = set()
    for item in re.split(r", | and ", text):
        m = re.fullmatch(r"agent_([0-9]+) is in (.+)", item)
        if not m:
            raise ReadbackError(f"cannot read the robot and region {item!r}")
        out.add((int(m.group(1)), read_ref(m.group(2), regions, many_ok=True)))
    return frozenset(out)


def constructs_of_instruction(text: str, regions: Sequence[Region]) -> Counter:
    """The multiset of atomic constructs an instruction states (``ReadbackError`` if any
    sentence does not read)."""
    out: Counter = Counter()
    for sentence in re.split(r"\.(?:\s+|$)", text.strip()):
        if sentence:
            out.update(_sentence(sentence, regions))
    return out


# --- from the formula ------------------------------------------------------------------


def _flat(node: Any, kind: type) -> list[Any]:
    if isinstance(node, kind):
        return _flat(node.left, kind) + _flat(node.right, kind)
    return [node]


def _any_set(node: Any, agent: int | None = None) -> frozenset[str]:
    """``enter(a) | enter(b)`` -> {a, b} (each of robot ``agent``, where given)."""
    out = set()
    for leaf in _flat(node, Or):
        if not (isinstance(leaf, Enter) and leaf.agent == agent):
            raise ReadbackError(f"expected enter(...) alternatives, got {leaf!r}")
        out.add(leaf.region)
    return frozenset(out)


def _none_set(node: Any) -> frozenset[str]:
    """``!enter(a) & !enter(b)`` -> {a, b}."""
    out = set()
    for leaf in _flat(node, And):
        if isinstance(leaf, Not) and isinstance(leaf.arg, Enter):
            out.add(leaf.arg.region)
        elif isinstance(leaf, NotEnter):
            out.add(leaf.region)
        else:
            raise ReadbackError(f"expected !enter(...), got {leaf!r}")
    return frozenset(out)


def _window(interval: Any) -> float | None:
    if interval.start != 0:
        raise ReadbackError(f"windows start at 0 in this grammar, got {interval}")
    return None if interval.end == float("inf") else float(interval.end)


def _seq_of(node: Any, agent: int | None = None) -> tuple[Any, ...]:
    steps = []
    while node is not None:
        if not isinstance(node, Finally):
            raise ReadbackError(f"expected a step F(...), got {node!r}")
        within = _window(node.interval)
        items = _flat(node.arg, And)
        core, rest = items[0], items[1:]
        if len(rest) > 1:
            raise ReadbackError(f"a step has one continuation, got {node!r}")
        if isinstance(core, Globally):
            steps.append(("stay", _any_set(core.arg, agent), _window(core.interval), within))
        else:
            steps.append(("visit", _any_set(core, agent), None, within))
        node = rest[0] if rest else None
    return ("seq", tuple(steps))


def _agents(node: Any) -> set[int | None]:
    """The robots the predicates under ``node`` name (None: a bare predicate)."""
    return {n.agent for n in node.walk() if isinstance(n, Enter | NotEnter)}


def _joint(node: Any) -> tuple[Any, ...]:
    hold = None
    body = node.arg
    if isinstance(body, Globally):
        hold, body = _window(body.interval), body.arg
    goals = set()
    for leaf in _flat(body, And):
        (agent,) = _agents(leaf) or {None}
        if agent is None:
            raise ReadbackError(f"a joint arrival names its robots, got {leaf!r}")
        goals.add((agent, _any_set(leaf, agent)))
    return ("joint", frozenset(goals), hold)


def _each(node: Any) -> tuple[Any, ...]:
    inner = node.arg
    if isinstance(inner, Globally) and isinstance(inner.arg, Implies):
        cond, then = inner.arg.left, inner.arg.right
        if isinstance(then, Finally):
            target = _any_set(then.arg)
            if isinstance(cond, Not | NotEnter | And) and _none_set(cond) == target:
                return ("recharge", target, _window(then.interval))
            return ("respond", _any_set(cond), target, _window(then.interval))
    raise ReadbackError(f"not a per-robot construct of the grammar: {node!r}")


def _part(node: Any) -> tuple[Any, ...]:
    if isinstance(node, EachAgent):
        return _each(node)
    if isinstance(node, Finally):
        agents = _agents(node)
        if len(agents) > 1:
            return _joint(node)
        (agent,) = agents
        if agent is not None:
            return ("robot", agent, _seq_of(node, agent))
        return _seq_of(node)
    if isinstance(node, Globally):
        inner = node.arg
        if isinstance(inner, Not | NotEnter):
            return ("avoid", _none_set(inner))
        if isinstance(inner, Implies):
            cond = _any_set(inner.left)
            if isinstance(inner.right, Finally):
                return ("ifthen", cond, _any_set(inner.right.arg))
            if isinstance(inner.right, Until):
                u = inner.right
                return ("guard", cond, _any_set(u.right), _none_set(u.left))
    if isinstance(node, Until):
        return ("until", _none_set(node.left), _any_set(node.right))
    if isinstance(node, Or):
        return ("either", frozenset([_seq_of(node.left), _seq_of(node.right)]))
    raise ReadbackError(f"not a construct of the grammar: {node!r}")


def constructs_of_formula(text: str, regions: Sequence[Region]) -> Counter:
    """The multiset of atomic constructs of a reference formula (infix STL)."""
    boxes = {r.name: list(r.box) for r in regions}
    return Counter(_part(p) for p in _flat(parse(text, boxes), And))
