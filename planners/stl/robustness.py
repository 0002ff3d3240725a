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

import math
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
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
    Interval,
    Not,
    NotEnter,
    Or,
    Prop,
    Until,
)
from planners.stl.parser import as_formula

#: Tolerance (seconds) when matching window bounds and evaluation times to samples.
TIME_TOL = 1e-9

#: Sharpness used by :func:`smooth_robustness` when none is given (1/metres).
DEFAULT_SHARPNESS = 10.0

TrajectoryLike = np.ndarray | Sequence[Any]
RegionMap = Mapping[str, Sequence[float]]


class UnknownRegionError(KeyError, ValueError):
    """A formula names a region the region map lacks (catchable as either error)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


# --- input validation (shared with planners.stl.symbolic and states) ----------


def _as_formula(formula: Formula | str) -> Formula:
    """Accept a Formula, or its text in either form."""
    if isinstance(formula, (Formula, str, list, tuple)):
        return as_formula(formula)
    raise TypeError(f"expected an STL Formula (or its text), got {type(formula).__name__}")


def _split_agents(trajectories: TrajectoryLike) -> tuple[list[Any], bool]:
    """Tell one trajectory from a list of them; returns (per-agent items, was_list)."""
    if isinstance(trajectories, np.ndarray):
        if trajectories.ndim == 3:
            return list(trajectories), True
        return [trajectories], False
    if isinstance(trajectories, (list, tuple)):
        if len(trajectories) == 0:
            raise ValueError("no trajectory given: expected an (N, 3) array or a list of them")
        if np.ndim(trajectories[0]) == 2:
            return list(trajectories), True
        return [trajectories], False
    raise TypeError(
        "trajectories must be an (N, 3) array of (x, y, t) rows or a list of them, "
        f"got {type(trajectories).__name__}"
    )


def _check_agent(raw: Any, i: int) -> np.ndarray:
    """One agent's (N, 3) trajectory as floats, with a message naming what is wrong."""
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"trajectory of agent {i} is not a numeric (N, 3) array: {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(
            f"trajectory of agent {i} has shape {arr.shape}; expected (N, 3) rows of (x, y, t)"
        )
    if arr.shape[0] == 0:
        raise ValueError(f"trajectory of agent {i} has no samples")
    if not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ValueError(f"trajectory of agent {i} has a non-finite value in row {row}")
    steps = np.diff(arr[:, 2])
    if np.any(steps <= 0):
        row = int(np.argmax(steps <= 0)) + 1
        raise ValueError(
            f"times of agent {i} must be strictly increasing: row {row} has "
            f"t={float(arr[row, 2])!r} after t={float(arr[row - 1, 2])!r}"
        )
    return arr


def _check_times(times: Any) -> np.ndarray:
    """A 1-D, finite, strictly increasing time grid."""
    arr = np.asarray(times, dtype=float)
    if arr.ndim == 2 and 1 in arr.shape:  # a CasADi DM or a column vector
        arr = arr.ravel()
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"times must be a non-empty 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("times must be finite")
    if np.any(np.diff(arr) <= 0):
        row = int(np.argmax(np.diff(arr) <= 0)) + 1
        raise ValueError(f"times must be strictly increasing: times[{row}] <= times[{row - 1}]")
    return arr


@dataclass(frozen=True)
class _Signals:
    """Positions of every agent on the common grid: x, y of shape (A, N), times (N,)."""

    x: np.ndarray
    y: np.ndarray
    times: np.ndarray

    @property
    def n_agents(self) -> int:
        return self.x.shape[0]


def _signals(trajectories: TrajectoryLike) -> _Signals:
    items, _ = _split_agents(trajectories)
    arrays = [_check_agent(a, i) for i, a in enumerate(items)]
    base = arrays[0][:, 2]
    for i, arr in enumerate(arrays[1:], start=1):
        if arr.shape[0] != base.shape[0]:
            raise ValueError(
                f"agents must share one time grid: agent {i} has {arr.shape[0]} samples, "
                f"agent 0 has {base.shape[0]}"
            )
        off = np.abs(arr[:, 2] - base)
        if np.any(off > TIME_TOL):
            row = int(np.argmax(off))
            raise ValueError(
                f"agents must share one time grid: agent {i} has t={float(arr[row, 2])!r} in row "
                f"{row}, agent 0 has t={float(base[row])!r}"
            )
    stacked = np.stack(arrays)
    return _Signals(x=stacked[:, :, 0], y=stacked[:, :, 1], times=base.copy())


def _boxes(formula: Formula, regions: RegionMap) -> dict[str, tuple[float, float, float, float]]:
    """The boxes of the regions the formula names, checked."""
    if not isinstance(regions, Mapping):
        raise TypeError(
            f"regions must map names to [x_min, x_max, y_min, y_max], got {type(regions).__name__}"
        )
    boxes: dict[str, tuple[float, float, float, float]] = {}
    for name in sorted(formula.regions()):
        if name not in regions:
            known = ", ".join(sorted(map(str, regions))) or "(none)"
            raise UnknownRegionError(f"unknown region {name!r}; known: {known}")
        boxes[name] = _check_box(name, regions[name])
    return boxes


def _check_box(name: str, raw: Any) -> tuple[float, float, float, float]:
    try:
        box = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        box = np.array([])
    if box.shape != (4,) or not np.all(np.isfinite(box)):
        raise ValueError(f"region {name!r}: expected 4 finite numbers [x_min, x_max, y_min, y_max]")
    x0, x1, y0, y1 = (float(v) for v in box)
    if x0 > x1 or y0 > y1:
        raise ValueError(f"region {name!r}: box {box.tolist()} has x_min > x_max or y_min > y_max")
    return x0, x1, y0, y1


def _check_formula(formula: Formula, n_agents: int) -> None:
    """Reject what has no meaning before any evaluation starts."""
    props = formula.propositions()
    if props:
        raise ValueError(
            f"placeholder proposition(s) {', '.join(sorted(props))} have no meaning; "
            "replace them with planners.stl.formula.substitute() before evaluating"
        )
    bad = sorted(a for a in formula.agents() if not 0 <= a < n_agents)
    if bad:
        raise ValueError(
            f"formula names agent {bad[0]} but only {n_agents} trajectory(ies) were given "
            f"(agents 0..{n_agents - 1})"
        )


def _check_sharpness(sharpness: float) -> float:
    k = float(sharpness)
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"sharpness must be a positive finite number, got {sharpness!r}")
    return k


def _sample_index(times: np.ndarray, t: float) -> int:
    """Index of the sample at time t (within TIME_TOL), or a ValueError."""
    t = float(t)
    k = int(np.clip(np.searchsorted(times, t), 0, len(times) - 1))
    best = min((k, k - 1), key=lambda i: abs(times[i] - t) if i >= 0 else math.inf)
    if not abs(times[best] - t) <= TIME_TOL:
        raise ValueError(
            f"t={t!r} is not a sample time of the trajectory (samples run from "
            f"{float(times[0])!r} to {float(times[-1])!r}); evaluate at a sample time"
        )
    return best


def _window(times: np.ndarray, interval: Interval) -> tuple[np.ndarray, np.ndarray]:
    """Per sample k, the half-open index range [lo_k, hi_k) of samples in the window."""
    n = len(times)
    lo = np.searchsorted(times, times + interval.start - TIME_TOL, side="left")
    lo = np.maximum(lo, np.arange(n))  # never look back, even on sub-tolerance grids
    if interval.end == math.inf:
        hi = np.full(n, n)
    else:
        hi = np.searchsorted(times, times + interval.end + TIME_TOL, side="right")
    return lo.astype(np.intp), np.maximum(hi, lo).astype(np.intp)


@contextmanager
def _recursion_room(formula: Formula) -> Iterator[None]:
    """Evaluators recurse once per tree level (a few frames each): make room for deep trees."""
    old = sys.getrecursionlimit()
    need = 6 * formula.depth() + 1000
    if need > old:
        sys.setrecursionlimit(need)
    try:
        yield
    finally:
        if need > old:
            sys.setrecursionlimit(old)


def _operands(node: Formula) -> list[Formula]:
    """Operands of an and-chain or or-chain, flattened (iteratively, left to right)."""
    cls = type(node)
    out: list[Formula] = []
    stack = [node]
    while stack:
        cur = stack.pop()
        if type(cur) is cls:
            stack.append(cur.right)  # type: ignore[attr-defined]
            stack.append(cur.left)  # type: ignore[attr-defined]
        else:
            out.append(cur)
    return out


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

    def max(self, stack: np.ndarray) -> np.ndarray:
        """Max along axis 0 of an (m, N) stack."""
        if len(stack) == 1:  # exactly the item, as the symbolic form has it
            return stack[0]
        if self.exact:
            return stack.max(axis=0)
        return np.logaddexp.reduce(stack * self.k, axis=0) / self.k

    def min(self, stack: np.ndarray) -> np.ndarray:
        return -self.max(-stack)

    def suffix_max(self, v: np.ndarray) -> np.ndarray:
        """``out[j] = max(v[j:])`` for j = 0..N, with ``out[N] = -inf``."""
        acc = self.join.accumulate(self.lift(v)[::-1])[::-1]
        return self.lower(np.append(acc, -np.inf))


# --- the evaluator ---------------------------------------------------------------


class _Evaluator:
    """Robustness signal of every node, memoised per (node, bound agent)."""

    def __init__(self, sig: _Signals, boxes: Mapping[str, tuple[float, ...]], ops: _Ops) -> None:
        self.sig = sig
        self.boxes = boxes
        self.ops = ops
        self.n = len(sig.times)
        self.memo: dict[tuple[int, int | None], np.ndarray] = {}
        self.margins: dict[tuple[str, int], np.ndarray] = {}
        self.windows: dict[Interval, tuple[np.ndarray, np.ndarray]] = {}

    def window(self, interval: Interval) -> tuple[np.ndarray, np.ndarray]:
        if interval not in self.windows:
            self.windows[interval] = _window(self.sig.times, interval)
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
            inside = ops.max(np.stack([self.margin(node.region, i) for i in agents]))
            return inside if isinstance(node, Enter) else -inside
        if isinstance(node, Not):
            return -self.eval(node.arg, bound)
        if isinstance(node, (And, Or)):
            stack = np.stack([self.eval(c, bound) for c in _operands(node)])
            return ops.min(stack) if isinstance(node, And) else ops.max(stack)
        if isinstance(node, Implies):
            a, b = self.eval(node.left, bound), self.eval(node.right, bound)
            return ops.max(np.stack([-a, b]))
        if isinstance(node, Equiv):
            a, b = self.eval(node.left, bound), self.eval(node.right, bound)
            return ops.min(np.stack([ops.max(np.stack([-a, b])), ops.max(np.stack([a, -b]))]))
        if isinstance(node, EachAgent):
            return ops.min(np.stack([self.eval(node.arg, i) for i in range(self.sig.n_agents)]))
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
            out = self.ops.min(np.stack([x - x0, x1 - x, y - y0, y1 - y]))
            self.margins[(region, agent)] = out
        return out

    def window_max(self, v: np.ndarray, interval: Interval) -> np.ndarray:
        """Max of v over each sample's window (-inf where the window is empty)."""
        lo, hi = self.window(interval)
        n, ops = self.n, self.ops
        if np.all(hi == n):  # window reaches the end everywhere: one suffix pass
            return ops.suffix_max(v)[lo]
        lifted = np.append(ops.lift(v), -np.inf)  # index n reads as "nothing"
        acc = np.full(n, -np.inf)
        for d in range(int(np.max(hi - lo))):
            j = lo + d
            acc = ops.join(acc, lifted[np.where(j < hi, j, n)])
        return ops.lower(acc)

    def until(self, phi: np.ndarray, psi: np.ndarray, interval: Interval) -> np.ndarray:
        lo, hi = self.window(interval)
        n, ops = self.n, self.ops
        if ops.exact and np.all(hi == n):
            return _until_unbounded_exact(phi, psi, lo)
        # Offsets d = j - k: carry the (lifted) max of -phi[k..j-1] along.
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


def _until_unbounded_exact(phi: np.ndarray, psi: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Exact ``phi U[a,inf] psi`` in O(N log N) numpy steps, no per-sample Python.

    ``U0[k] = max(psi[k], min(phi[k], U0[k+1]))`` (the ``[0, inf]`` until) is
    the composition of the clamps ``x -> clip(x, psi[k], max(psi[k], phi[k]))``
    applied to ``-inf``; clamps compose into clamps, so a doubling (Hillis-Steele)
    suffix scan yields every ``U0[k]``. A window starting later (``lo_k > k``)
    also needs phi on ``[k, lo_k)``: ``U[k] = min(min(phi[k:lo_k]), U0[lo_k])``.
    """
    n = len(phi)
    low, high = psi.copy(), np.maximum(psi, phi)
    step = 1
    while step < n:  # C_k <- C_k o C_{k+step}
        l2, h2 = low[step:], high[step:]
        l1, h1 = low[:-step], high[:-step]
        low = np.concatenate([np.minimum(np.maximum(l2, l1), h1), low[n - step :]])
        high = np.concatenate([np.minimum(np.maximum(h2, l1), h1), high[n - step :]])
        step *= 2
    u0 = np.append(low, -np.inf)  # clip(-inf, low, high) = low
    out = u0[lo].copy()
    k = np.arange(n)
    padded = np.append(phi, np.inf)
    for d in range(int(np.max(lo - k))):
        out = np.minimum(out, padded[np.where(k + d < lo, k + d, n)])
    return out


def _evaluate(
    formula: Formula | str,
    trajectories: TrajectoryLike,
    regions: RegionMap,
    sharpness: float | None,
    t: float | None = None,
) -> tuple[np.ndarray, int]:
    """Check everything first, then the signal of the root (and the index of t, else 0)."""
    formula = _as_formula(formula)
    sig = _signals(trajectories)
    index = 0 if t is None else _sample_index(sig.times, t)
    _check_formula(formula, sig.n_agents)
    boxes = _boxes(formula, regions)
    ops = _Ops(None if sharpness is None else _check_sharpness(sharpness))
    with _recursion_room(formula):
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
    formula = _as_formula(formula)
    sig = _signals(trajectories)
    index = _sample_index(sig.times, t)
    _check_formula(formula, sig.n_agents)
    for part in parts:
        _check_formula(part, sig.n_agents)
    boxes = _boxes(formula, regions)
    for part in parts:
        boxes.update(_boxes(part, regions))
    evaluator = _Evaluator(sig, boxes, _Ops(None))
    with _recursion_room(formula):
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
    formula = _as_formula(formula)
    k = _check_sharpness(sharpness)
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
            ops = _operands(node)
            e = worst(*(err(c, bound) for c in ops))
            return smin(e, len(ops)) if isinstance(node, And) else smax(e, len(ops))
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

    with _recursion_room(formula):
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
