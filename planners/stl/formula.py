"""The STL abstract syntax tree.

Formulas are immutable, hashable dataclasses that compare by value, so two
formulas parsed from different texts are equal exactly when they mean the same
tree. Binary connectives stay binary (as in the paper's pre-order lists), which
keeps both text forms round-tripping exactly; evaluators flatten chains.

Compose in Python with ``&``, ``|``, ``~`` and ``>>`` (implies)::

    from planners.stl import Enter, F, G
    spec = F(Enter("Kitchen"), 0, 10) & G(~Enter("LivingRoom"))
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

INF = math.inf


@dataclass(frozen=True)
class Interval:
    """A time window ``[start, end]`` in seconds, relative to the evaluation time.

    ``end = inf`` means "until the horizon" (the end of the trajectory); the
    default ``[0, inf]`` is what a temporal operator without an interval means.
    """

    start: float = 0.0
    end: float = INF

    def __post_init__(self) -> None:
        start, end = float(self.start), float(self.end)
        if math.isnan(start) or math.isnan(end):
            raise ValueError(f"interval [{start},{end}]: bounds must be numbers")
        if start < 0 or start == INF:
            raise ValueError(f"interval [{start},{end}]: start must be finite and >= 0")
        if start > end:
            raise ValueError(f"interval [{start},{end}]: start after end")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)

    @property
    def is_default(self) -> bool:
        return self.start == 0.0 and self.end == INF

    def __str__(self) -> str:
        return f"[{format_number(self.start)},{format_number(self.end)}]"


ALWAYS = Interval()


def format_number(x: float, digits: int | None = None) -> str:
    """A number as text: by default the shortest that reads back as exactly ``x``.

    With ``digits``, as people write it instead: rounded to at most that many
    decimals, no trailing zeros, no ``-0`` (six significant digits, as ``:g``).
    ``inf`` either way for infinity.
    """
    if digits is not None:
        return f"{round(float(x), digits) + 0.0:g}"
    if x == INF:
        return "inf"
    if float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(float(x))


class Formula:
    """Base class of every STL node."""

    __slots__ = ()

    def children(self) -> tuple[Formula, ...]:
        return ()

    def __and__(self, other: Formula) -> Formula:
        return And(self, other)

    def __or__(self, other: Formula) -> Formula:
        return Or(self, other)

    def __invert__(self) -> Formula:
        return Not(self)

    def __rshift__(self, other: Formula) -> Formula:
        return Implies(self, other)

    def walk(self) -> Iterator[Formula]:
        """Every distinct node once, parents before children where the tree allows.

        Iterative and by identity, so deep trees and shared subtrees (a formula
        built as ``f = f & f``) cost their distinct nodes, not their paths.
        """
        seen: set[int] = set()
        stack: list[Formula] = [self]
        while stack:
            node = stack.pop()
            if id(node) in seen:
                continue
            seen.add(id(node))
            yield node
            stack.extend(reversed(node.children()))

    def regions(self) -> frozenset[str]:
        """Names of the regions the formula mentions."""
        return _facts(self)[0]

    def agents(self) -> frozenset[int]:
        """Agent indices named explicitly by indexed predicates."""
        return _facts(self)[1]

    def propositions(self) -> frozenset[str]:
        """Names of placeholder propositions (``prop_1``) still to be substituted."""
        return _facts(self)[2]

    def depth(self) -> int:
        """Height of the tree (a predicate has depth 1)."""
        return _facts(self)[3]

    def __str__(self) -> str:
        from planners.stl.printer import to_infix

        return to_infix(self)


# --- atoms -----------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class Enter(Formula):
    """The robot (``agent`` given) or some robot (``agent=None``) is inside ``region``."""

    region: str
    agent: int | None = None

    def __repr__(self) -> str:
        return f"Enter({self.region!r}{'' if self.agent is None else f', {self.agent}'})"


@dataclass(frozen=True, repr=False)
class NotEnter(Formula):
    """The robot (``agent`` given) or every robot (``agent=None``) is outside ``region``."""

    region: str
    agent: int | None = None

    def __repr__(self) -> str:
        return f"NotEnter({self.region!r}{'' if self.agent is None else f', {self.agent}'})"


@dataclass(frozen=True, repr=False)
class Prop(Formula):
    """A placeholder proposition (``prop_1``), as NL2TL-style lifted translations use.

    It has no meaning of its own: replace it with :func:`substitute` before
    evaluating or planning.
    """

    name: str

    def __repr__(self) -> str:
        return f"Prop({self.name!r})"


# --- connectives -----------------------------------------------------------


@dataclass(frozen=True, repr=False)
class Not(Formula):
    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)

    def __repr__(self) -> str:
        return f"Not({self.arg!r})"


@dataclass(frozen=True, repr=False)
class _Binary(Formula):
    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.left!r}, {self.right!r})"


class And(_Binary):
    pass


class Or(_Binary):
    pass


class Implies(_Binary):
    pass


class Equiv(_Binary):
    """Both sides hold or neither does (the paper's ``equal``)."""


@dataclass(frozen=True, repr=False)
class EachAgent(Formula):
    """``arg`` holds for every agent, with its bare predicates bound to that agent."""

    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)

    def __repr__(self) -> str:
        return f"EachAgent({self.arg!r})"


# --- temporal operators ------------------------------------------------------


@dataclass(frozen=True, repr=False)
class _Temporal(Formula):
    arg: Formula
    interval: Interval = field(default=ALWAYS)

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)

    def __repr__(self) -> str:
        extra = "" if self.interval.is_default else f", {self.interval}"
        return f"{type(self).__name__}({self.arg!r}{extra})"


class Finally(_Temporal):
    """``arg`` holds at some time in the window."""


class Globally(_Temporal):
    """``arg`` holds at every time in the window."""


@dataclass(frozen=True, repr=False)
class Until(Formula):
    """``right`` holds at some time in the window and ``left`` at every earlier sample."""

    left: Formula
    right: Formula
    interval: Interval = field(default=ALWAYS)

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)

    def __repr__(self) -> str:
        extra = "" if self.interval.is_default else f", {self.interval}"
        return f"Until({self.left!r}, {self.right!r}{extra})"


# --- structure shared by the evaluators ------------------------------------------


_Facts = tuple[frozenset, frozenset, frozenset, int]  # regions, agents, props, depth


def _facts(root: Formula) -> _Facts:
    """Regions, agents, placeholders and depth of a node, computed once per node.

    Formulas are immutable, so the facts are kept on each node (outside its
    fields: equality, hashing and printing ignore them); evaluators ask for
    them on every call, and a shared subtree is visited once.
    """
    done = getattr(root, "_facts", None)
    if done is not None:
        return done
    stack = [root]
    while stack:
        node = stack[-1]
        if getattr(node, "_facts", None) is not None:
            stack.pop()
            continue
        kids = node.children()
        pending = [c for c in kids if getattr(c, "_facts", None) is None]
        if pending:
            stack.extend(pending)
            continue
        if isinstance(node, (Enter, NotEnter)):
            agents = frozenset() if node.agent is None else frozenset([node.agent])
            facts: _Facts = (frozenset([node.region]), agents, frozenset(), 1)
        elif isinstance(node, Prop):
            facts = (frozenset(), frozenset(), frozenset([node.name]), 1)
        else:
            parts = [c._facts for c in kids]  # type: ignore[attr-defined]
            facts = (
                frozenset().union(*(p[0] for p in parts)),
                frozenset().union(*(p[1] for p in parts)),
                frozenset().union(*(p[2] for p in parts)),
                1 + max((p[3] for p in parts), default=0),
            )
        object.__setattr__(node, "_facts", facts)
        stack.pop()
    return root._facts  # type: ignore[attr-defined]


def postorder(root: Formula) -> list[Formula]:
    """Distinct nodes, each after all of its children (iterative, by identity)."""
    out: list[Formula] = []
    done: set[int] = set()
    stack: list[tuple[Formula, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if id(node) in done:
            continue
        if expanded:
            done.add(id(node))
            out.append(node)
            continue
        stack.append((node, True))
        stack.extend((c, False) for c in reversed(node.children()) if id(c) not in done)
    return out


def chain_operands(node: Formula) -> list[tuple[Formula, int]]:
    """Operands of an and-chain or or-chain, flattened: ``(operand, times it occurs)``.

    Distinct operands (by identity) in left-to-right order of first occurrence,
    with their multiplicity in the fully expanded chain, so ``f & f & g`` gives
    ``[(f, 2), (g, 1)]`` and a chain that shares sub-chains costs its distinct
    nodes, not its paths. Min and max ignore the counts; log-sum-exp needs them.
    """
    cls = type(node)
    leaves: dict[int, Formula] = {}
    chain: set[int] = set()
    shared = False
    stack = [node]
    while stack:
        cur = stack.pop()
        if type(cur) is not cls:
            shared = shared or id(cur) in leaves
            leaves.setdefault(id(cur), cur)
        elif id(cur) not in chain:
            chain.add(id(cur))
            stack.extend((cur.right, cur.left))  # type: ignore[attr-defined]
        else:
            shared = True
    if not shared:  # a plain tree: every operand once
        return [(leaf, 1) for leaf in leaves.values()]
    counts = {id(node): 1}
    leaf_counts = dict.fromkeys(leaves, 0)
    inner = [n for n in postorder(node) if id(n) in chain and type(n) is cls]
    for cur in reversed(inner):  # every chain node before its chain children
        c = counts[id(cur)]
        for kid in (cur.left, cur.right):  # type: ignore[attr-defined]
            target = counts if type(kid) is cls else leaf_counts
            target[id(kid)] = target.get(id(kid), 0) + c
    return [(leaf, leaf_counts[key]) for key, leaf in leaves.items()]


def conjuncts(formula: Formula, *, split_each_agent: bool = False) -> list[Formula]:
    """The parts of a top-level and-chain, left to right (the formula itself if it is none).

    With ``split_each_agent``, ``each_agent(a & b)`` also splits into
    ``each_agent(a)`` and ``each_agent(b)`` (the same meaning: min commutes).
    A part shared by identity is listed once.
    """
    out: list[Formula] = []
    seen: set[int] = set()
    stack = [formula]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, And):
            stack.extend((node.right, node.left))
        elif split_each_agent and isinstance(node, EachAgent) and isinstance(node.arg, And):
            stack.extend((EachAgent(node.arg.right), EachAgent(node.arg.left)))
        else:
            out.append(node)
    return out


# --- convenience constructors -------------------------------------------------


def _interval(a: float | None, b: float | None) -> Interval:
    if a is None and b is None:
        return ALWAYS
    return Interval(0.0 if a is None else a, INF if b is None else b)


def F(arg: Formula, a: float | None = None, b: float | None = None) -> Finally:
    """``F[a,b] arg``; no bounds means the whole horizon."""
    return Finally(arg, _interval(a, b))


def G(arg: Formula, a: float | None = None, b: float | None = None) -> Globally:
    """``G[a,b] arg``; no bounds means the whole horizon."""
    return Globally(arg, _interval(a, b))


def U(left: Formula, right: Formula, a: float | None = None, b: float | None = None) -> Until:
    """``left U[a,b] right``; no bounds means the whole horizon."""
    return Until(left, right, _interval(a, b))


def substitute(formula: Formula, mapping: dict[str, Formula]) -> Formula:
    """Replace placeholder propositions by formulas (NL2TL's second stage).

    Raises ``KeyError`` naming the first proposition the mapping lacks.
    """

    def sub(node: Formula) -> Formula:
        if isinstance(node, Prop):
            if node.name not in mapping:
                raise KeyError(f"no formula given for proposition {node.name!r}")
            return mapping[node.name]
        if isinstance(node, (Not, EachAgent)):
            return type(node)(sub(node.arg))
        if isinstance(node, _Binary):
            return type(node)(sub(node.left), sub(node.right))
        if isinstance(node, _Temporal):
            return type(node)(sub(node.arg), node.interval)
        if isinstance(node, Until):
            return Until(sub(node.left), sub(node.right), node.interval)
        return node

    return sub(formula)


__all__ = [
    "ALWAYS",
    "INF",
    "And",
    "EachAgent",
    "Enter",
    "Equiv",
    "F",
    "Finally",
    "Formula",
    "G",
    "Globally",
    "Implies",
    "Interval",
    "Not",
    "NotEnter",
    "Or",
    "Prop",
    "U",
    "Until",
    "chain_operands",
    "conjuncts",
    "format_number",
    "postorder",
    "substitute",
]
