"""Reading STL text: the infix form, the paper's pre-order lists, and the syntax checker.

Both parsers and :func:`check_syntax` share one rule set, so a formula that
checks clean always parses and a rejected one always comes with the same
problems. Messages are written to be pasted into a re-prompt to an LLM: each
names the token, where it is, and what was expected.

Nothing here raises anything but :class:`STLSyntaxError` on bad text, however
malformed (empty, binary junk, thousands of nested parentheses): nesting is
capped at :data:`MAX_DEPTH` levels.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from planners.stl.formula import (
    INF,
    And,
    EachAgent,
    Enter,
    Equiv,
    Finally,
    Formula,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    Prop,
    Until,
)
from planners.stl.printer import BINARY_INFIX, PREORDER_WORD, to_infix

MAX_DEPTH = 200
"""Deepest nesting accepted: far beyond any task formula, well inside Python's stack."""

MAX_LENGTH = 100_000
"""Longest text accepted, in characters (or tokens, for a pre-order list)."""

Regions = Mapping[str, object] | Iterable[str] | None


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a formula's text.

    ``position`` is 0-based (a character offset in infix text, a token index in
    a pre-order list); messages count from 1, as people do.
    """

    message: str
    position: int | None = None
    kind: str = "syntax"

    def __str__(self) -> str:
        return self.message


class STLSyntaxError(ValueError):
    """Raised by the parsers; ``problems`` is what :func:`check_syntax` returns."""

    def __init__(self, problems: Sequence[Problem]):
        self.problems = list(problems)
        super().__init__("; ".join(p.message for p in self.problems))


# --- shared vocabulary ---------------------------------------------------------

UNARY_WORDS = {
    "not": Not,
    "negation": Not,
    "neg": Not,
    "finally": Finally,
    "eventually": Finally,
    "globally": Globally,
    "always": Globally,
    "each_agent": EachAgent,
}
BINARY_WORDS = {
    "and": And,
    "or": Or,
    "implies": Implies,
    "imply": Implies,
    "equal": Equiv,
    "equiv": Equiv,
    "iff": Equiv,
    "until": Until,
}
TEMPORAL = (Finally, Globally, Until)
INFINITY_WORDS = {"inf", "infinite", "infinity"}
PREDICATES = {"enter": Enter, "not_enter": NotEnter}
PROP_RE = re.compile(r"prop_?[0-9]+\Z", re.IGNORECASE)
NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _arity(kind: type) -> int:
    return 2 if kind in BINARY_INFIX else 1


class _Context:
    """What the checks need to know about the world, and the problems found so far."""

    def __init__(self, regions: Regions, n_agents: int | None):
        self.regions = None if regions is None else sorted({str(r) for r in regions})
        self.n_agents = n_agents
        self.problems: list[Problem] = []

    def add(self, message: str, position: int | None, kind: str = "syntax") -> None:
        self.problems.append(Problem(message, position, kind))

    def sorted_problems(self) -> list[Problem]:
        """In reading order (the pre-order pass finds them back to front)."""
        return sorted(self.problems, key=lambda p: -1 if p.position is None else p.position)

    def check_region(self, name: str, position: int | None, where: str) -> None:
        if self.regions is None or name in self.regions:
            return
        hint = [
            h
            for h in difflib.get_close_matches(name, self.regions, n=1, cutoff=0.75)
            if not _same_series(h, name)
        ]
        message = f"unknown region '{name}' {where}; known: {describe_names(self.regions)}"
        if hint:
            message += f"; did you mean '{hint[0]}'?"
        self.add(message, position, "region")

    def check_agent(self, agent: int, position: int | None, where: str) -> None:
        if self.n_agents is not None and not 0 <= agent < self.n_agents:
            self.add(
                f"agent index {agent} {where} is out of range: agents are 0..{self.n_agents - 1}",
                position,
                "agent",
            )

    def check_prop(self, name: str, position: int | None, where: str) -> None:
        if self.regions is not None:
            self.add(
                f"'{name}' {where} is a placeholder proposition; replace it with "
                "enter(<region>) or not_enter(<region>)",
                position,
                "proposition",
            )


def _same_series(a: str, b: str) -> bool:
    """``room3`` and ``room13``: one numbered series, so a near spelling is no hint."""
    (stem_a, number_a), (stem_b, number_b) = _numbered(a), _numbered(b)
    return bool(number_a and number_b and stem_a == stem_b)


def _numbered(name: str) -> tuple[str, str]:
    """``("room", "12")`` for ``room12``; ``(name, "")`` when it ends in no digit."""
    stem = name.rstrip("0123456789")
    return stem, name[len(stem) :]


def _is_index(text: str) -> bool:
    """An agent index: ASCII digits only (``'²'.isdigit()`` is true, but ``int('²')`` fails)."""
    return text.isascii() and text.isdigit()


def describe_names(names: Sequence[str]) -> str:
    """``room1..room12, Kitchen``: numbered runs folded, so long lists stay short."""
    groups: dict[str, list[int]] = {}
    plain: list[str] = []
    for name in names:
        stem, number = _numbered(name)
        if number and not number.startswith("0"):
            groups.setdefault(stem, []).append(int(number))
        else:
            plain.append(name)
    parts: list[str] = []
    for prefix, numbers in sorted(groups.items()):
        numbers.sort()
        start = prev = numbers[0]
        for n in [*numbers[1:], None]:
            if n is not None and n == prev + 1:
                prev = n
                continue
            if prev - start >= 2:
                parts.append(f"{prefix}{start}..{prefix}{prev}")
            else:
                parts.extend(f"{prefix}{k}" for k in range(start, prev + 1))
            if n is not None:
                start = prev = n
    return ", ".join(parts + sorted(plain)) or "(none)"


def _number(text: str) -> float | None:
    text = text.strip()
    if text.lower() in INFINITY_WORDS:
        return INF
    try:
        value = float(text)
    except ValueError:
        return None
    return None if math.isnan(value) else value


def _interval(lo_text: str, hi_text: str, ctx: _Context, pos: int | None, where: str):
    """Checks ``[lo, hi]`` and returns an :class:`Interval`, or None after recording why not."""
    lo, hi = _number(lo_text), _number(hi_text)
    shown = f"[{lo_text.strip()},{hi_text.strip()}]"
    if lo is None or hi is None:
        bad = lo_text if lo is None else hi_text
        ctx.add(f"interval {shown} {where}: '{bad.strip()}' is not a number", pos, "interval")
        return None
    if lo < 0 or lo == INF:
        ctx.add(f"interval {shown} {where}: start must be a finite time >= 0", pos, "interval")
        return None
    if lo > hi:
        ctx.add(f"interval {shown} {where}: start after end", pos, "interval")
        return None
    return Interval(lo, hi)


# --- infix -----------------------------------------------------------------------

_TOKEN_RE = re.compile(
    r"""
    (?P<ws>\s+)
  | (?P<op><->|<=>|->|=>|&&|\|\||[&|!~()\[\],:])
  | (?P<num>[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
    """,
    re.VERBOSE,
)
_OP_ALIASES = {"<=>": "<->", "=>": "->", "&&": "&", "||": "|", "~": "!"}
_INFIX_BINARY = {symbol: kind for kind, (symbol, _, _) in BINARY_INFIX.items()}
_INFIX_UNARY = {"!": Not, "F": Finally, "G": Globally}


@dataclass
class _Tok:
    kind: str  # "op", "num", "name", "end"
    text: str
    pos: int

    def show(self) -> str:
        return "end of text" if self.kind == "end" else f"'{self.text}'"


def _lex(text: str, ctx: _Context) -> list[_Tok]:
    tokens: list[_Tok] = []
    pos = 0
    bad_start: int | None = None  # where the current run of unreadable characters began
    while pos < len(text):
        m = _TOKEN_RE.match(text, pos)
        if m is None:
            if bad_start is None:
                bad_start = pos
            pos += 1
            continue
        if bad_start is not None:
            ctx.add(
                f"unexpected character(s) {text[bad_start:pos][:20]!r} "
                f"at character {bad_start + 1}",
                bad_start,
            )
            bad_start = None
        kind = m.lastgroup or "ws"
        if kind != "ws":
            value = m.group()
            tokens.append(_Tok(kind, _OP_ALIASES.get(value, value), pos))
        pos = m.end()
    if bad_start is not None:
        ctx.add(
            f"unexpected character(s) {text[bad_start:][:20]!r} at character {bad_start + 1}",
            bad_start,
        )
    tokens.append(_Tok("end", "", len(text)))
    return tokens


def _check_brackets(tokens: list[_Tok], ctx: _Context) -> bool:
    """Reports every unmatched bracket; True when all are balanced."""
    pairs = {")": "(", "]": "["}
    stack: list[_Tok] = []
    ok = True
    for tok in tokens:
        if tok.kind != "op":
            continue
        if tok.text in "([":
            stack.append(tok)
        elif tok.text in pairs:
            if stack and stack[-1].text == pairs[tok.text]:
                stack.pop()
            else:
                ok = False
                ctx.add(f"unmatched '{tok.text}' at character {tok.pos + 1}", tok.pos)
    for tok in stack:
        ok = False
        closer = ")" if tok.text == "(" else "]"
        ctx.add(f"'{tok.text}' at character {tok.pos + 1} is never closed: add '{closer}'", tok.pos)
    return ok


class _InfixParser:
    def __init__(self, tokens: list[_Tok], ctx: _Context, report_structure: bool):
        self.tokens = tokens
        self.i = 0
        self.ctx = ctx
        self.depth = 0
        self.report = report_structure
        self.failed = False

    # Structural errors stop the parse: after the first, the rest is guesswork.
    def fail(self, message: str, tok: _Tok) -> None:
        if not self.failed and self.report:
            self.ctx.add(message, tok.pos)
        self.failed = True
        raise _Stop

    @property
    def tok(self) -> _Tok:
        return self.tokens[self.i]

    def take(self) -> _Tok:
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, text: str, context: str) -> _Tok:
        if self.tok.kind == "op" and self.tok.text == text:
            return self.take()
        self.fail(
            f"expected '{text}' {context} at character {self.tok.pos + 1}, found {self.tok.show()}",
            self.tok,
        )
        raise AssertionError  # unreachable

    def deeper(self, tok: _Tok) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(
                f"formula nests deeper than {MAX_DEPTH} levels at character {tok.pos + 1}", tok
            )

    def binary_kind(self, tok: _Tok) -> type | None:
        if tok.kind == "op":
            return _INFIX_BINARY.get(tok.text)
        if tok.kind == "name":
            if tok.text == "U":
                return Until
            return BINARY_WORDS.get(tok.text.lower())
        return None

    def unary_kind(self, tok: _Tok) -> type | None:
        if tok.kind == "op" and tok.text == "!":
            return Not
        if tok.kind == "name":
            if tok.text in _INFIX_UNARY:
                return _INFIX_UNARY[tok.text]
            kind = UNARY_WORDS.get(tok.text.lower())
            if kind is not EachAgent:
                return kind
        return None

    def parse(self) -> Formula:
        f = self.expression(0)
        if self.tok.kind != "end":
            self.fail(
                f"unexpected {self.tok.show()} at character {self.tok.pos + 1}: "
                "the formula already ended; join the parts with '&', '|' or '->'",
                self.tok,
            )
        return f

    def expression(self, min_prec: int) -> Formula:
        self.deeper(self.tok)
        left = self.unary()
        while True:
            op = self.tok
            kind = self.binary_kind(op)
            if kind is None:
                break
            _, prec, assoc = BINARY_INFIX[kind]
            if prec < min_prec:
                break
            self.take()
            interval = self.optional_interval(op) if kind is Until else None
            right = self.expression(prec + 1 if assoc == "left" else prec)
            left = Until(left, right, interval) if kind is Until else kind(left, right)
        self.depth -= 1
        return left

    def optional_interval(self, op: _Tok) -> Interval:
        if not (self.tok.kind == "op" and self.tok.text == "["):
            return Interval()
        start = self.take()
        lo = self.interval_bound(op, "start")
        if not (self.tok.kind == "op" and self.tok.text in ",:"):
            self.fail(
                f"interval after '{op.text}' at character {start.pos + 1} needs two bounds "
                f"'[a,b]', found {self.tok.show()}",
                self.tok,
            )
        self.take()
        hi = self.interval_bound(op, "end")
        self.expect("]", f"to close the interval of '{op.text}'")
        # Bad bounds were already reported by _scan_atoms; here only the value matters.
        interval = _interval(lo, hi, _Context(None, None), start.pos, "")
        return interval if interval is not None else Interval()

    def interval_bound(self, op: _Tok, which: str) -> str:
        tok = self.tok
        if tok.kind == "num" or (tok.kind == "name" and tok.text.lower() in INFINITY_WORDS):
            return self.take().text
        self.fail(
            f"interval of '{op.text}' needs a number as its {which} at character {tok.pos + 1}, "
            f"found {tok.show()}",
            tok,
        )
        raise AssertionError  # unreachable

    def unary(self) -> Formula:
        tok = self.tok
        kind = self.unary_kind(tok)
        if kind is None:
            return self.primary()
        self.take()
        self.deeper(tok)
        interval = self.optional_interval(tok) if kind in TEMPORAL else None
        if self.tok.kind == "end":
            self.fail(f"'{tok.text}' at character {tok.pos + 1} needs a formula after it", tok)
        arg = self.unary()
        self.depth -= 1
        return kind(arg) if interval is None else kind(arg, interval)

    def primary(self) -> Formula:
        tok = self.tok
        if tok.kind == "op" and tok.text == "(":
            self.take()
            self.deeper(tok)
            f = self.expression(0)
            self.expect(")", f"to close '(' from character {tok.pos + 1}")
            self.depth -= 1
            return f
        if tok.kind == "name":
            word = tok.text.lower()
            if word == "each_agent":
                self.take()
                self.expect("(", "after 'each_agent'")
                self.deeper(tok)
                f = self.expression(0)
                self.expect(")", "to close 'each_agent('")
                self.depth -= 1
                return EachAgent(f)
            if word in PREDICATES:
                return self.predicate()
            if PROP_RE.match(tok.text):
                self.take()
                return Prop(tok.text)
            if word in BINARY_WORDS or tok.text == "U":
                self.fail(
                    f"'{tok.text}' at character {tok.pos + 1} needs a formula on its left",
                    tok,
                )
            self.fail(
                f"unknown name '{tok.text}' at character {tok.pos + 1}: write "
                f"enter({tok.text}) or not_enter({tok.text}) for a region",
                tok,
            )
        if tok.kind == "end":
            self.fail("expected a formula, found end of text", tok)
        if self.binary_kind(tok) is not None:
            self.fail(f"'{tok.text}' at character {tok.pos + 1} needs a formula on its left", tok)
        self.fail(f"expected a formula at character {tok.pos + 1}, found {tok.show()}", tok)
        raise AssertionError  # unreachable

    def predicate(self) -> Formula:
        head = self.take()
        cls = PREDICATES[head.text.lower()]
        self.expect("(", f"after '{head.text}'")
        region = self.tok
        if region.kind != "name":
            self.fail(
                f"'{head.text}(' at character {head.pos + 1} needs a region name, "
                f"found {region.show()}",
                region,
            )
        self.take()
        agent = None
        if self.tok.kind == "op" and self.tok.text == ",":
            self.take()
            index = self.tok
            if index.kind != "num" or not _is_index(index.text):
                self.fail(
                    f"agent of '{head.text}' at character {head.pos + 1} must be an index "
                    f"0, 1, ..., found {index.show()}",
                    index,
                )
            self.take()
            agent = int(index.text)
        self.expect(")", f"to close '{head.text}('")
        return cls(region.text, agent)


class _Stop(Exception):
    """Ends a parse after its first structural problem."""


def _scan_atoms(tokens: list[_Tok], ctx: _Context) -> None:
    """Checks every region, agent index, proposition and interval, whatever the structure.

    Done on the token stream rather than in the parser, so that one structural
    error does not hide the other problems an LLM should fix in the same round.
    """

    def at(i: int, kind: str, text: str | None = None) -> bool:
        if i >= len(tokens) or tokens[i].kind != kind:
            return False
        return text is None or tokens[i].text == text

    for i, tok in enumerate(tokens):
        where = f"at character {tok.pos + 1}"
        if tok.kind == "name" and tok.text.lower() in PREDICATES and at(i + 1, "op", "("):
            if at(i + 2, "name"):
                region = tokens[i + 2]
                ctx.check_region(region.text, region.pos, f"at character {region.pos + 1}")
                if at(i + 3, "op", ",") and at(i + 4, "num") and _is_index(tokens[i + 4].text):
                    index = tokens[i + 4]
                    ctx.check_agent(int(index.text), index.pos, f"at character {index.pos + 1}")
        elif tok.kind == "name" and PROP_RE.match(tok.text) and not at(i - 1, "op", "("):
            ctx.check_prop(tok.text, tok.pos, where)
        elif tok.kind == "op" and tok.text == "[" and i + 4 < len(tokens):
            lo, sep, hi, close = tokens[i + 1 : i + 5]
            bounds = all(
                t.kind == "num" or (t.kind == "name" and t.text.lower() in INFINITY_WORDS)
                for t in (lo, hi)
            )
            if bounds and sep.text in ",:" and close.text == "]":
                op = tokens[i - 1].text if i > 0 else "["
                _interval(lo.text, hi.text, ctx, tok.pos, f"after '{op}'")


def _parse_infix(text: str, ctx: _Context) -> Formula | None:
    tokens = _lex(text, ctx)
    balanced = _check_brackets(tokens, ctx)
    _scan_atoms(tokens, ctx)
    parser = _InfixParser(tokens, ctx, report_structure=balanced)
    try:
        formula = parser.parse()
    except _Stop:
        return None
    except RecursionError:  # only reachable when the caller's stack is already deep
        ctx.add(f"formula nests too deeply (limit {MAX_DEPTH} levels)", None)
        return None
    if formula.depth() > MAX_DEPTH:
        ctx.add(f"formula nests {formula.depth()} levels deep; the limit is {MAX_DEPTH}", None)
    return None if ctx.problems else formula


# --- pre-order -------------------------------------------------------------------

_PRED_TOKEN_RE = re.compile(
    r"(?P<head>[A-Za-z_]+)\s*\(\s*(?P<region>[^(),\s]+)\s*(?:,(?P<agent>[^()]*))?\)\Z"
)
_OP_TOKEN_RE = re.compile(r"(?P<word>[A-Za-z_!]+)\s*(?:\[(?P<body>[^\[\]]*)\])?\Z")
_QUOTED_RE = re.compile(r"'([^']*)'|\"([^\"]*)\"")
_BARE_TOKEN_RE = re.compile(r"[A-Za-z_]\w*\s*\([^()]*\)|[A-Za-z_!]\w*(?:\s*\[[^\[\]]*\])?")
_PREORDER_ONLY = {**UNARY_WORDS, **BINARY_WORDS, "!": Not, "F": Finally, "G": Globally, "U": Until}


def split_preorder(text: str, ctx: _Context | None = None) -> list[str]:
    """Tokens of a pre-order list written as text (``"['and', 'finally', ...]"``).

    Quoted items are taken as they are; without quotes, tokens are split on
    commas and spaces, keeping ``finally [0,5]`` and ``enter(a, 1)`` whole.
    """
    ctx = ctx or _Context(None, None)
    body = text.strip()
    if body.startswith("[") and not body.endswith("]"):
        ctx.add("the list's '[' is never closed: add ']' (was the answer cut off?)", 0)
    elif body.endswith("]") and not body.startswith("["):
        ctx.add("the list ends with ']' but never opens: add '[' at the start", len(body) - 1)
    if _QUOTED_RE.search(text):
        tokens, leftover, last = [], [], 0
        for m in _QUOTED_RE.finditer(text):
            leftover.append((last, text[last : m.start()]))
            tokens.append(m.group(1) if m.group(1) is not None else m.group(2))
            last = m.end()
        leftover.append((last, text[last:]))
        for start, chunk in leftover:
            stray = re.sub(r"[\s,\[\]]", "", chunk)
            if stray:
                ctx.add(
                    f"unexpected text {stray[:20]!r} outside the quoted tokens at "
                    f"character {start + 1}: every token must be quoted",
                    start,
                )
        return tokens
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    tokens = []
    pos = 0
    for m in _BARE_TOKEN_RE.finditer(body):
        stray = re.sub(r"[\s,]", "", body[pos : m.start()])
        if stray:
            ctx.add(f"unexpected text {stray[:20]!r} between tokens", None)
        tokens.append(m.group())
        pos = m.end()
    stray = re.sub(r"[\s,]", "", body[pos:])
    if stray:
        ctx.add(f"unexpected text {stray[:20]!r} at the end of the list", None)
    return tokens


def _classify(token: object, index: int, ctx: _Context) -> Formula | tuple[type, Interval | None]:
    """A pre-order token as an atom, or as (operator kind, interval); None if unusable."""
    where = f"at token {index + 1}"
    if not isinstance(token, str):
        ctx.add(f"token {index + 1} is {type(token).__name__}, not a string", index)
        return Prop("?")
    text = token.strip()
    m = _PRED_TOKEN_RE.match(text)
    if m and m.group("head").lower() in PREDICATES:
        cls = PREDICATES[m.group("head").lower()]
        region = m.group("region")
        agent = None
        if m.group("agent") is not None:
            written = m.group("agent").strip()
            if not _is_index(written):
                ctx.add(
                    f"agent of '{text[:60]}' {where} must be an index 0, 1, ..., "
                    f"found '{written[:20]}'",
                    index,
                )
            else:
                agent = int(written)
                ctx.check_agent(agent, index, where)
        if not NAME_RE.match(region):
            ctx.add(f"'{region}' in '{text}' {where} is not a region name", index)
        else:
            ctx.check_region(region, index, where)
        return cls(region, agent)
    if PROP_RE.match(text):
        ctx.check_prop(text, index, where)
        return Prop(text)
    m = _OP_TOKEN_RE.match(text)
    word = m.group("word") if m else None
    kind = None
    if word is not None:
        kind = _PREORDER_ONLY.get(word) or _PREORDER_ONLY.get(word.lower())
    if kind is None:
        shown = text[:40] if text else "an empty string"
        known = ", ".join(sorted({w for w in PREORDER_WORD.values()}))
        ctx.add(
            f"unknown token '{shown}' {where}: expected enter(<region>), "
            f"not_enter(<region>) or an operator ({known})",
            index,
        )
        return Prop("?")
    body = m.group("body") if m else None
    interval = None
    if body is not None:
        if kind not in TEMPORAL:
            ctx.add(f"'{word}' {where} takes no time interval", index, "interval")
        else:
            parts = re.split(r"[,:]", body)
            if len(parts) != 2:
                ctx.add(
                    f"interval '[{body}]' of '{word}' {where} needs two bounds '[a,b]'",
                    index,
                    "interval",
                )
            else:
                interval = _interval(parts[0], parts[1], ctx, index, f"of '{word}' {where}")
    return kind, interval


def _parse_preorder(tokens: Sequence[object], ctx: _Context) -> Formula | None:
    if len(tokens) == 0:
        ctx.add("the formula is empty: no tokens", None)
        return None
    # Built from the end, so each operator finds its operands already on the stack;
    # iterative, so no list is too deep to read. Entries: (formula, first token, height).
    stack: list[tuple[Formula, int, int]] = []
    too_deep = False
    for index in range(len(tokens) - 1, -1, -1):
        item = _classify(tokens[index], index, ctx)
        if isinstance(item, Formula):
            stack.append((item, index, 1))
            continue
        kind, interval = item
        need = _arity(kind)
        word = str(tokens[index]).strip()
        if len(stack) < need:
            ctx.add(
                f"'{word}' at token {index + 1} needs {need} operand"
                f"{'s' if need > 1 else ''} but has {len(stack)}",
                index,
            )
            del stack[len(stack) - min(need, len(stack)) :]
            stack.append((Prop("?"), index, 1))
            continue
        args = [stack.pop() for _ in range(need)]
        height = 1 + max(a[2] for a in args)
        if height > MAX_DEPTH and not too_deep:
            too_deep = True
            ctx.add(f"formula nests deeper than {MAX_DEPTH} levels at token {index + 1}", index)
        children = [a[0] for a in args]
        if kind in (Finally, Globally):
            node: Formula = kind(children[0], interval or Interval())
        elif kind is Until:
            node = Until(children[0], children[1], interval or Interval())
        else:
            node = kind(*children)
        stack.append((node, index, height))
    if len(stack) > 1:
        starts = [entry[1] + 1 for entry in reversed(stack)]
        extra = ", ".join(str(s) for s in starts[1:][:10])
        ctx.add(
            f"the list holds {len(stack)} separate formulas instead of one: the ones starting "
            f"at token {extra} are not operands of any operator; join them with 'and' or 'or'",
            starts[1] - 1,
        )
    return None if ctx.problems else stack[-1][0]


# --- public entry points -------------------------------------------------------------


def _looks_preorder(text: str) -> bool:
    stripped = text.lstrip()
    if stripped.startswith("["):
        return True
    first = re.match(r"[\"']?([A-Za-z_]+)", stripped)
    return bool(first) and first.group(1).lower() in BINARY_WORDS


def _run(
    source: object, regions: Regions, n_agents: int | None, form: str
) -> tuple[Formula | None, list[Problem]]:
    ctx = _Context(regions, n_agents)
    formula = _read(source, form, ctx)
    return formula, ctx.sorted_problems()


def _read(source: object, form: str, ctx: _Context) -> Formula | None:
    if isinstance(source, Formula):
        source = to_infix(source)
    if form not in ("auto", "infix", "preorder"):
        raise ValueError(f"form must be 'auto', 'infix' or 'preorder', not {form!r}")
    if isinstance(source, bytes):
        source = source.decode("utf-8", errors="replace")
    if isinstance(source, (list, tuple)):
        tokens: Sequence[object] = source
    elif isinstance(source, str):
        if len(source) > MAX_LENGTH:
            ctx.add(f"the text is {len(source)} characters long; the limit is {MAX_LENGTH}", 0)
            return None
        if not source.strip():
            ctx.add("the formula is empty", 0)
            return None
        if form == "infix" or (form == "auto" and not _looks_preorder(source)):
            return _parse_infix(source, ctx)
        tokens = split_preorder(source, ctx)
        if ctx.problems:
            return None
    else:
        ctx.add(f"expected text or a list of tokens, got {type(source).__name__}", None)
        return None
    if len(tokens) > MAX_LENGTH:
        ctx.add(f"the list has {len(tokens)} tokens; the limit is {MAX_LENGTH}", 0)
        return None
    return _parse_preorder(tokens, ctx)


def check_syntax(
    text_or_tokens: str | Sequence[str] | Formula,
    regions: Regions = None,
    *,
    n_agents: int | None = None,
    form: str = "auto",
) -> list[Problem]:
    """Every problem in a formula's text; empty when it is fine.

    A list (or text starting with ``[`` or a binary word such as ``and``) is read
    as the pre-order form, other text as infix; ``form`` forces one. With
    ``regions`` (names, or a mapping from names), region names are checked and
    placeholder propositions (``prop_1``) are reported; with ``n_agents``,
    agent indices are checked.
    """
    return _run(text_or_tokens, regions, n_agents, form)[1]


def _parse(source: object, regions: Regions, n_agents: int | None, form: str) -> Formula:
    formula, problems = _run(source, regions, n_agents, form)
    if problems or formula is None:
        raise STLSyntaxError(problems or [Problem("could not read the formula")])
    return formula


def parse(text: str, regions: Regions = None, *, n_agents: int | None = None) -> Formula:
    """The formula written in infix form, e.g. ``G (enter(key1) -> F[0,5] enter(door1))``.

    Raises :class:`STLSyntaxError` carrying the problems :func:`check_syntax` reports.
    """
    return _parse(text, regions, n_agents, "infix")


def parse_preorder(
    tokens: str | Sequence[str], regions: Regions = None, *, n_agents: int | None = None
) -> Formula:
    """The formula written as the paper's pre-order list, as a list or its text."""
    return _parse(tokens, regions, n_agents, "preorder")


def as_formula(
    spec: str | Sequence[str] | Formula, regions: Regions = None, *, n_agents: int | None = None
) -> Formula:
    """A formula from any accepted form: a Formula, infix text, or a pre-order list/text."""
    if isinstance(spec, Formula):
        if regions is not None or n_agents is not None:
            _parse(spec, regions, n_agents, "infix")
        return spec
    return _parse(spec, regions, n_agents, "auto")


__all__ = [
    "MAX_DEPTH",
    "Problem",
    "STLSyntaxError",
    "as_formula",
    "check_syntax",
    "describe_names",
    "parse",
    "parse_preorder",
    "split_preorder",
]
