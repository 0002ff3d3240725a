"""Rewrites of a formula into other shapes with the same meaning, as a model might write it.

A translator that understood the task may still write the reference formula in
another shape: conjuncts in another order, one ``G !(a | b)`` for two
avoidances, an implication as a disjunction, an unbounded ``F`` as
``F[0,T]`` with the time limit, ``F`` as ``!G!``, an ``each_agent`` split over
its conjuncts. Each of those is equivalent to the original on every plan that
ends within the horizon. One more, ``F (a & F b)`` written as ``F a & F b &
(!b U a)``, is the usual reading of "a, then b" and is *stronger* (it also
forbids b before the first a); it is reported as its own kind.
"""

from __future__ import annotations

from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Finally,
    Formula,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    Until,
    conjuncts,
)
from planners.stl.rewrite import transform


def join(parts: list[Formula]) -> Formula:
    """The conjunction of ``parts``, left to right."""
    out = parts[0]
    for p in parts[1:]:
        out = And(out, p)
    return out


def reorder(formula: Formula, horizon: float) -> Formula:
    """The top-level conjuncts in reverse order."""
    return join(conjuncts(formula)[::-1])


def merge_avoidances(formula: Formula, horizon: float) -> Formula:
    """Every top-level ``G !a`` (or ``G not_enter(a)``) merged into one ``G !(a | b | ...)``."""
    parts = conjuncts(formula)
    avoided, rest = [], []
    for p in parts:
        if isinstance(p, Globally) and p.interval.is_default:
            arg = p.arg
            if isinstance(arg, Not) and isinstance(arg.arg, Enter):
                avoided.append(arg.arg)
                continue
            if isinstance(arg, NotEnter):
                avoided.append(Enter(arg.region, arg.agent))
                continue
        rest.append(p)
    if len(avoided) < 2:
        return formula
    anyof = avoided[0]
    for a in avoided[1:]:
        anyof = Or(anyof, a)
    return join([*rest, Globally(Not(anyof))])


def implication_as_or(formula: Formula, horizon: float) -> Formula:
    """Every ``a -> b`` as ``!a | b``."""
    return transform(
        formula, lambda n: Or(Not(n.left), n.right) if isinstance(n, Implies) else None
    )


def windowed_finally(formula: Formula, horizon: float) -> Formula:
    """Every top-level unbounded ``F`` as ``F[0,T]``, T the time limit."""
    window = Interval(0.0, float(horizon))

    def top(p: Formula) -> Formula:
        if isinstance(p, Finally) and p.interval.is_default:
            return Finally(p.arg, window)
        return p

    return join([top(p) for p in conjuncts(formula)])


def finally_as_not_globally(formula: Formula, horizon: float) -> Formula:
    """Every top-level ``F phi`` as ``!G !phi``."""
    return join(
        [
            Not(Globally(Not(p.arg), p.interval)) if isinstance(p, Finally) else p
            for p in conjuncts(formula)
        ]
    )


def split_each_agent(formula: Formula, horizon: float) -> Formula:
    """``each_agent(a & b)`` as ``each_agent(a) & each_agent(b)``, and ``each_agent`` over a
    single conjunct folded into the top-level conjunction."""

    def fn(n: Formula) -> Formula | None:
        if isinstance(n, EachAgent) and isinstance(n.arg, And):
            return And(EachAgent(n.arg.left), EachAgent(n.arg.right))
        return None

    return transform(formula, fn)


def ordering_as_until(formula: Formula, horizon: float) -> Formula:
    """Every top-level ``F (a & F b)`` as ``F a & F b & (!b U a)`` (stronger: no b before a)."""
    out: list[Formula] = []
    for p in conjuncts(formula):
        if isinstance(p, Finally) and p.interval.is_default and isinstance(p.arg, And):
            a, later = p.arg.left, p.arg.right
            if isinstance(later, Finally) and later.interval.is_default:
                b = later.arg
                out += [Finally(a), Finally(b), Until(Not(b), a)]
                continue
        out.append(p)
    return join(out)


EQUIVALENT = {
    "reorder": reorder,
    "merge G!": merge_avoidances,
    "-> as |": implication_as_or,
    "F as F[0,T]": windowed_finally,
    "F as !G!": finally_as_not_globally,
    "each_agent split": split_each_agent,
}
"""Rewrites with the same meaning on every plan within the horizon."""

STRONGER = {"F(a & F b) as until": ordering_as_until}


def rewrites(formula: Formula, horizon: float) -> dict[str, Formula]:
    """Every rewrite that changes ``formula``, by name, plus "all" (every equivalent one
    applied in turn) where that differs from each single one."""
    out: dict[str, Formula] = {}
    for name, fn in {**EQUIVALENT, **STRONGER}.items():
        new = fn(formula, horizon)
        if new != formula:
            out[name] = new
    combined = formula
    for fn in EQUIVALENT.values():
        combined = fn(combined, horizon)
    if combined != formula and combined not in out.values():
        out["all equivalent"] = combined
    return out
