"""Smooth STL robustness as a CasADi expression, for the planner to maximise.

The value is exactly :func:`planners.stl.robustness.smooth_robustness` (same
flattening of and/or chains, same log-sum-exp at every max/min, same windows),
only built over symbolic positions. Evaluation is lazy: starting from
``t_index`` it builds only the (node, sample) pairs the root actually needs,
each once (memoised), so ``F[0,5] enter(A)`` on a 100-sample grid touches a
handful of samples, not 100 x tree-size.

Infinite values (an empty window: ``F`` -> ``-inf``, ``G`` -> ``+inf``) are
kept as Python floats and act as neutral or absorbing elements of the max/min
they feed; they never enter an expression. Only if the root itself is infinite
is a constant ``+-inf`` expression returned.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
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
    Interval,
    Not,
    NotEnter,
    Or,
    Prop,
    Until,
    chain_operands,
)
from planners.stl.signals import (
    RegionMap,
    check_formula,
    check_sharpness,
    check_times,
    coerce_formula,
    recursion_room,
    region_boxes,
    window_bounds,
)

Expr = ca.SX | ca.MX | ca.DM
Value = float | ca.SX | ca.MX | ca.DM  # a float only ever holds +-inf

_INF = math.inf

#: Windows at least this long are built from shared block chains.
_MIN_BLOCK = 4


def _finite(items: list[Value]) -> list[Any] | float:
    """The expression items of a max; ``+inf`` if one item is ``+inf`` (absorbing),
    ``-inf`` if nothing else remains (``-inf`` items are neutral: exp(-inf) = 0)."""
    out: list[Any] = []
    for v in items:
        if isinstance(v, float):
            if v == _INF:
                return _INF
        else:
            out.append(v)
    return out if out else -_INF


def _lse(items: list[Value]) -> Value:
    """Stable ``log(sum(exp(items)))`` of already-lifted items."""
    finite = _finite(items)
    if isinstance(finite, float):
        return finite
    return finite[0] if len(finite) == 1 else ca.logsumexp(ca.vertcat(*finite))


def _neg(v: Value) -> Value:
    return -v


class _Symbolic:
    """Lazy, memoised smooth robustness of (node, sample, bound agent) triples."""

    def __init__(
        self,
        positions: list[Expr],
        times: np.ndarray,
        boxes: Mapping[str, tuple[float, float, float, float]],
        k: Any,
    ) -> None:
        self.pos = positions
        self.times = times
        self.boxes = boxes
        self.k = k
        self.n = len(times)
        self.n_agents = len(positions)
        self.memo: dict[tuple[int, int, int | None], Value] = {}
        self.margins: dict[tuple[str, int, int], Value] = {}
        self.windows: dict[Interval, tuple[np.ndarray, np.ndarray]] = {}
        self.suffixes: dict[tuple[int, int | None], dict[int, Value]] = {}
        self.blocks: dict[Interval, int] = {}
        self.chains: dict[tuple[int, int | None, bool], dict[int, Value]] = {}

    # smooth max/min of a list of values (floats only for +-inf)
    def smax(self, items: list[Value], counts: list[int] | None = None) -> Value:
        """``log(sum(c exp(k v))) / k``: one vector scaling per call, not one per item.

        ``counts`` (how often each item occurs in an and/or chain) only matter
        to log-sum-exp; a ``+-inf`` item is absorbing or neutral whatever its count.
        """
        if counts is not None and any(c != 1 for c in counts):
            weights = [c for v, c in zip(items, counts, strict=True) if not isinstance(v, float)]
        else:
            weights = None
        finite = _finite(items)
        if isinstance(finite, float):
            return finite
        if len(finite) == 1 and (weights is None or weights[0] == 1):
            return finite[0]
        lifted = self.k * ca.vertcat(*finite)
        if weights is not None:
            lifted = lifted + ca.DM(np.log(np.asarray(weights, dtype=float)))
        return ca.logsumexp(lifted) / self.k

    def smin(self, items: list[Value], counts: list[int] | None = None) -> Value:
        return _neg(self.smax([_neg(v) for v in items], counts))

    def window(self, interval: Interval) -> tuple[np.ndarray, np.ndarray]:
        if interval not in self.windows:
            self.windows[interval] = window_bounds(self.times, interval)
        return self.windows[interval]

    def value(self, node: Formula, j: int, bound: int | None) -> Value:
        key = (id(node), j, bound)
        out = self.memo.get(key)
        if out is None:
            out = self._value(node, j, bound)
            self.memo[key] = out
        return out

    def _value(self, node: Formula, j: int, bound: int | None) -> Value:
        if isinstance(node, (Enter, NotEnter)):
            agent = node.agent if node.agent is not None else bound
            agents = range(self.n_agents) if agent is None else [agent]
            inside = self.smax([self.margin(node.region, i, j) for i in agents])
            return inside if isinstance(node, Enter) else _neg(inside)
        if isinstance(node, Not):
            return _neg(self.value(node.arg, j, bound))
        if isinstance(node, (And, Or)):
            parts = chain_operands(node)
            vals = [self.value(c, j, bound) for c, _ in parts]
            counts = [m for _, m in parts]
            return self.smin(vals, counts) if isinstance(node, And) else self.smax(vals, counts)
        if isinstance(node, (Implies, Equiv)):
            a, b = self.value(node.left, j, bound), self.value(node.right, j, bound)
            first = self.smax([_neg(a), b])
            if isinstance(node, Implies):
                return first
            return self.smin([first, self.smax([a, _neg(b)])])
        if isinstance(node, EachAgent):
            return self.smin([self.value(node.arg, j, i) for i in range(self.n_agents)])
        if isinstance(node, (Finally, Globally)):
            return self.temporal(node, j, bound)
        if isinstance(node, Until):
            return self.until(node, j, bound)
        if isinstance(node, Prop):
            raise ValueError(f"placeholder proposition {node.name!r} has no meaning; substitute it")
        raise TypeError(f"not an STL node: {node!r}")

    def margin(self, region: str, agent: int, j: int) -> Value:
        key = (region, agent, j)
        out = self.margins.get(key)
        if out is None:
            x0, x1, y0, y1 = self.boxes[region]
            p = self.pos[agent]
            x, y = p[j, 0], p[j, 1]
            out = self.smin([x - x0, x1 - x, y - y0, y1 - y])
            self.margins[key] = out
        return out

    def temporal(self, node: Finally | Globally, j: int, bound: int | None) -> Value:
        """F as a smooth max over the window, G as ``-F(-arg)``."""
        sign = 1.0 if isinstance(node, Finally) else -1.0
        lo, hi = self.window(node.interval)
        a, b = int(lo[j]), int(hi[j])
        if a >= b:
            return -sign * _INF
        k = self.k
        if b == self.n and b - a > 2:
            # The window reaches the end: share one lifted suffix chain
            # S_i = lse(k*s*v_i, S_{i+1}) between all samples that need it.
            chain = self.suffixes.setdefault((id(node), bound), {})
            start = min(chain, default=self.n)
            acc: Value = chain.get(start, -_INF)
            for i in range(start - 1, a - 1, -1):
                v = self.value(node.arg, i, bound)
                acc = _lse([acc, sign * k * v if not isinstance(v, float) else sign * v])
                chain[i] = acc
            s = chain[a]
            return sign * s if isinstance(s, float) else sign * s / k
        size = self.block_size(node.interval)
        if size >= _MIN_BLOCK and b - a >= size:
            # Disjoint pieces (suffix of a's block, whole blocks, prefix of b-1's
            # block), each a lifted chain shared by every window that reads it:
            # the same log-sum-exp in O(N) nodes for all samples, not O(N x window).
            first, last = a // size, (b - 1) // size
            items = [self.block_chain(node, bound, a, size, True)]
            items += [
                self.block_chain(node, bound, m * size, size, True) for m in range(first + 1, last)
            ]
            if last > first:
                items.append(self.block_chain(node, bound, b - 1, size, False))
            s = _lse(items)
            return sign * s if isinstance(s, float) else sign * s / k
        vals = [self.value(node.arg, i, bound) for i in range(a, b)]
        return self.smax(vals) if sign > 0 else self.smin(vals)

    def block_size(self, interval: Interval) -> int:
        """The shortest window of this interval that ends before the last sample."""
        if interval not in self.blocks:
            lo, hi = self.window(interval)
            inner = hi < self.n
            self.blocks[interval] = int((hi - lo)[inner].min()) if inner.any() else 0
        return self.blocks[interval]

    def block_chain(
        self, node: Finally | Globally, bound: int | None, i: int, size: int, suffix: bool
    ) -> Value:
        """Lifted lse of the operand over [i, end of i's block) or [start of i's block, i]."""
        sign = 1.0 if isinstance(node, Finally) else -1.0
        chain = self.chains.setdefault((id(node), bound, suffix), {})
        if i in chain:
            return chain[i]
        start = (i // size) * size
        steps = range(min(start + size, self.n) - 1, i - 1, -1) if suffix else range(start, i + 1)
        acc: Value = -_INF
        for m in steps:
            if m in chain:
                acc = chain[m]
                continue
            v = self.value(node.arg, m, bound)
            acc = _lse([acc, sign * self.k * v if not isinstance(v, float) else sign * v])
            chain[m] = acc
        return acc

    def until(self, node: Until, j: int, bound: int | None) -> Value:
        """``smax_i smin(psi[i], phi[j..i-1])`` over the window, O(window) nodes.

        The lifted ``lse(-k phi[j..i-1])`` is extended by one item per i, so each
        term is a two-item log-sum-exp instead of a fresh i-j+1 item one. On SX
        positions the chain and the terms are built by one CasADi scan and one
        map each (the same expression, without a Python call per node).
        """
        lo, hi = self.window(node.interval)
        a, b = int(lo[j]), int(hi[j])
        if isinstance(self.pos[0], ca.SX) and b - a > 1:
            phis = [self.value(node.left, i, bound) for i in range(j, b - 1)]
            psis = [self.value(node.right, i, bound) for i in range(a, b)]
            if not any(isinstance(v, float) for v in phis + psis):
                return self._until_scan(phis, psis, a - j)
        k = self.k
        inner: Value = -_INF  # lifted smax of -phi over an empty range
        terms: list[Value] = []
        for i in range(j, b):
            if i >= a:
                psi = self.value(node.right, i, bound)
                neg = _lse([inner, -psi if isinstance(psi, float) else -k * psi])
                terms.append(_neg(neg) if isinstance(neg, float) else -neg / k)
            if i + 1 < b:
                phi = self.value(node.left, i, bound)
                inner = _lse([inner, -phi if isinstance(phi, float) else -k * phi])
                if isinstance(inner, float) and inner == _INF:
                    # phi = -inf at i: no later term can contribute
                    break
        return self.smax(terms)

    def _until_scan(self, phis: list[Any], psis: list[Any], skip: int) -> Value:
        """The loop above for finite SX items: phis on [j, b-1), psis on [a, b), skip = a - j."""
        k = self.k
        neg_phi = -k * ca.vertcat(*phis)  # lifted -phi[j..b-2]
        # chain[t] = lse(-k phi[j..j+t]): the inner item of the term at i = j + t + 1
        chain = neg_phi[0]
        if len(phis) > 1:
            chain = ca.vertcat(chain, _scan(len(phis) - 1)(neg_phi[0], neg_phi[1:].T).T)
        neg_psi = -k * ca.vertcat(*psis)
        terms = []
        if skip == 0:  # the term at i = j has no phi before it
            terms.append(psis[0])
            inner, last = chain[0:], neg_psi[1:]
        else:
            inner, last = chain[skip - 1 :], neg_psi
        if last.numel():
            terms.append(-_pairs(last.numel())(inner.T, last.T).T / k)
        return ca.logsumexp(k * ca.vertcat(*terms)) / k


def _pair_lse() -> ca.Function:
    u, v = ca.SX.sym("u"), ca.SX.sym("v")
    return ca.Function("lse2", [u, v], [ca.logsumexp(ca.vertcat(u, v))])


_LSE2: list[ca.Function] = []
_SCANS: dict[int, ca.Function] = {}
_PAIRS: dict[int, ca.Function] = {}


def _scan(n: int) -> ca.Function:
    """``s -> lse(s, p_t)`` accumulated over n items (outputs every state)."""
    if not _LSE2:
        _LSE2.append(_pair_lse())
    if n not in _SCANS:
        _SCANS[n] = _LSE2[0].mapaccum("lse_scan", n)
    return _SCANS[n]


def _pairs(n: int) -> ca.Function:
    """Elementwise two-item log-sum-exp over n pairs."""
    if not _LSE2:
        _LSE2.append(_pair_lse())
    if n not in _PAIRS:
        _PAIRS[n] = _LSE2[0].map("lse_pairs", "serial", n, [], [])
    return _PAIRS[n]


def _as_positions(positions: Any) -> list[Expr]:
    if isinstance(positions, (ca.SX, ca.MX, ca.DM, np.ndarray)):
        positions = [positions]
    if not isinstance(positions, Sequence) or len(positions) == 0:
        raise TypeError("positions must be a non-empty list (one per agent) of (N, 2) matrices")
    out: list[Expr] = []
    for i, p in enumerate(positions):
        if isinstance(p, np.ndarray):
            p = ca.DM(np.asarray(p, dtype=float))
        if not isinstance(p, (ca.SX, ca.MX, ca.DM)):
            raise TypeError(
                f"positions[{i}] must be a CasADi SX/MX (or numeric) matrix, got {type(p).__name__}"
            )
        out.append(p)
    kinds = {type(p) for p in out}
    if len(kinds) > 1:
        raise TypeError(
            f"positions mix CasADi types {sorted(t.__name__ for t in kinds)}; use one type"
        )
    return out


def _sharpness(sharpness: Any, kind: type) -> Any:
    """A positive number, or a scalar symbol of the positions' type (e.g. for continuation)."""
    if isinstance(sharpness, (ca.SX, ca.MX)):
        if not isinstance(sharpness, kind) or sharpness.shape != (1, 1):
            raise TypeError(
                f"a symbolic sharpness must be a scalar {kind.__name__} like the positions"
            )
        return sharpness
    return check_sharpness(sharpness)


def casadi_robustness(
    formula: Formula | str,
    positions: Sequence[Expr],
    times: Sequence[float] | np.ndarray,
    regions: RegionMap,
    *,
    sharpness: float | ca.SX | ca.MX,
    t_index: int = 0,
) -> Expr:
    """Smooth robustness at sample ``t_index`` as a scalar CasADi expression.

    ``positions``: one ``(N, 2)`` SX or MX matrix of (x, y) per agent (numeric
    DM or numpy also accepted, which gives a DM); ``times``: the common numeric
    time grid of length N. The expression has the type of the positions and
    equals :func:`planners.stl.robustness.smooth_robustness` at the same
    numbers and ``sharpness``. ``sharpness`` may also be a scalar symbol of the
    positions' type (an Opti parameter), so continuation on the smoothing needs
    no rebuild; it must then be positive at evaluation. ``+-inf`` is returned
    (as a constant) only when the formula is trivially decided, e.g.
    ``F[5,6]`` on a 2 s horizon.
    """
    formula = coerce_formula(formula)
    pos = _as_positions(positions)
    grid = check_times(times)
    n = len(grid)
    for i, p in enumerate(pos):
        if p.shape != (n, 2):
            raise ValueError(
                f"positions[{i}] has shape {p.shape}; expected ({n}, 2) to match {n} times"
            )
    check_formula(formula, len(pos))
    boxes = region_boxes(formula, regions)
    k = _sharpness(sharpness, type(pos[0]))
    if isinstance(t_index, bool) or not isinstance(t_index, (int, np.integer)):
        raise TypeError(f"t_index must be an integer sample index, got {t_index!r}")
    if not 0 <= t_index < n:
        raise ValueError(f"t_index={t_index} is outside the {n} samples (0..{n - 1})")
    with recursion_room(formula):
        out = _Symbolic(pos, grid, boxes, k).value(formula, int(t_index), None)
    kind = type(pos[0])
    return kind(out) if isinstance(out, float) else out


__all__ = ["casadi_robustness"]
