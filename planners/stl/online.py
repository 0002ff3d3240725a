"""Online robustness: the value at ``t = 0`` of a growing trajectory, sample by sample.

:class:`OnlineMonitor` gives after every :meth:`~OnlineMonitor.update` exactly
what :func:`planners.stl.robustness.robustness` gives on the samples seen so
far (windows reaching past the last sample clipped, as there).

Two engines. Where the formula's nesting has a closed form (unbounded ``F``,
``G``, ``U`` nested to any depth, top-level windows, windows inside a
top-level ``G``: every operator nesting of the built-in scenarios' tasks but
windows nested deeper), :class:`planners.stl.closed_form.ClosedMonitor` runs,
amortised O(1) per sample (its docstring gives the algorithm per operator).
Everything else runs the general monitor below, which keeps, per formula
node, only what can still change:

* A node's value at sample k is *settled* once the newest sample lies beyond
  ``t_k`` plus the node's horizon (the sum of window ends down the tree):
  later samples cannot enter any window it reads. Settled values are kept and
  never recomputed; nodes without temporal operators settle on arrival.
* A temporal node read at one sample only (the root and the Boolean nodes
  under it, or a window of a window that has narrowed to one sample) keeps a
  running max/min (``F``, ``G``) or a running until state (``U``) over the
  settled part of its operand, so a long window costs O(1) per sample.
* Everything else, i.e. the not yet settled tail of each node, is recomputed
  per update with the linear-time window kernels over just that tail.

So the cost per sample is amortised O(1) per operator when the operands of
the temporal operators settle (windowed operands, predicates), and
O(unsettled tail) otherwise: an unbounded operator inside another temporal
operator (``F (enter(A) & F enter(B))``) never settles and is recomputed over
the whole history, with numpy, on each update.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planners.stl.closed_form import ClosedMonitor, Unsupported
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
    Until,
    chain_operands,
)
from planners.stl.signals import (
    TIME_TOL,
    Box,
    RegionMap,
    check_formula,
    check_trajectory,
    coerce_formula,
    region_boxes,
    shared_grid,
    split_agents,
    window_bounds,
)
from planners.stl.windows import until, window_max, window_min

Key = tuple[int, int | None]  # (id(node), agent bound by an enclosing each_agent)


class _Buffer:
    """A growable float array (amortised O(1) appends) holding ``[start, stop)`` of a signal."""

    def __init__(self) -> None:
        self.data = np.empty(16)
        self.start = 0
        self.stop = 0
        self._off = 0  # index of self.start in data

    def view(self, a: int, b: int) -> np.ndarray:
        return self.data[self._off + a - self.start : self._off + b - self.start]

    def restart(self, at: int) -> None:
        self.start = self.stop = at
        self._off = 0

    def append(self, values: np.ndarray) -> None:
        need = self._off + (self.stop - self.start) + len(values)
        if need > len(self.data):
            live = self.data[self._off : self._off + self.stop - self.start].copy()
            self.data = np.empty(max(16, 2 * (len(live) + len(values))))
            self.data[: len(live)] = live
            self._off = 0
        at = self._off + self.stop - self.start
        self.data[at : at + len(values)] = values
        self.stop += len(values)

    def drop_before(self, at: int) -> None:
        if self.start < at <= self.stop:
            self._off += at - self.start
            self.start = at


@dataclass
class _Node:
    """One (formula node, bound agent) pair of the evaluation DAG, with its running state."""

    node: Formula
    bound: int | None
    kids: list[Key]
    horizon: float  # seconds after t_k that the value at k can still depend on
    static: bool  # no temporal operator below: settled as soon as the sample arrives
    store: _Buffer = field(default_factory=_Buffer)
    settled: int = 0  # samples [0, settled) have final values
    agg: list[float] | None = None  # [k0, pos, acc, phimin]: running state at one sample


class OnlineMonitor:
    """Robustness at ``t = 0`` of a trajectory that arrives in pieces.

    >>> from planners.stl import OnlineMonitor
    >>> mon = OnlineMonitor("F enter(A)", {"A": [0, 1, 0, 1]})
    >>> mon.update([[-1.0, 0.5, 0.0], [-0.5, 0.5, 1.0]])
    -0.5
    >>> mon.update([[0.5, 0.5, 2.0]])
    0.5

    ``samples`` is the new part of the trajectory: a ``(k, 3)`` array of
    ``(x, y, t)`` rows for one robot, or a list of such arrays (one per robot,
    ``n_agents`` of them, on equal times). Times continue strictly after the
    last sample. The result is the robustness at the first sample of
    everything so far: ``robustness(formula, everything so far, regions)``
    for a trajectory that starts at ``t = 0``, and that at ``t = t_0`` otherwise.
    """

    def __init__(self, formula: Formula | str, regions: RegionMap, *, n_agents: int = 1) -> None:
        if isinstance(n_agents, bool) or not isinstance(n_agents, (int, np.integer)):
            raise TypeError(f"n_agents must be an integer, got {n_agents!r}")
        if n_agents < 1:
            raise ValueError(f"n_agents must be at least 1, got {n_agents}")
        self.formula = coerce_formula(formula)
        self.n_agents = int(n_agents)
        check_formula(self.formula, self.n_agents)
        self._boxes: dict[str, Box] = region_boxes(self.formula, regions)
        self._nodes: dict[Key, _Node] = {}
        self._root: Key = self._build(self.formula)
        self._order = self._parents_first()
        self._times = _Buffer()
        self._x = [_Buffer() for _ in range(self.n_agents)]
        self._y = [_Buffer() for _ in range(self.n_agents)]
        self._n = 0
        self._final: float | None = None
        self._last = math.nan
        self._last_t = math.nan
        try:  # the closed forms where they apply (planners.stl.closed_form)
            self._closed: ClosedMonitor | None = ClosedMonitor(
                self.formula, self._boxes, self.n_agents
            )
        except Unsupported:
            self._closed = None

    # --- public ---------------------------------------------------------------------

    @property
    def closed_form(self) -> bool:
        """Whether the closed forms of :mod:`planners.stl.closed_form` (O(1) a sample) apply."""
        return self._closed is not None

    @property
    def n_samples(self) -> int:
        """How many samples have been seen."""
        return self._n

    def update(self, samples: np.ndarray | Sequence[Any], *, check: bool = True) -> float:
        """Append samples; return the robustness at ``t = 0`` of everything seen so far.

        ``check=False`` skips the validation of ``samples`` (shapes, finite values,
        times continuing, one grid): for callers that built them (an environment).
        """
        arrays = self._checked(samples) if check else _as_list(samples)
        k = arrays[0].shape[0]
        if k == 0:
            if self._n == 0:
                raise ValueError("no samples yet: the first update needs at least one sample")
            return self._last
        self._n += k
        self._last_t = float(arrays[0][-1, 2])
        if self._closed is not None:
            self._last = self._closed.update(
                [a[:, 0] for a in arrays], [a[:, 1] for a in arrays], arrays[0][:, 2]
            )
            return self._last
        self._times.append(arrays[0][:, 2])
        for i, arr in enumerate(arrays):
            self._x[i].append(arr[:, 0])
            self._y[i].append(arr[:, 1])
        if self._final is None:
            self._last = self._evaluate()
        return self._last

    # --- input ------------------------------------------------------------------------

    def _checked(self, samples: Any) -> list[np.ndarray]:
        return check_samples(samples, self.n_agents, self._last_t if self._n else None)

    # --- the evaluation DAG -------------------------------------------------------------

    def _build(self, root: Formula) -> Key:
        """Create a _Node per (node, bound) reachable from the root; returns the root key."""
        stack: list[tuple[Formula, int | None, bool]] = [(root, None, False)]
        while stack:
            node, bound, expanded = stack.pop()
            key = (id(node), bound)
            if key in self._nodes:
                continue
            kids = self._children(node, bound)
            if not expanded:
                stack.append((node, bound, True))
                stack.extend((c, b, False) for c, b in kids if (id(c), b) not in self._nodes)
                continue
            horizon, static = 0.0, True
            for c, b in kids:
                child = self._nodes[(id(c), b)]
                horizon = max(horizon, child.horizon)
                static = static and child.static
            if isinstance(node, (Finally, Globally, Until)):
                horizon += node.interval.end
                static = False
            self._nodes[key] = _Node(node, bound, [(id(c), b) for c, b in kids], horizon, static)
        return (id(root), None)

    def _children(self, node: Formula, bound: int | None) -> list[tuple[Formula, int | None]]:
        if isinstance(node, EachAgent):
            return [(node.arg, i) for i in range(self.n_agents)]
        if isinstance(node, (And, Or)):
            return [(c, bound) for c, _ in chain_operands(node)]
        return [(c, bound) for c in node.children()]

    def _parents_first(self) -> list[Key]:
        order: list[Key] = []
        done: set[Key] = set()
        stack: list[tuple[Key, bool]] = [(self._root, False)]
        while stack:
            key, expanded = stack.pop()
            if key in done:
                continue
            if expanded:
                done.add(key)
                order.append(key)
                continue
            stack.append((key, True))
            stack.extend((k, False) for k in self._nodes[key].kids if k not in done)
        return order[::-1]

    # --- one update ---------------------------------------------------------------------

    def _evaluate(self) -> float:
        n = self._n
        times = self._times.view(0, n)
        t_last = float(times[-1])
        need: dict[Key, list[int]] = {self._root: [0, 1]}
        opened: dict[Key, int] = {}
        for key in self._order:  # parents first: what each node must provide now
            if key not in need:
                continue
            p, q = need[key]
            st = self._nodes[key]
            a = max(p, st.store.stop) if st.store.start <= p <= st.store.stop else p
            opened[key] = a
            if a < q:
                for kid, (lo, hi) in self._kid_ranges(st, a, q, times):
                    if lo < hi:
                        have = need.setdefault(kid, [lo, hi])
                        have[0], have[1] = min(have[0], lo), max(have[1], hi)
        values: dict[Key, tuple[int, np.ndarray]] = {}
        for key in reversed(self._order):  # children first: compute, then settle
            if key not in need:
                continue
            st = self._nodes[key]
            p, q = need[key]
            a = opened[key]
            fresh = self._compute(st, a, q, times, values) if a < q else np.empty(0)
            vals = np.concatenate([st.store.view(p, a), fresh]) if a > p else fresh
            values[key] = (p, vals)
            self._settle(st, p, q, vals, times, t_last)
        root = self._nodes[self._root]
        value = float(values[self._root][1][0])
        if root.settled >= 1:
            self._final = value
        return value

    def _settle(
        self, st: _Node, p: int, q: int, vals: np.ndarray, times: np.ndarray, t_last: float
    ) -> None:
        n = len(times)
        if st.static:
            st.settled = n
        elif math.isinf(st.horizon):
            st.settled = 0
        else:
            slack = 4 * TIME_TOL + 1e-12 * (abs(t_last) + st.horizon)
            st.settled = int(np.searchsorted(times, t_last - st.horizon - slack, side="right"))
        store = st.store
        if not store.start <= p <= store.stop:
            store.restart(p)
        store.drop_before(p)
        upto = min(q, st.settled)
        if upto > store.stop:
            store.append(vals[store.stop - p : upto - p])

    def _kid_ranges(
        self, st: _Node, a: int, q: int, times: np.ndarray
    ) -> list[tuple[Key, tuple[int, int]]]:
        """The sample ranges each child must provide for this node's values on [a, q)."""
        node = st.node
        if not isinstance(node, (Finally, Globally, Until)):
            return [(kid, (a, q)) for kid in st.kids]
        lo, hi = window_bounds(times, node.interval, at=np.array([a, q - 1]))
        if q - a == 1:  # read at one sample: running state over the settled operand
            pos = self._running(st, a, int(lo[0]))[1]
            start = int(pos) if isinstance(node, Until) else max(int(pos), int(lo[0]))
            return [(kid, (start, int(hi[0]))) for kid in st.kids]
        start = a if isinstance(node, Until) else int(lo[0])
        return [(kid, (start, int(hi[1]))) for kid in st.kids]

    def _running(self, st: _Node, k0: int, lo0: int) -> list[float]:
        """The running state of a temporal node read at sample k0 (reset if k0 changed)."""
        if st.agg is None or st.agg[0] != k0:
            node = st.node
            start = k0 if isinstance(node, Until) else lo0
            neutral = math.inf if isinstance(node, Globally) else -math.inf
            st.agg = [k0, start, neutral, math.inf]
        return st.agg

    def _compute(
        self,
        st: _Node,
        a: int,
        q: int,
        times: np.ndarray,
        values: Mapping[Key, tuple[int, np.ndarray]],
    ) -> np.ndarray:
        """Values of one node on [a, q) from its children's values of this update."""

        def kid(key: Key, lo: int, hi: int) -> np.ndarray:
            if lo >= hi:  # nothing asked of the child (empty windows)
                return np.empty(0)
            p, arr = values[key]
            return arr[lo - p : hi - p]

        node = st.node
        if isinstance(node, (Enter, NotEnter)):
            agent = node.agent if node.agent is not None else st.bound
            agents = range(self.n_agents) if agent is None else [agent]
            x0, x1, y0, y1 = self._boxes[node.region]
            inside = np.full(q - a, -math.inf)
            for i in agents:
                x, y = self._x[i].view(a, q), self._y[i].view(a, q)
                margin = np.minimum(np.minimum(x - x0, x1 - x), np.minimum(y - y0, y1 - y))
                inside = np.maximum(inside, margin)
            return inside if isinstance(node, Enter) else -inside
        if isinstance(node, Not):
            return -kid(st.kids[0], a, q)
        if isinstance(node, (And, EachAgent)):
            return np.minimum.reduce([kid(k, a, q) for k in st.kids])
        if isinstance(node, Or):
            return np.maximum.reduce([kid(k, a, q) for k in st.kids])
        if isinstance(node, (Implies, Equiv)):
            left, right = kid(st.kids[0], a, q), kid(st.kids[1], a, q)
            out = np.maximum(-left, right)
            return out if isinstance(node, Implies) else np.minimum(out, np.maximum(left, -right))
        if isinstance(node, (Finally, Globally, Until)):
            return self._temporal(st, a, q, times, kid)
        raise TypeError(f"not an STL node: {node!r}")

    def _temporal(self, st: _Node, a: int, q: int, times: np.ndarray, kid: Any) -> np.ndarray:
        node = st.node
        interval: Interval = node.interval  # type: ignore[attr-defined]
        ks = np.arange(a, q)
        lo, hi = window_bounds(times, interval, at=ks)
        if q - a == 1:
            return np.array([self._running_value(st, a, int(lo[0]), int(hi[0]), kid)])
        if isinstance(node, Until):
            top = int(hi[-1])
            phi, psi = kid(st.kids[0], a, top), kid(st.kids[1], a, top)
            return until(phi, psi, ks - a, lo - a, hi - a)
        base, top = int(lo[0]), int(hi[-1])
        v = kid(st.kids[0], base, top)
        reduce = window_max if isinstance(node, Finally) else window_min
        return reduce(v, lo - base, hi - base)

    def _running_value(self, st: _Node, k0: int, lo0: int, hi0: int, kid: Any) -> float:
        """Fold the newly settled operand samples into the running state; add the open tail."""
        agg = self._running(st, k0, lo0)
        node = st.node
        kids = [self._nodes[k] for k in st.kids]
        ready = min(min(c.settled for c in kids), hi0)
        if isinstance(node, Until):
            pos = int(agg[1])
            phi, psi = kid(st.kids[0], pos, hi0), kid(st.kids[1], pos, hi0)
            terms, mins = _until_terms(phi, psi, pos, lo0, agg[3])
            cut = max(ready - pos, 0)
            if cut:
                agg[2] = max(agg[2], float(terms[:cut].max()))
                agg[3] = float(mins[cut - 1])
                agg[1] = pos + cut
            return max(agg[2], float(terms[cut:].max(initial=-math.inf)))
        pos = max(int(agg[1]), lo0)
        v = kid(st.kids[0], pos, hi0)
        cut = max(ready - pos, 0)
        if isinstance(node, Finally):
            if cut:
                agg[2] = max(agg[2], float(v[:cut].max()))
            value = max(agg[2], float(v[cut:].max(initial=-math.inf)))
        else:
            if cut:
                agg[2] = min(agg[2], float(v[:cut].min()))
            value = min(agg[2], float(v[cut:].min(initial=math.inf)))
        agg[1] = pos + cut
        return value


def check_samples(samples: Any, n_agents: int, last_t: float | None) -> list[np.ndarray]:
    """New samples as one ``(k, 3)`` array per robot, checked; ``last_t``: the time before."""
    if isinstance(samples, (list, tuple)) and len(samples) == 0:
        raise ValueError("samples is empty: pass a (k, 3) array (or one per robot)")
    items, many = split_agents(samples)
    if n_agents > 1 and not many:
        raise ValueError(
            f"this monitor follows {n_agents} robots: pass a list of "
            f"{n_agents} (k, 3) arrays, one per robot"
        )
    if len(items) != n_agents:
        raise ValueError(f"got samples for {len(items)} robot(s); this monitor follows {n_agents}")
    arrays = [check_trajectory(a, i, allow_empty=True) for i, a in enumerate(items)]
    sizes = {a.shape[0] for a in arrays}
    if len(sizes) > 1:
        raise ValueError(
            f"robots must have equally many new samples, got {[a.shape[0] for a in arrays]}"
        )
    if arrays[0].shape[0]:
        shared_grid(arrays)
        first = float(arrays[0][0, 2])
        if last_t is not None and not first > last_t:
            last = last_t
            raise ValueError(
                f"times must continue strictly after the last sample: got t={first!r} "
                f"after t={last!r}"
            )
    return arrays


class PartsMonitor:
    """Online robustness of several formulas on one trajectory (a task's top-level parts).

    ``update(samples)`` returns each formula's value, as one
    :class:`OnlineMonitor` per formula would; the closed forms share the
    predicates' values between the formulas.
    """

    def __init__(
        self, formulas: Sequence[Formula | str], regions: RegionMap, *, n_agents: int = 1
    ) -> None:
        parts = [coerce_formula(f) for f in formulas]
        if not parts:
            raise ValueError("formulas is empty: give at least one formula")
        first = OnlineMonitor(parts[0], regions, n_agents=n_agents)  # checks the arguments
        boxes: dict[str, Box] = {}
        for f in parts:
            check_formula(f, n_agents)
            boxes.update(region_boxes(f, regions))
        self._closed = ClosedMonitor(parts, boxes, n_agents)
        self._open = {
            i: first if i == 0 else OnlineMonitor(f, regions, n_agents=n_agents)
            for i, (f, top) in enumerate(zip(parts, self._closed.tops, strict=True))
            if top is None
        }
        self.n_agents = int(n_agents)
        self._last_t: float | None = None

    def update(self, samples: np.ndarray | Sequence[Any], *, check: bool = True) -> list[float]:
        """Append samples; each formula's robustness at ``t = 0`` of everything so far."""
        arrays = check_samples(samples, self.n_agents, self._last_t) if check else _as_list(samples)
        if arrays[0].shape[0] == 0:
            raise ValueError("no samples: pass at least one new sample")
        self._last_t = float(arrays[0][-1, 2])
        out = self._closed.update_parts(
            [a[:, 0] for a in arrays], [a[:, 1] for a in arrays], arrays[0][:, 2]
        )
        for i, mon in self._open.items():
            out[i] = mon.update(arrays, check=False)
        return out


def _as_list(samples: Any) -> list[np.ndarray]:
    return [samples] if isinstance(samples, np.ndarray) else list(samples)


def _until_terms(
    phi: np.ndarray, psi: np.ndarray, pos: int, lo0: int, phimin: float
) -> tuple[np.ndarray, np.ndarray]:
    """Until terms ``min(psi[j], min(phi[k0..j-1]))`` for j from ``pos``, given the min of
    phi on [k0, pos); also the running min of phi up to and including each j."""
    mins = np.minimum.accumulate(np.minimum(phi, phimin)) if len(phi) else phi
    before = np.concatenate([[phimin], mins[:-1]]) if len(phi) else phi
    j = np.arange(pos, pos + len(psi))
    terms = np.where(j >= lo0, np.minimum(psi, before), -math.inf)
    return terms, mins


__all__ = ["OnlineMonitor", "PartsMonitor"]
