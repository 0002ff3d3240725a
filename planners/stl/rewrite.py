"""Rewrites of formulas: bottom-up transforms and an equivalent normal form.

These are general operations on :mod:`planners.stl.formula` trees, used by the
planner (which searches and optimises a normal form of the formula it was
given), by the benchmarks (which rewrite reference formulas into other shapes)
and by anything else that needs to map a formula node by node.
"""

from __future__ import annotations

from collections.abc import Callable

from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Finally,
    Formula,
    Globally,
    Implies,
    Not,
    NotEnter,
    Or,
    Until,
    conjuncts,
)


def rebuild(node: Formula, kids: list[Formula]) -> Formula:
    """``node`` with its children replaced by ``kids`` (same operator and interval)."""
    if isinstance(node, Until):
        return Until(kids[0], kids[1], node.interval)
    if isinstance(node, (Finally, Globally)):
        return type(node)(kids[0], node.interval)
    if isinstance(node, (Not, EachAgent)):
        return type(node)(kids[0])
    if kids:
        return type(node)(kids[0], kids[1])  # type: ignore[call-arg]
    return node


def transform(formula: Formula, fn: Callable[[Formula], Formula | None]) -> Formula:
    """Bottom-up rewrite: ``fn`` sees each node with its children already rewritten and
    returns a replacement or None (keep)."""
    kids = [transform(c, fn) for c in formula.children()]
    node = rebuild(formula, kids) if kids else formula
    out = fn(node)
    return node if out is None else out


def without_agents(formula: Formula) -> Formula:
    """``formula`` with every atom's agent index dropped."""
    return transform(
        formula, lambda n: type(n)(n.region) if isinstance(n, (Enter, NotEnter)) else None
    )


def normal_form(formula: Formula, horizon: float) -> Formula:
    """The formula with negations pushed down to the atoms (``!G !a`` as ``F a``,
    ``!(a | b)`` as ``!a & !b``, ``!(a -> b)`` as ``a & !b``) and a top-level
    ``F[0,T]`` with T at least the horizon as ``F``.

    Both keep the exact robustness of every plan within the horizon (min and max
    swap under negation; a window reaching past the plan is clipped at its end), so
    a planner may read and score this form while plans are still verified against
    the formula as given; it reads visits and windows the way the references write
    them.
    """

    def push(node: Formula, negated: bool) -> Formula:
        if isinstance(node, Not):
            return push(node.arg, not negated)
        if isinstance(node, (Enter, NotEnter)):
            return Not(node) if negated else node
        if isinstance(node, (And, Or)):
            kind = type(node) if not negated else (Or if isinstance(node, And) else And)
            return kind(push(node.left, negated), push(node.right, negated))
        if isinstance(node, Implies):
            if negated:
                return And(push(node.left, False), push(node.right, True))
            return Implies(push(node.left, False), push(node.right, False))
        if isinstance(node, (Finally, Globally)):
            dual = Globally if isinstance(node, Finally) else Finally
            return (dual if negated else type(node))(push(node.arg, negated), node.interval)
        kids = [push(c, False) for c in node.children()]
        out = rebuild(node, kids) if kids else node
        return Not(out) if negated else out

    def top(part: Formula) -> Formula:
        if (
            isinstance(part, Finally)
            and part.interval.start == 0.0
            and part.interval.end >= horizon
        ):
            return Finally(part.arg)
        return part

    parts = [top(push(c, False)) for c in conjuncts(formula)]
    out = parts[0]
    for part in parts[1:]:
        out = And(out, part)
    return out
