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
    Equiv,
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
    """An equivalent formula in the shape the planner reads best.

    * negations pushed down to the atoms (``!G !a`` as ``F a``, ``!(a | b)`` as
      ``!a & !b``, ``!(a -> b)`` as ``a & !b``, ``!(a <-> b)`` as
      ``a & !b | !a & b``, ``not_enter(a)`` as ``!enter(a)``);
    * a disjunction of state conditions (no temporal operator) and temporal
      parts as a response: ``!a | F[0,5] b`` as ``a -> F[0,5] b``, ``a | F b``
      as ``!a -> F b``;
    * the top-level conjunction flattened: ``G[a,b] (x & y)`` as ``G[a,b] x &
      G[a,b] y``, ``each_agent(x & y)`` as ``each_agent(x) & each_agent(y)``, a
      top-level ``F[0,T]`` with T at least the horizon as ``F``, repeated
      conjuncts once, the conjuncts in one canonical order (by their text), so
      that formulas differing only in the order of their conjuncts read alike.

    Every step keeps the exact robustness of every plan within the horizon (min and
    max swap under negation and distribute over windows; ``a -> b`` is ``max(-a, b)``;
    a window reaching past the plan is clipped at its end), so a planner may read and
    score this form while plans are still verified against the formula as given.
    """
    found = {part for c in conjuncts(formula) for part in _split(_push(c, False), horizon)}
    parts = sorted(found, key=str)
    out = parts[0]
    for part in parts[1:]:
        out = And(out, part)
    return out


def is_state(formula: Formula) -> bool:
    """Whether ``formula`` speaks of one instant only (no temporal operator, no
    ``each_agent``)."""
    return not any(isinstance(n, (Finally, Globally, Until, EachAgent)) for n in formula.walk())


def _chain(node: Formula, cls: type) -> list[Formula]:
    """Operands of a ``cls`` chain (And or Or), left to right."""
    out: list[Formula] = []
    stack = [node]
    while stack:
        cur = stack.pop()
        if type(cur) is cls:
            stack += [cur.right, cur.left]  # type: ignore[attr-defined]
        else:
            out.append(cur)
    return out


def _join(parts: list[Formula], cls: type) -> Formula:
    out = parts[0]
    for p in parts[1:]:
        out = cls(out, p)
    return out


def _push(node: Formula, negated: bool) -> Formula:
    """``node`` (negated when asked) with negations on atoms only, where the language has
    a dual (``U`` and ``each_agent`` have none: a negation stays above them)."""
    if isinstance(node, Not):
        return _push(node.arg, not negated)
    if isinstance(node, Enter):
        return Not(node) if negated else node
    if isinstance(node, NotEnter):
        atom = Enter(node.region, node.agent)
        return atom if negated else Not(atom)
    if isinstance(node, (And, Or)):
        disjunction = isinstance(node, Or) != negated
        kind = Or if disjunction else And
        kids = []
        for c in _chain(node, type(node)):
            kids += _chain(_push(c, negated), kind)
        if disjunction:
            return _response(kids)
        return _join(kids, And)
    if isinstance(node, Implies):
        if negated:  # a & !b, flattened like any conjunction
            return _push(And(node.left, Not(node.right)), False)
        return Implies(_push(node.left, False), _push(node.right, False))
    if isinstance(node, Equiv):
        a, b = node.left, node.right
        if negated:  # a & !b | !a & b, flattened like any disjunction
            return _push(Or(And(a, Not(b)), And(Not(a), b)), False)
        return Equiv(_push(a, False), _push(b, False))
    if isinstance(node, (Finally, Globally)):
        dual = Globally if isinstance(node, Finally) else Finally
        return (dual if negated else type(node))(_push(node.arg, negated), node.interval)
    kids = [_push(c, False) for c in node.children()]
    out = rebuild(node, kids) if kids else node
    return Not(out) if negated else out


def _response(kids: list[Formula]) -> Formula:
    """A disjunction, as ``premise -> conclusion`` where some operands are state
    conditions (the premise is their negation) and others are temporal."""
    now = [k for k in kids if is_state(k)]
    later = [k for k in kids if not is_state(k)]
    if not now or not later:
        return _join(kids, Or)
    return Implies(_push(_join(now, Or), True), _join(later, Or))


def _split(part: Formula, horizon: float) -> list[Formula]:
    """A top-level conjunct as the conjuncts it is the min of."""
    if isinstance(part, And):
        return [q for k in _chain(part, And) for q in _split(k, horizon)]
    if isinstance(part, Globally) and isinstance(part.arg, And):
        return [
            q for k in _chain(part.arg, And) for q in _split(Globally(k, part.interval), horizon)
        ]
    if isinstance(part, EachAgent):
        return [EachAgent(q) for q in _split(part.arg, horizon)]
    if isinstance(part, Finally) and part.interval.start == 0.0 and part.interval.end >= horizon:
        return [Finally(part.arg)]
    return [part]
