"""Closed-form online robustness: O(1) amortised per sample for the nestings tasks use.

:class:`ClosedMonitor` is the engine behind :class:`planners.stl.OnlineMonitor`
for every formula built from

* predicates and Boolean operators (``each_agent`` included), evaluated for a
  batch of new samples at once with numpy;
* unbounded ``F``, ``G`` and ``U`` (interval ``[0, inf]``) nested in each other
  and in Boolean operators to any depth (``F (A & F B)``, ``G (P -> F Q)``,
  ``G (P -> (A U B))``, ``F (A & G B)``);
* at the top (under Boolean operators only), a temporal operator of any
  interval over a formula without temporal operators (``F[2,5] A``,
  ``A U[0,3] B``), and an unbounded ``G`` (or ``F``) over a formula whose
  temporal operators are windows ``F[0,b]`` / ``G[0,b]`` of predicates
  (Rover's ``G (P -> F[0,5] Q)``).

Anything else (windows nested elsewhere, windows that start after 0 inside
another operator, placeholder propositions) is left to the general monitor.

**Unbounded nesting: max-min algebra in the unseen future.** The value at
sample ``j`` of an unbounded operator over the samples so far depends on the
future only through the operator's own value at the next sample, ``u``:
``F phi`` at j is ``max(max phi[j..n), u)``, ``G`` the same with min, and the
rtamt-style until ``phi U psi`` is ``max(psi_j, min(phi_j, u))`` one sample at
a time (Deshmukh, Donze, Ghosh, Jin, Juniwal and Seshia, "Robust online
monitoring of signal temporal logic", Formal Methods in System Design 51,
2017, monitor a formula's value as a function of the unseen part of the
trace; here that function is exact, not an interval). So each node's value at
the newest sample is a lattice polynomial in one variable per unbounded
operator below it, kept in disjunctive normal form (``max`` over terms
``min(c, literals)``, at most ``2^literals`` terms); the formula's value at
``t = 0`` is one such polynomial. A new sample substitutes every variable by
the operator's recursion (``u := max(phi_n, u')`` for ``F``), and the value so
far is the polynomial with every variable at its empty-future value (``-inf``
for ``F`` and ``U``, ``+inf`` for ``G``). For ``F (A & F B)`` this is the
closed update ``rho' = max(rho, min(max A so far, b_new), min(a_new, b_new))``.
The cost per sample depends on the formula, never on the trajectory's length.

**Top-level operators over predicates** keep a running max, min or until
state (``max over i of min(psi_i, min phi[0, i))``), vectorised over a batch.

**Windows inside a top-level G: monotonic wedges.** The window values
``F[0,b] q`` of samples whose window has closed come exact from Lemire's
streaming maximum ("Streaming maximum-minimum filter using no more than three
comparisons per element", Nordic Journal of Computing 13, 2006; the
monotonic-deque form of rtamt's bounded online operators), amortised O(1) per
sample; ``G`` folds them into a running min. A sample whose window is still
open sees every later sample, so its window value equals the unbounded
``F q`` there: the open part is the polynomial monitor of the formula with the
windows widened. Widening only raises the windows' values (``F``; ``G``
windows only lower them, and they must occur negated), so for the samples
already closed the widened terms are no smaller than the exact ones and the
running min of both is exact. ``F`` over ``G[0,b]`` windows is the mirror
image.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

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
    chain_operands,
)
from planners.stl.signals import TIME_TOL, Box

INF = math.inf
#: Literal ``2 v`` is variable v (an unbounded operator's value at the next sample),
#: ``2 v + 1`` its negation; a polynomial is the max over terms of ``min(c, literals)``.
Key = tuple[int, int | None]


class Unsupported(Exception):
    """The formula is outside what the closed forms cover (the general monitor takes it)."""


# --- lattice polynomials, as generated code ------------------------------------------------


class _Code:
    """Straight-line code over named values: ``mx``/``mn``/``neg`` emit one line each.

    A polynomial here is ``{frozenset(literals): name}`` with the coefficients as
    names in the generated code; the term sets depend only on the formula, so the
    code is generated once and runs on floats (one robot set) or numpy arrays
    (many environments at once).
    """

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.count = 0
        self.memo: dict[tuple[str, str, str], str] = {}

    def _emit(self, op: str, a: str, b: str = "") -> str:
        key = (op, a, b) if op == "neg" or a <= b else (op, b, a)
        got = self.memo.get(key)
        if got is None:
            got = f"v{self.count}"
            self.count += 1
            self.lines.append(f"{got} = {op.upper()}({a}, {b})" if b else f"{got} = -{a}")
            self.memo[key] = got
        return got

    def mx(self, a: str, b: str) -> str:
        if a == b or b == "NINF" or a == "INF":
            return a
        if a == "NINF" or b == "INF":
            return b
        return self._emit("mx", a, b)

    def mn(self, a: str, b: str) -> str:
        if a == b or b == "INF" or a == "NINF":
            return a
        if a == "INF" or b == "NINF":
            return b
        return self._emit("mn", a, b)

    def neg(self, a: str) -> str:
        if a in ("INF", "NINF"):
            return "NINF" if a == "INF" else "INF"
        return self._emit("neg", a)

    # polynomials
    def pmax(self, a: dict, b: dict) -> dict:
        out = dict(a)
        for s, c in b.items():
            out[s] = self.mx(out[s], c) if s in out else c
        return out

    def pmin(self, a: dict, b: dict) -> dict:
        out: dict = {}
        for s, c in a.items():
            for t, d in b.items():
                u, v = s | t, self.mn(c, d)
                if v != "NINF":
                    out[u] = self.mx(out[u], v) if u in out else v
        return out

    def pneg(self, a: dict) -> dict:
        """``-a``: the max-min form of ``min over terms of max(-c, negated literals)``."""
        out: dict = {frozenset(): "INF"}
        for s, c in a.items():
            clause = {frozenset(): self.neg(c)}
            for lit in s:
                clause[frozenset((lit ^ 1,))] = "INF"
            out = self.pmin(out, clause)
        return out

    def substitute(self, a: dict, subs: Callable[[int], dict]) -> dict:
        """Every literal ``l`` replaced by ``subs(l)``."""
        out: dict = {}
        for s, c in a.items():
            term = {frozenset(): c}
            for lit in sorted(s):
                term = self.pmin(term, subs(lit))
            out = self.pmax(out, term)
        return out

    def function(self, args: list[str], results: list[str], vector: bool) -> Callable:
        """The code as ``f(*args) -> list of results`` on floats or (``vector``) arrays."""
        if vector:
            mx, mn = "np.maximum({}, {})", "np.minimum({}, {})"
        else:
            mx, mn = "({0} if {0} >= {1} else {1})", "({0} if {0} <= {1} else {1})"
        body = []
        for line in self.lines:
            name, expr = line.split(" = ", 1)
            if expr.startswith(("MX(", "MN(")):
                x, y = expr[3:-1].split(", ")
                expr = (mx if expr.startswith("MX") else mn).format(x, y)
            body.append(f"    {name} = {expr}")
        src = f"def f({', '.join(args)}):\n" + "\n".join(body)
        src += f"\n    return [{', '.join(results)}]\n"
        scope: dict[str, Any] = {"np": np, "INF": INF, "NINF": -INF}
        exec(compile(src, "<closed_form>", "exec"), scope)
        return scope["f"]


def _combine_float(node: Formula, kids: list[float]) -> float:
    """A Boolean node's value from its operands' (floats)."""
    if isinstance(node, Not):
        return -kids[0]
    if isinstance(node, (And, EachAgent)):
        return min(kids)
    if isinstance(node, Or):
        return max(kids)
    left, right = kids
    imp = max(-left, right)
    return imp if isinstance(node, Implies) else min(imp, max(left, -right))


def _combine_poly(code: _Code, node: Formula, kids: list[dict]) -> dict:
    """A Boolean node's polynomial from its operands'."""
    if isinstance(node, Not):
        return code.pneg(kids[0])
    if isinstance(node, (And, EachAgent, Or)):
        out = kids[0]
        for k in kids[1:]:
            out = code.pmax(out, k) if isinstance(node, Or) else code.pmin(out, k)
        return out
    left, right = kids
    imp = code.pmax(code.pneg(left), right)
    return imp if isinstance(node, Implies) else code.pmin(imp, code.pmax(left, code.pneg(right)))


# --- the formula's structure ------------------------------------------------------------


def _is_temporal(node: Formula) -> bool:
    return isinstance(node, (Finally, Globally, Until))


def _unbounded(node: Formula) -> bool:
    return node.interval.start == 0.0 and math.isinf(node.interval.end)  # type: ignore[attr-defined]


def _kids(node: Formula, bound: int | None, n_agents: int) -> list[tuple[Formula, int | None]]:
    if isinstance(node, EachAgent):
        return [(node.arg, i) for i in range(n_agents)]
    if isinstance(node, (And, Or)):
        return [(c, bound) for c, _ in chain_operands(node)]
    return [(c, bound) for c in node.children()]


class _Static:
    """Values of temporal-free subformulas on a batch of new samples (numpy).

    Each subformula asked for once becomes a step of a flat plan, run for every
    batch in one loop; equal subformulas (also distinct objects) share a step.
    """

    def __init__(self, boxes: dict[str, Box], n_agents: int) -> None:
        self.boxes, self.n_agents = boxes, n_agents
        self.cache: list[np.ndarray] = []
        self.xs: list[np.ndarray] = []
        self.ys: list[np.ndarray] = []
        self.plan: list[tuple] = []
        self._slot: dict[tuple[int, int | None], int] = {}  # (id, bound) -> plan step
        self._by_value: dict[tuple[Formula, int | None], int] = {}
        self._keep: list[Formula] = []  # the objects whose ids are keys above

    def load(self, xs: list[np.ndarray], ys: list[np.ndarray]) -> None:
        """Compute every planned value on these samples."""
        self.xs, self.ys = xs, ys
        self.cache = []
        for step in self.plan:
            self.cache.append(self._run(step))

    def value(self, node: Formula, bound: int | None) -> np.ndarray:
        slot = self.slot(node, bound)
        while len(self.cache) <= slot:  # planned after this batch was loaded
            self.cache.append(self._run(self.plan[len(self.cache)]))
        return self.cache[slot]

    def slot(self, node: Formula, bound: int | None) -> int:
        got = self._slot.get((id(node), bound))
        if got is not None:
            return got
        got = self._by_value.get((node, bound))
        if got is None:
            got = self._by_value[(node, bound)] = self._add(node, bound)
        self._slot[(id(node), bound)] = got
        self._keep.append(node)
        return got

    def _add(self, node: Formula, bound: int | None) -> int:
        if isinstance(node, (Enter, NotEnter)):
            agent = node.agent if node.agent is not None else bound
            agents = tuple(range(self.n_agents)) if agent is None else (agent,)
            step: tuple = ("pred", self.boxes[node.region], agents, isinstance(node, NotEnter))
        else:
            kids = tuple(self.slot(c, b) for c, b in _kids(node, bound, self.n_agents))
            if isinstance(node, Not):
                step = ("neg", kids)
            elif isinstance(node, (And, EachAgent)):
                step = ("min", kids)
            elif isinstance(node, Or):
                step = ("max", kids)
            else:
                step = ("imp" if isinstance(node, Implies) else "equiv", kids)
        self.plan.append(step)
        return len(self.plan) - 1

    def _run(self, step: tuple) -> np.ndarray:
        kind = step[0]
        if kind == "pred":
            x0, x1, y0, y1 = step[1]
            inside = None
            for i in step[2]:
                x, y = self.xs[i], self.ys[i]
                m = np.minimum(np.minimum(x - x0, x1 - x), np.minimum(y - y0, y1 - y))
                inside = m if inside is None else np.maximum(inside, m)
            return -inside if step[3] else inside
        kids = [self.cache[k] for k in step[1]]
        if kind == "neg":
            return -kids[0]
        if kind in ("min", "max"):
            if len(kids) == 1:
                return kids[0]
            return (np.minimum if kind == "min" else np.maximum).reduce(kids)
        left, right = kids
        out = np.maximum(-left, right)
        return out if kind == "imp" else np.minimum(out, np.maximum(left, -right))


# --- the engines for one top-level temporal operator ----------------------------------------


#: Generated functions by (formula, bound agent, robots): equal formulas share them.
_GENERATED: dict[tuple[Formula, int | None, int], tuple] = {}


class _PolyEngine:
    """Unbounded operators nested to any depth: the value at t = 0 as a polynomial.

    The state is the polynomial's coefficients over a fixed family of term sets
    (closed under the per-sample substitution); two generated functions give
    the first sample's state and fold one more sample in.
    """

    def __init__(self, root: Formula, bound: int | None, owner: ClosedMonitor) -> None:
        self.owner = owner
        self.order: list[tuple[Key, Formula, list[Key]]] = []
        self.var: dict[Key, int] = {}
        self.neutral: list[float] = []
        self.static_leaves: dict[Key, tuple[Formula, int | None]] = {}
        self.seen: set[Key] = set()
        self.root_key = self._walk(root, bound)
        self.leaf_keys = list(self.static_leaves)
        cache_key = (root, bound, owner.n_agents)
        got = _GENERATED.get(cache_key)
        if got is None:
            self._generate()
            if len(_GENERATED) >= 256:
                _GENERATED.pop(next(iter(_GENERATED)))
            got = _GENERATED[cache_key] = (self.first, self.step, self.live, len(self.family))
        self.first, self.step, self.live, self.size = got
        self.state: list[float] | None = None

    def _walk(self, node: Formula, bound: int | None) -> Key:
        key = (id(node), bound)
        if key in self.seen:
            return key
        self.seen.add(key)
        if self.owner.is_static(node):
            self.static_leaves[key] = (node, bound)
            return key
        if _is_temporal(node) and not _unbounded(node):
            raise Unsupported("a window inside another temporal operator")
        if not _is_temporal(node) and not isinstance(
            node, (Not, And, Or, Implies, Equiv, EachAgent)
        ):
            raise Unsupported(f"no closed form for {type(node).__name__}")
        kids = [self._walk(c, b) for c, b in _kids(node, bound, self.owner.n_agents)]
        if _is_temporal(node):
            self.var[key] = len(self.neutral)
            self.neutral.append(INF if isinstance(node, Globally) else -INF)
        self.order.append((key, node, kids))
        return key

    def _reps(self, code: _Code) -> dict[Key, dict]:
        """Every node's polynomial at the newest sample (statics are q0, q1, ...)."""
        rep: dict[Key, dict] = {key: {frozenset(): f"q{i}"} for i, key in enumerate(self.leaf_keys)}
        for key, node, kids in self.order:
            parts = [rep[c] for c in kids]
            if key in self.var:
                u = {frozenset((2 * self.var[key],)): "INF"}
                if isinstance(node, Finally):
                    rep[key] = code.pmax(parts[0], u)
                elif isinstance(node, Globally):
                    rep[key] = code.pmin(parts[0], u)
                else:  # until: psi now, or phi now and the until from the next sample
                    rep[key] = code.pmax(parts[1], code.pmin(parts[0], u))
            else:
                rep[key] = _combine_poly(code, node, parts)
        return rep

    def _generate(self) -> None:
        qs = [f"q{i}" for i in range(len(self.leaf_keys))]
        code = _Code()
        first = self._reps(code)[self.root_key]
        family = set(first)
        for _ in range(64):  # the term family, closed under one more sample
            step = _Code()
            rep = self._reps(step)
            state = {s: f"s{i}" for i, s in enumerate(sorted(family, key=sorted))}
            negs: dict[int, dict] = {}

            def subs(lit: int, rep: dict = rep, negs: dict = negs, step: _Code = step) -> dict:
                key = self._var_key(lit // 2)
                if lit % 2 == 0:
                    return rep[key]
                if lit not in negs:
                    negs[lit] = step.pneg(rep[key])
                return negs[lit]

            new = step.substitute(state, subs)
            if set(new) <= family:
                break
            family |= set(new)
        else:  # pragma: no cover - the family has at most 2^literals members
            raise Unsupported("the term family does not close")
        self.family = sorted(family, key=sorted)
        self.family_index = {s: i for i, s in enumerate(self.family)}
        names = [f"s{i}" for i in range(len(self.family))]
        self.first = {
            v: code.function(qs, [first.get(s, "NINF") for s in self.family], v)
            for v in (False, True)
        }
        self.step = {
            v: step.function(names + qs, [new.get(s, "NINF") for s in self.family], v)
            for v in (False, True)
        }
        # the value: the terms whose literals are all +inf when nothing more comes
        self.live = [
            i
            for i, s in enumerate(self.family)
            if all(
                (self.neutral[lit // 2] if lit % 2 == 0 else -self.neutral[lit // 2]) > 0
                for lit in s
            )
        ]

    def _var_key(self, v: int) -> Key:
        if not hasattr(self, "_keys"):
            self._keys = {i: k for k, i in self.var.items()}
        return self._keys[v]

    def run(self, k: int) -> None:
        """Fold ``k`` new samples (their static values are in the owner's cache)."""
        st = self.owner.static
        cols = [st.value(*self.static_leaves[key]).tolist() for key in self.leaf_keys]
        rows = list(zip(*cols, strict=True)) if cols else [()] * k
        state, step = self.state, self.step[False]
        for q in rows:
            state = self.first[False](*q) if state is None else step(*state, *q)
        self.state = state

    def value(self) -> float:
        state = self.state
        return max((state[i] for i in self.live), default=-INF)


class _RunningEngine:
    """A top-level operator of any interval over temporal-free operands: running state."""

    def __init__(self, node: Formula, bound: int | None, owner: ClosedMonitor) -> None:
        self.node, self.bound, self.owner = node, bound, owner
        self.kids = _kids(node, bound, owner.n_agents)
        self.t0: float | None = None
        self.best = INF if isinstance(node, Globally) else -INF
        self.phimin = INF

    def run(self, times: np.ndarray) -> None:
        if self.t0 is None:
            self.t0 = float(times[0])
        iv = self.node.interval  # type: ignore[attr-defined]
        inside = (times >= self.t0 + iv.start - TIME_TOL) & (times <= self.t0 + iv.end + TIME_TOL)
        vals = [self.owner.static.value(c, b) for c, b in self.kids]
        if isinstance(self.node, Until):
            phi, psi = vals
            mins = np.minimum.accumulate(np.minimum(phi, self.phimin))
            before = np.concatenate([[self.phimin], mins[:-1]])
            terms = np.minimum(psi, before)[inside]
            if len(terms):
                self.best = max(self.best, float(terms.max()))
            self.phimin = float(mins[-1])
        else:
            v = vals[0][inside]
            if len(v):
                if isinstance(self.node, Finally):
                    self.best = max(self.best, float(v.max()))
                else:
                    self.best = min(self.best, float(v.min()))

    def value(self) -> float:
        return self.best


class _Window:
    """Exact ``F[0,b] q`` / ``G[0,b] q`` of each sample once its window closes (Lemire)."""

    def __init__(self, node: Formula, bound: int | None) -> None:
        self.node, self.bound = node, bound
        self.end = node.interval.end  # type: ignore[attr-defined]
        self.is_max = isinstance(node, Finally)
        self.wedge: deque[tuple[int, float]] = deque()
        self.open: deque[tuple[int, float]] = deque()  # (index, time) of open windows
        self.closed: deque[float] = deque()

    def push(self, i: int, t: float, q: float) -> None:
        wedge = self.wedge
        while self.open and t > self.open[0][1] + self.end + TIME_TOL:
            j = self.open.popleft()[0]
            while wedge[0][0] < j:
                wedge.popleft()
            self.closed.append(wedge[0][1])
        if self.is_max:
            while wedge and wedge[-1][1] <= q:
                wedge.pop()
        else:
            while wedge and wedge[-1][1] >= q:
                wedge.pop()
        wedge.append((i, q))
        self.open.append((i, t))


class _WindowedEngine:
    """Top-level unbounded ``G`` (``F``) over windows of predicates: wedges + widened polynomial."""

    def __init__(self, node: Formula, bound: int | None, owner: ClosedMonitor) -> None:
        self.node, self.owner = node, owner
        self.is_g = isinstance(node, Globally)
        self.windows: list[_Window] = []
        self.leaves: list[tuple[Formula, int | None]] = []
        self.eval = self._compile(node.arg, bound, 1)  # type: ignore[attr-defined]
        if not self.windows:
            raise Unsupported("no windows")
        if len({w.end for w in self.windows}) > 1:
            # a sample is either open in every window or closed in every one
            raise Unsupported("windows of different lengths inside one operator")
        self.proxy = _PolyEngine(_widen(node), bound, owner)
        self.pending: deque[list[float]] = deque()
        self.agg = INF if self.is_g else -INF
        self.n = 0

    def _compile(
        self, node: Formula, bound: int | None, sign: int
    ) -> Callable[[list, list], float]:
        """The operand at one closed sample, from its leaves' and windows' values there."""
        if self.owner.is_static(node):
            at = len(self.leaves)
            self.leaves.append((node, bound))
            return lambda leaf, win: leaf[at]
        if _is_temporal(node):
            if isinstance(node, Until) or _unbounded(node) or node.interval.start != 0.0:
                raise Unsupported("only windows F[0,b] / G[0,b] of predicates here")
            if not self.owner.is_static(node.arg):
                raise Unsupported("a window over a temporal operator")
            raises = isinstance(node, Finally) == (sign > 0)
            if raises != self.is_g:  # widening must move the term away from the aggregate
                raise Unsupported("a window of the wrong polarity for the widened bound")
            at = len(self.windows)
            self.windows.append(_Window(node, bound))
            return lambda leaf, win: win[at]
        if isinstance(node, Equiv):
            raise Unsupported("a window under an equivalence")
        kids = _kids(node, bound, self.owner.n_agents)
        signs = [-sign] if isinstance(node, Not) else [sign] * len(kids)
        if isinstance(node, Implies):
            signs = [-sign, sign]
        fns = [self._compile(c, b, s) for (c, b), s in zip(kids, signs, strict=True)]

        def run(leaf: list, win: list) -> float:
            return _combine_float(node, [f(leaf, win) for f in fns])

        return run

    def run(self, times: np.ndarray) -> None:
        st = self.owner.static
        k = len(times)
        leaves = [st.value(n, b).tolist() for n, b in self.leaves]
        qs = [st.value(w.node.arg, w.bound).tolist() for w in self.windows]  # type: ignore[attr-defined]
        tl = times.tolist()
        for j in range(k):
            self.pending.append([v[j] for v in leaves])
            for w, q in zip(self.windows, qs, strict=True):
                w.push(self.n, tl[j], q[j])
            self.n += 1
            while all(w.closed for w in self.windows):
                win = [w.closed.popleft() for w in self.windows]
                v = self.eval(self.pending.popleft(), win)
                self.agg = min(self.agg, v) if self.is_g else max(self.agg, v)
        self.proxy.run(k)

    def value(self) -> float:
        p = self.proxy.value()
        return min(self.agg, p) if self.is_g else max(self.agg, p)


def _widen(node: Formula) -> Formula:
    """The formula with every window ``F[0,b]`` / ``G[0,b]`` made unbounded."""
    if isinstance(node, (Finally, Globally)):
        return type(node)(_widen(node.arg))
    if isinstance(node, (Not, EachAgent)):
        return type(node)(_widen(node.arg))
    if isinstance(node, (And, Or, Implies, Equiv)):
        return type(node)(_widen(node.left), _widen(node.right))
    return node


# --- the monitor --------------------------------------------------------------------------


class ClosedMonitor:
    """The closed-form engines of formulas (one or several: the parts of a task, which
    share their predicates' values) and the Boolean structure above them."""

    def __init__(
        self, formulas: Formula | Sequence[Formula], boxes: dict[str, Box], n_agents: int
    ) -> None:
        self.n_agents = n_agents
        self.static = _Static(boxes, n_agents)
        self._static_memo: dict[int, bool] = {}
        self.engines: list[Any] = []
        self.first_static: list[tuple[Formula, int | None]] = []
        self.first_values: list[float] = []
        parts = [formulas] if isinstance(formulas, Formula) else list(formulas)
        self.tops: list[tuple | None] = []
        for f in parts:
            engines, statics = len(self.engines), len(self.first_static)
            try:
                self.tops.append(self._top(f, None))
            except Unsupported:
                if len(parts) == 1:
                    raise
                del self.engines[engines:], self.first_static[statics:]
                self.tops.append(None)  # left to the general monitor

    def is_static(self, node: Formula) -> bool:
        got = self._static_memo.get(id(node))
        if got is None:
            if not isinstance(node, (Enter, NotEnter, Not, And, Or, Implies, Equiv, EachAgent)):
                got = False
            else:
                got = all(self.is_static(c) for c in node.children())
            self._static_memo[id(node)] = got
        return got

    def _top(self, node: Formula, bound: int | None) -> tuple:
        """The Boolean structure above the engines: ``("static", i)``, ``("engine", i)``
        or ``("bool", node, children)``."""
        if self.is_static(node):
            self.first_static.append((node, bound))
            return ("static", len(self.first_static) - 1)
        if _is_temporal(node):
            self.engines.append(self._engine(node, bound))
            return ("engine", len(self.engines) - 1)
        if not isinstance(node, (Not, And, Or, Implies, Equiv, EachAgent)):
            raise Unsupported(f"no closed form for {type(node).__name__}")
        return ("bool", node, [self._top(c, b) for c, b in _kids(node, bound, self.n_agents)])

    def _value(self, top: tuple) -> float:
        if top[0] == "static":
            return self.first_values[top[1]]
        if top[0] == "engine":
            return self.engines[top[1]].value()
        return _combine_float(top[1], [self._value(c) for c in top[2]])

    def _engine(self, node: Formula, bound: int | None) -> Any:
        kids = _kids(node, bound, self.n_agents)
        if all(self.is_static(c) for c, _ in kids):
            return _RunningEngine(node, bound, self)
        if isinstance(node, (Finally, Globally)) and _unbounded(node):
            try:
                return _PolyEngine(node, bound, self)
            except Unsupported:
                return _WindowedEngine(node, bound, self)
        if _unbounded(node):
            return _PolyEngine(node, bound, self)
        raise Unsupported("a window over a temporal operator at the top")

    def update(self, xs: list[np.ndarray], ys: list[np.ndarray], times: np.ndarray) -> float:
        """Fold the new samples (per-robot x and y, their times); the value at t = 0."""
        return self.update_parts(xs, ys, times)[0]

    def update_parts(
        self, xs: list[np.ndarray], ys: list[np.ndarray], times: np.ndarray
    ) -> list[float]:
        """:meth:`update` for every formula given: their values at t = 0."""
        self.static.load(xs, ys)
        if not self.first_values:
            self.first_values = [float(self.static.value(n, b)[0]) for n, b in self.first_static]
        for e in self.engines:
            if isinstance(e, _PolyEngine):
                e.run(len(times))
            else:
                e.run(times)
        return [math.nan if top is None else float(self._value(top)) for top in self.tops]


def _combine_array(node: Formula, kids: list[np.ndarray]) -> np.ndarray:
    """A Boolean node's values from its operands' (arrays over episodes)."""
    if isinstance(node, Not):
        return -kids[0]
    if isinstance(node, (And, EachAgent, Or)):
        return (np.maximum if isinstance(node, Or) else np.minimum).reduce(kids)
    left, right = kids
    imp = np.maximum(-left, right)
    return imp if isinstance(node, Implies) else np.minimum(imp, np.maximum(left, -right))


class BatchMonitor:
    """:class:`ClosedMonitor` of ``num_envs`` episodes of the same formulas and regions at
    once: every value an array over the episodes, the generated code run on arrays.

    ``update(idx, xs, ys, times, fresh)`` takes the new samples of episodes ``idx``
    (``(k, m)`` arrays per robot, times ``(k, m)``); ``fresh`` starts those
    episodes with these samples. It gives ``(parts, m)`` values, equal to one
    :class:`ClosedMonitor` per episode. Raises :class:`Unsupported` for formulas
    that need the windowed engine or the general monitor.
    """

    def __init__(
        self, formulas: Sequence[Formula], boxes: dict[str, Box], n_agents: int, num_envs: int
    ) -> None:
        mon = ClosedMonitor(list(formulas), boxes, n_agents)
        if any(t is None for t in mon.tops) or not all(
            isinstance(e, (_PolyEngine, _RunningEngine)) for e in mon.engines
        ):
            raise Unsupported("windows inside operators have no batched form")
        self.mon, self.num_envs = mon, num_envs
        self.first_values = np.zeros((len(mon.first_static), num_envs))
        self.state: list[list[np.ndarray]] = []
        for e in mon.engines:
            if isinstance(e, _PolyEngine):
                self.state.append([np.zeros(num_envs) for _ in range(e.size)])
            else:
                self.state.append([np.zeros(num_envs), np.zeros(num_envs), np.zeros(num_envs)])

    def update(
        self,
        idx: np.ndarray,
        xs: list[np.ndarray],
        ys: list[np.ndarray],
        times: np.ndarray,
        fresh: bool,
    ) -> np.ndarray:
        mon = self.mon
        st = mon.static
        st.load(xs, ys)
        if fresh:
            for i, (n, b) in enumerate(mon.first_static):
                self.first_values[i, idx] = st.value(n, b)[0]
        values: list[np.ndarray] = []
        for e, state in zip(mon.engines, self.state, strict=True):
            if isinstance(e, _PolyEngine):
                values.append(self._poly(e, state, idx, fresh))
            else:
                values.append(self._running(e, state, idx, times, fresh))
        return np.array([self._value(top, idx, values) for top in mon.tops])

    def _poly(self, e: _PolyEngine, state: list, idx: np.ndarray, fresh: bool) -> np.ndarray:
        st = self.mon.static
        cols = [st.value(*e.static_leaves[key]) for key in e.leaf_keys]
        cur = [s[idx] for s in state]
        first, step = e.first[True], e.step[True]
        for j in range(len(cols[0]) if cols else 1):
            q = [c[j] for c in cols]
            cur = first(*q) if fresh and j == 0 else step(*cur, *q)
        for s, v in zip(state, cur, strict=True):
            s[idx] = v
        live = [state[i][idx] for i in e.live]
        return np.maximum.reduce(live) if live else np.full(len(idx), -INF)

    def _running(
        self, e: _RunningEngine, state: list, idx: np.ndarray, times: np.ndarray, fresh: bool
    ) -> np.ndarray:
        best, phimin, t0 = state
        if fresh:
            best[idx] = INF if isinstance(e.node, Globally) else -INF
            phimin[idx] = INF
            t0[idx] = times[0]
        iv = e.node.interval  # type: ignore[attr-defined]
        start = t0[idx]
        inside = (times >= start + iv.start - TIME_TOL) & (times <= start + iv.end + TIME_TOL)
        vals = [self.mon.static.value(c, b) for c, b in e.kids]
        b = best[idx]
        if isinstance(e.node, Until):
            phi, psi = vals
            pm = phimin[idx]
            mins = np.minimum.accumulate(np.minimum(phi, pm), axis=0)
            before = np.concatenate([pm[None], mins[:-1]])
            terms = np.where(inside, np.minimum(psi, before), -INF)
            b = np.maximum(b, terms.max(axis=0))
            phimin[idx] = mins[-1]
        elif isinstance(e.node, Finally):
            b = np.maximum(b, np.where(inside, vals[0], -INF).max(axis=0))
        else:
            b = np.minimum(b, np.where(inside, vals[0], INF).min(axis=0))
        best[idx] = b
        return b

    def _value(self, top: tuple, idx: np.ndarray, values: list[np.ndarray]) -> np.ndarray:
        if top[0] == "static":
            return self.first_values[top[1], idx]
        if top[0] == "engine":
            return values[top[1]]
        return _combine_array(top[1], [self._value(c, idx, values) for c in top[2]])


__all__ = ["BatchMonitor", "ClosedMonitor", "Unsupported"]
