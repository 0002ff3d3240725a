"""Printing formulas in the two text forms; both read back to the same tree.

Infix precedence, loosest first: ``<->``, ``->`` (right-assoc), ``|``, ``&``,
``U`` (right-assoc), then the prefix operators ``!``, ``F``, ``G``, which bind
to the smallest formula after them. The printer adds exactly the parentheses
this order needs.
"""

from __future__ import annotations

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
    format_number,
)

# (infix symbol, precedence, associativity) of the binary connectives.
BINARY_INFIX: dict[type, tuple[str, int, str]] = {
    Equiv: ("<->", 1, "left"),
    Implies: ("->", 2, "right"),
    Or: ("|", 3, "left"),
    And: ("&", 4, "left"),
    Until: ("U", 5, "right"),
}
UNARY_PREC = 6
ATOM_PREC = 7

# Canonical pre-order words, as the paper's prompts spell them.
PREORDER_WORD: dict[type, str] = {
    Not: "negation",
    And: "and",
    Or: "or",
    Implies: "imply",
    Equiv: "equal",
    Finally: "finally",
    Globally: "globally",
    Until: "until",
    EachAgent: "each_agent",
}


def _precedence(f: Formula) -> int:
    if type(f) in BINARY_INFIX:
        return BINARY_INFIX[type(f)][1]
    if isinstance(f, (Not, Finally, Globally)):
        return UNARY_PREC
    return ATOM_PREC


def atom_text(f: Enter | NotEnter | Prop) -> str:
    """``enter(Kitchen)``, ``not_enter(door1, 2)`` or ``prop_3``."""
    if isinstance(f, Prop):
        return f.name
    name = "enter" if isinstance(f, Enter) else "not_enter"
    agent = "" if f.agent is None else f", {f.agent}"
    return f"{name}({f.region}{agent})"


def _interval_text(interval: Interval, infinite: str) -> str:
    end = infinite if interval.end == INF else format_number(interval.end)
    return f"[{format_number(interval.start)},{end}]"


def to_infix(f: Formula) -> str:
    """The infix text of ``f``, e.g. ``F[0,10] enter(Kitchen) & G !enter(LivingRoom)``."""

    def wrap(child: Formula, min_prec: int) -> str:
        text = to_infix(child)
        return f"({text})" if _precedence(child) < min_prec else text

    if isinstance(f, (Enter, NotEnter, Prop)):
        return atom_text(f)
    if isinstance(f, EachAgent):
        return f"each_agent({to_infix(f.arg)})"
    if isinstance(f, Not):
        return "!" + wrap(f.arg, UNARY_PREC)
    if isinstance(f, (Finally, Globally)):
        head = "F" if isinstance(f, Finally) else "G"
        if not f.interval.is_default:
            head += _interval_text(f.interval, "inf")
        return f"{head} {wrap(f.arg, UNARY_PREC)}"
    if type(f) in BINARY_INFIX:
        symbol, prec, assoc = BINARY_INFIX[type(f)]
        if isinstance(f, Until) and not f.interval.is_default:
            symbol += _interval_text(f.interval, "inf")
        left_min = prec if assoc == "left" else prec + 1
        right_min = prec + 1 if assoc == "left" else prec
        return f"{wrap(f.left, left_min)} {symbol} {wrap(f.right, right_min)}"
    raise TypeError(f"not an STL formula: {f!r}")


def to_preorder(f: Formula) -> list[str]:
    """The paper's pre-order token list, e.g. ``['and', 'finally', 'enter(room1)', ...]``."""
    out: list[str] = []
    stack: list[Formula] = [f]
    while stack:
        node = stack.pop()
        if isinstance(node, (Enter, NotEnter, Prop)):
            out.append(atom_text(node))
            continue
        if type(node) not in PREORDER_WORD:
            raise TypeError(f"not an STL formula: {node!r}")
        word = PREORDER_WORD[type(node)]
        interval = getattr(node, "interval", None)
        if interval is not None and not interval.is_default:
            word += " " + _interval_text(interval, "infinite")
        out.append(word)
        stack.extend(reversed(node.children()))
    return out


__all__ = ["atom_text", "to_infix", "to_preorder"]
