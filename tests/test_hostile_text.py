"""Hostile text: every reader of LLM answers and every formula parser stays linear in time.

An LLM's answer and a user's formula are untrusted input: one megabyte built to
make a backtracking regex explode must still be read (or refused) in moments.
"""

from __future__ import annotations

import contextlib
import time

import pytest

from agents import parsing
from planners.stl import STLSyntaxError, as_formula, check_syntax, parse, parse_preorder
from planners.stl.parser import split_preorder

SIZE = 1_000_000
BOUND_S = 10.0  # generous: each call takes about 1 s or less on a shared 2-core machine

# The shapes that made the earlier patterns quadratic or cubic, plus runs of every
# character class a pattern in these modules treats specially.
HOSTILE = {
    "predicate then spaces": "enter(a," + " " * SIZE + "x",
    "label then spaces": "STL" + " " * SIZE + "x",
    "plan label then spaces": "PLAN " + " " * SIZE + "x",
    "digits": "1" * SIZE,
    "digit dots": "1." * (SIZE // 2),
    "triple then spaces": "[1, 2, 3" + " " * SIZE + "x",
    "numbers and spaces": "1 " * (SIZE // 2) + "x",
    "open brackets": "[" * SIZE,
    "open parentheses": "(" * SIZE,
    "newlines": "\n" * SIZE,
    "agent index run": "enter(a, " + "1 " * (SIZE // 2),
    "bad characters": "\u00b2a" * (SIZE // 2),
}

READERS = {
    "extract_stl": lambda text: parsing.extract_stl(text),
    "extract_lifting": lambda text: parsing.extract_lifting(text),
    "extract_ratings": lambda text: parsing.extract_ratings(text, 5),
    "extract_plan": lambda text: parsing.extract_plan(text),
    "extract_plan (2 agents)": lambda text: parsing.extract_plan(text, agents=["a", "b"]),
    "extract_waypoints": lambda text: parsing.extract_waypoints(text),
    "extract_waypoints (2 agents)": lambda text: parsing.extract_waypoints(text, ["a", "b"]),
    "check_syntax": lambda text: check_syntax(text),
    "check_syntax (token list)": lambda text: check_syntax([text]),
    "check_syntax (pre-order)": lambda text: check_syntax(text, form="preorder"),
    "parse": lambda text: parse(text),
    "parse_preorder": lambda text: parse_preorder(text),
    "as_formula": lambda text: as_formula(text),
    "split_preorder": lambda text: split_preorder(text),
}


@pytest.mark.parametrize("reader", list(READERS))
@pytest.mark.parametrize("shape", list(HOSTILE))
def test_megabyte_of_hostile_text_is_read_in_bounded_time(reader, shape):
    text = HOSTILE[shape]
    for answer in (text, "STL: " + text):  # bare, and after the label the readers look for
        start = time.perf_counter()
        # ResponseParseError and STLSyntaxError are ValueErrors: a refusal is fine.
        with contextlib.suppress(ValueError):
            READERS[reader](answer)
        elapsed = time.perf_counter() - start
        assert elapsed < BOUND_S, f"{reader} took {elapsed:.1f} s on {shape!r}"


@pytest.mark.parametrize("digit", ["\u00b2", "\u00b9", "\u2460", "\u0663"])
def test_non_ascii_digit_agent_index_is_a_syntax_error(digit):
    problems = check_syntax([f"enter(a, {digit})"])
    assert problems and "agent" in problems[0].message
    with pytest.raises(STLSyntaxError, match="agent"):
        parse_preorder([f"enter(a, {digit})"])
    assert check_syntax(f"F enter(a, {digit})")  # infix: a problem, not an exception


def test_every_unicode_digit_is_a_clear_error():
    """All characters Python calls digits but int() may refuse, in both forms."""
    digits = [chr(c) for c in range(0x110000) if chr(c).isdigit() and not chr(c).isascii()]
    assert len(digits) > 100
    for digit in digits:
        assert check_syntax([f"enter(a, {digit})"]), digit
        assert check_syntax(f"F enter(a, {digit})"), digit
