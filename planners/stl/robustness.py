"""Space robustness of STL formulas on sampled trajectories, exact and smooth.

A trajectory is an ``(N, 3)`` array of ``(x, y, t)`` rows; several agents share
one time grid. Every formula node is evaluated once as a whole signal (one
value per sample, vectorised over time with numpy); only the tree itself is
walked recursively.

Semantics (see ``docs/robustness.md``):

* ``enter(R)`` for one agent at one sample is ``min(x - x_min, x_max - x,
  y - y_min, y_max - y)``, ``not_enter(R)`` its negation. Without an agent
  index, ``enter(R)`` means *some* agent is in R (max over agents) and
  ``not_enter(R)`` means *no* agent is in R (``-max`` over agents).
  ``each_agent(phi)`` is the min over agents ``i`` of ``phi`` with its bare
  predicates bound to agent ``i`` (indexed predicates keep their index; an
  inner ``each_agent`` rebinds).
* ``not`` negates, ``and``/``or`` are min/max (chains are flattened),
  ``a -> b`` is ``max(-a, b)``, ``a <-> b`` is ``min(max(-a, b), max(a, -b))``.
* ``F[a,b]``/``G[a,b]`` at sample k: max/min over the samples j with
  ``t_k + a <= t_j <= t_k + b`` (1e-9 s tolerance); an empty window gives
  ``-inf`` for F and ``+inf`` for G. ``end = inf`` reaches the last sample.
* ``phi U[a,b] psi`` at k: max over j in the window of
  ``min(psi[j], min(phi[k..j-1]))`` -- phi from k up to, *not* including, j,
  as rtamt's discrete-time monitor does.

The smooth robustness is the same tree with every max/min (the predicate's
four half-planes included) replaced by log-sum-exp at sharpness ``k``:
``smax(v) = log(sum(exp(k v))) / k`` and ``smin(v) = -smax(-v)``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence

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
    TIME_TOL,
    RegionMap,
    Signals,
    TrajectoryLike,
    UnknownRegionError,
    check_formula,
    check_sharpness,
    coerce_formula,
    recursion_room,
    region_boxes,
    sample_index,
    signals,
    window_bounds,
)
from planners.stl.windows import until, window_reduce

#: Sharpness used by :func:`smooth_robustness` when none is given (1/metres).
DEFAULT_SHARPNESS = 10.0


# --- the max/min algebras ------------------------------------------------------


class _Ops:
    """Max over a family of signals, either exact or log-sum-exp at sharpness k.

    Values are *lifted* (multiplied by k) before accumulating so that the smooth
    max of a stream is ``lower(logaddexp(...))``: numpy's ``logaddexp`` is stable
    and treats ``-inf`` as the neutral element and ``+inf`` as absorbing, just
    like ``maximum``. Min is ``-max(-v)``.
    """

    def __init__(self, sharpness: float | None) -> None:
        self.exact = sharpness is None
        self.k = 1.0 if sharpness is None else sharpness
        self.join = np.maximum if self.exact else np.logaddexp

    def lift(self, v: np.ndarray) -> np.ndarray:
        return v if self.exact else v * self.k

    def lower(self, acc: np.ndarray) -> np.ndarray:
        return acc if self.exact else acc / self.k

    def max(self, items: Sequence[np.ndarray], counts: Sequence[int] | None = None) -> np.ndarray:
        """Elementwise max of equally long signals; item i counted ``counts[i]`` times.

        Counts matter only to the smooth max (``log(sum(c_i exp(k v_i))) / k``).
        """
        if len(items) == 1 and (self.exact or counts is None or counts[0] == 1):
            return items[0]  # exactly the item, as the symbolic form has it
        if self.exact:
            return functools.reduce(np.maximum, items)
        lifted = np.stack(items) * self.k
        if counts is not None and any(c != 1 for c in counts):
            lifted = lifted + np.log(np.asarray(counts, dtype=float))[:, None]
        return np.logaddexp.reduce(lifted, axis=0) / self.k

    def min(self, items: Sequence[np.ndarray], counts: Sequence[int] | None = None) -> np.ndarray:
        return -self.max([-v for v in items], counts)


# --- the evaluator ---------------------------------------------------------------


class _Evaluator:
    """Robustness signal of every node, memoised per (node, bound agent)."""

    def __init__(self, sig: Signals, boxes: Mapping[str, tuple[float, ...]], ops: _Ops) -> None:
        self.sig = sig
        self.boxes = boxes
        self.ops = ops
        self.n = len(sig.times)
        self.memo: dict[tuple[int, int | None], np.ndarray] = {}
        self.margins: dict[tuple[str, int], np.ndarray] = {}
        self.windows: dict[Interval, tuple[np.ndarray, np.ndarray]] = {}

    def window(self, interval: Interval) -> tuple[np.ndarray, np.ndarray]:
        if interval not in self.windows:
            self.windows[interval] = window_bounds(self.sig.times, interval)
        return self.windows[interval]

    def eval(self, node: Formula, bound: int | None = None) -> np.ndarray:
        key = (id(node), bound)
        out = self.memo.get(key)
        if out is None:
            out = self._eval(node, bound)
            self.memo[key] = out
        return out

    def _eval(self, node: Formula, bound: int | None) -> np.ndarray:
        ops = self.ops
        if isinstance(node, (Enter, NotEnter)):
            agent = node.agent if node.agent is not None else bound
            agents = range(self.sig.n_agents) if agent is None else [agent]
            inside = ops.max([self.margin(node.region, i) for i in agents])
            return inside if isinstance(node, Enter) else -inside
        if isinstance(node, Not):
            return -self.eval(node.arg, bound)
        if isinstance(node, (And, Or)):
            parts = chain_operands(node)
            items = [self.eval(c, bound) for c, _ in parts]
            counts = [m for _, m in parts]
            return ops.min(items, counts) if isinstance(node, And) else ops.max(items, counts)
        if isinstance(node, Implies):
            a, b = self.eval(node.left, bound), self.eval(node.right, bound)
            return ops.max([-a, b])
        if isinstance(node, Equiv):
            a, b = self.eval(node.left, bound), self.eval(node.right, bound)
            return ops.min([ops.max([-a, b]), ops.max([a, -b])])
        if isinstance(node, EachAgent):
            return ops.min([self.eval(node.arg, i) for i in range(self.sig.n_agents)])
        if isinstance(node, Finally):
            return self.window_max(self.eval(node.arg, bound), node.interval)
        if isinstance(node, Globally):
            return -self.window_max(-self.eval(node.arg, bound), node.interval)
        if isinstance(node, Until):
            phi, psi = self.eval(node.left, bound), self.eval(node.right, bound)
            return self.until(phi, psi, node.interval)
        if isinstance(node, Prop):
            raise ValueError(f"placeholder proposition {node.name!r} has no meaning; substitute it")
        raise TypeError(f"not an STL node: {node!r}")

    def margin(self, region: str, agent: int) -> np.ndarray:
        """Signed inside-margin of one agent to one box: min of the four half-planes."""
        out = self.margins.get((region, agent))
        if out is None:
            x0, x1, y0, y1 = self.boxes[region]
            x, y = self.sig.x[agent], self.sig.y[agent]
            out = self.ops.min([x - x0, x1 - x, y - y0, y1 - y])
            self.margins[(region, agent)] = out
        return out

    def window_max(self, v: np.ndarray, interval: Interval) -> np.ndarray:
        """(Smooth) max of v over each sample's window (-inf where the window is empty)."""
        lo, hi = self.window(interval)
        ops = self.ops
        return ops.lower(window_reduce(ops.lift(v), lo, hi, ops.join))

    def until(self, phi: np.ndarray, psi: np.ndarray, interval: Interval) -> np.ndarray:
        lo, hi = self.window(interval)
        if self.ops.exact:
            return until(phi, psi, np.arange(self.n), lo, hi)
        return _smooth_until(phi, psi, lo, hi, self.ops)


def _smooth_until(
    phi: np.ndarray, psi: np.ndarray, lo: np.ndarray, hi: np.ndarray, ops: _Ops
) -> np.ndarray:
    """Smooth until, offset by offset: O(N x window).

    Its inner smooth min runs from k, so it does not split into ranges as the
    exact one does (log-sum-exp over ``[k, j)`` is no function of sums over
    fixed blocks without subtracting exponentials).
    """
    n = len(phi)
    k = np.arange(n)
    neg_phi = np.append(ops.lift(-phi), -np.inf)
    neg_psi = np.append(ops.lift(-psi), -np.inf)
    inner = np.full(n, -np.inf)  # empty min of phi = +inf
    acc = np.full(n, -np.inf)
    for d in range(int(np.max(hi - k, initial=0))):
        j = np.minimum(k + d, n)
        term = -ops.lower(ops.join(inner, neg_psi[j]))  # min(psi[j], phi[k..j-1])
        acc = ops.join(acc, np.where((j >= lo) & (j < hi), ops.lift(term), -np.inf))
        inner = ops.join(inner, neg_phi[j])
    return ops.lower(acc)


def _evaluate(
    formula: Formula | str,
    trajectories: TrajectoryLike,
    regions: RegionMap,
    sharpness: float | None,
    t: float | None = None,
) -> tuple[np.ndarray, int]:
    """Check everything first, then the signal of the root (and the index of t, else 0)."""
    formula = coerce_formula(formula)
    sig = signals(trajectories)
    index = 0 if t is None else sample_index(sig.times, t)
    check_formula(formula, sig.n_agents)
    boxes = region_boxes(formula, regions)
    ops = _Ops(None if sharpness is None else check_sharpness(sharpness))
    with recursion_room(formula):
        return _Evaluator(sig, boxes, ops).eval(formula), index


# --- public API ------------------------------------------------------------------


def robustness_signal(
    formula: Formula | str, trajectories: TrajectoryLike, regions: RegionMap
) -> np.ndarray:
    """Exact space robustness at every sample (shape ``(N,)``; may hold ``+-inf``).

    Positive means satisfied at that sample; ``+-inf`` come from empty windows
    (e.g. ``F[5,6]`` evaluated 1 s before the trajectory ends).
    """
    return _evaluate(formula, trajectories, regions, None)[0]


def robustness(
    formula: Formula | str,
    trajectories: TrajectoryLike,
    regions: RegionMap,
    t: float = 0.0,
) -> float:
    """Exact space robustness at sample time ``t``: > 0 satisfied, < 0 violated."""
    values, index = _evaluate(formula, trajectories, regions, None, t)
    return float(values[index])


def robustness_of_parts(
    formula: Formula | str,
    parts: Sequence[Formula],
    trajectories: TrajectoryLike,
    regions: RegionMap,
    t: float = 0.0,
) -> list[float]:
    """Exact robustness at ``t`` of several subformulas of ``formula``, in one evaluation.

    The trajectories and regions are checked once and every shared subtree is
    evaluated once: what a planner scoring each conjunct of a task needs.
    """
    formula = coerce_formula(formula)
    sig = signals(trajectories)
    index = sample_index(sig.times, t)
    check_formula(formula, sig.n_agents)
    for part in parts:
        check_formula(part, sig.n_agents)
    boxes = region_boxes(formula, regions)
    for part in parts:
        boxes.update(region_boxes(part, regions))
    evaluator = _Evaluator(sig, boxes, _Ops(None))
    with recursion_room(formula):
        return [float(evaluator.eval(part)[index]) for part in parts]


def smooth_robustness_signal(
    formula: Formula | str,
    trajectories: TrajectoryLike,
    regions: RegionMap,
    *,
    sharpness: float = DEFAULT_SHARPNESS,
) -> np.ndarray:
    """Log-sum-exp robustness at every sample; within :func:`smooth_error_bound` of exact."""
    return _evaluate(formula, trajectories, regions, sharpness)[0]


def smooth_robustness(
    formula: Formula | str,
    trajectories: TrajectoryLike,
    regions: RegionMap,
    t: float = 0.0,
    *,
    sharpness: float = DEFAULT_SHARPNESS,
) -> float:
    """Log-sum-exp robustness at sample time ``t`` (differentiable in the positions).

    Every max/min of the exact semantics becomes ``log(sum(exp(k v))) / k`` and
    its mirror; larger ``sharpness`` k is closer to exact (see
    :func:`smooth_error_bound`) but less smooth.
    """
    values, index = _evaluate(formula, trajectories, regions, sharpness, t)
    return float(values[index])


def smooth_error_bound(
    formula: Formula | str, n_samples: int, n_agents: int = 1, *, sharpness: float
) -> float:
    """A proven bound on ``|smooth - exact|`` at every sample, for any trajectory.

    Derivation. For n items, ``max(v) <= smax(v) <= max(v) + log(n)/k`` and so
    ``min(v) - log(n)/k <= smin(v) <= min(v)``. Max and min are monotone and
    1-Lipschitz in the sup norm, so if every smoothed operand u_i satisfies
    ``v_i - D <= u_i <= v_i + H`` (v_i exact) then ``smax(u)`` lies in
    ``[max(v) - D, max(v) + H + log(n)/k]`` and ``smin(u)`` in
    ``[min(v) - D - log(n)/k, min(v) + H]``; negation swaps D and H. Per node,
    with L(n) = log(n)/k and A = n_agents (operands' (D, H) taken as the
    componentwise max over the operands):

    * predicate of one agent (indexed, or bare under ``each_agent``): smin of 4
      half-planes, ``(L(4), 0)``; bare ``enter``: smax over A of those,
      ``(L(4), L(A))``; ``not_enter``: the negation of that.
    * ``not``: swap; ``and``/``or`` over m flattened operands: smin/smax of m;
      ``implies``: smax of 2; ``equiv``: smin of 2 smax of 2;
      ``each_agent``: smin over A.
    * ``F``/``G``: smax/smin over a window of at most ``n_samples`` samples.
    * ``U``: smax over at most ``n_samples`` terms, each the smin of at most
      ``n_samples`` items (``psi[j]`` and ``phi[k..j-1]``).

    The bound returned is ``max(D, H)`` at the root. Where the exact value is
    infinite (empty window), the smooth value is the same infinity.
    """
    formula = coerce_formula(formula)
    k = check_sharpness(sharpness)
    n, a = int(n_samples), int(n_agents)
    if n < 1 or a < 1:
        raise ValueError("n_samples and n_agents must be at least 1")

    def lg(m: int) -> float:
        return math.log(m) / k

    memo: dict[tuple[int, bool], tuple[float, float]] = {}

    def smax(eh: tuple[float, float], m: int) -> tuple[float, float]:
        return eh[0], eh[1] + lg(m)

    def smin(eh: tuple[float, float], m: int) -> tuple[float, float]:
        return eh[0] + lg(m), eh[1]

    def worst(*ehs: tuple[float, float]) -> tuple[float, float]:
        return max(e[0] for e in ehs), max(e[1] for e in ehs)

    def neg(eh: tuple[float, float]) -> tuple[float, float]:
        return eh[1], eh[0]

    def err(node: Formula, bound: bool) -> tuple[float, float]:
        key = (id(node), bound)
        if key not in memo:
            memo[key] = _err(node, bound)
        return memo[key]

    def _err(node: Formula, bound: bool) -> tuple[float, float]:
        if isinstance(node, (Enter, NotEnter)):
            one = smin((0.0, 0.0), 4)
            inside = one if (node.agent is not None or bound) else smax(one, a)
            return inside if isinstance(node, Enter) else neg(inside)
        if isinstance(node, Not):
            return neg(err(node.arg, bound))
        if isinstance(node, (And, Or)):
            parts = chain_operands(node)
            e = worst(*(err(c, bound) for c, _ in parts))
            m = sum(c for _, c in parts)
            return smin(e, m) if isinstance(node, And) else smax(e, m)
        if isinstance(node, (Implies, Equiv)):
            ea, eb = err(node.left, bound), err(node.right, bound)
            first = smax(worst(neg(ea), eb), 2)
            if isinstance(node, Implies):
                return first
            return smin(worst(first, smax(worst(ea, neg(eb)), 2)), 2)
        if isinstance(node, EachAgent):
            return smin(err(node.arg, True), a)
        if isinstance(node, Finally):
            return smax(err(node.arg, bound), n)
        if isinstance(node, Globally):
            return smin(err(node.arg, bound), n)
        if isinstance(node, Until):
            inner = smin(worst(err(node.left, bound), err(node.right, bound)), n)
            return smax(inner, n)
        if isinstance(node, Prop):
            raise ValueError(f"placeholder proposition {node.name!r} has no meaning; substitute it")
        raise TypeError(f"not an STL node: {node!r}")

    with recursion_room(formula):
        return max(err(formula, False))


__all__ = [
    "DEFAULT_SHARPNESS",
    "TIME_TOL",
    "UnknownRegionError",
    "robustness",
    "robustness_signal",
    "smooth_error_bound",
    "smooth_robustness",
    "smooth_robustness_signal",
]
