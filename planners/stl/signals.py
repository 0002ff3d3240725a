"""The signal contract every STL evaluator shares: checked inputs, time grids, windows.

The exact and smooth robustness (:mod:`planners.stl.robustness`), the CasADi
form (:mod:`planners.stl.symbolic`), the online monitor
(:mod:`planners.stl.online`), the state sequence and the planner all take the
same inputs; this module checks them once, with messages that name the agent,
row or region at fault, and turns intervals into sample index ranges.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from planners.stl.formula import Formula, Interval
from planners.stl.parser import as_formula

#: Tolerance (seconds) when matching window bounds and evaluation times to samples.
TIME_TOL = 1e-9

TrajectoryLike = np.ndarray | Sequence[Any]
RegionMap = Mapping[str, Sequence[float]]
Box = tuple[float, float, float, float]


class UnknownRegionError(KeyError, ValueError):
    """A formula names a region the region map lacks (catchable as either error)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def coerce_formula(formula: Formula | str | Sequence[str]) -> Formula:
    """A Formula, or its text in either form; anything else is a TypeError."""
    if isinstance(formula, (Formula, str, list, tuple)):
        return as_formula(formula)
    raise TypeError(f"expected an STL Formula (or its text), got {type(formula).__name__}")


def split_agents(trajectories: TrajectoryLike) -> tuple[list[Any], bool]:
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


def check_trajectory(raw: Any, agent: int, *, allow_empty: bool = False) -> np.ndarray:
    """One agent's ``(N, 3)`` trajectory as floats: finite, times strictly increasing."""
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"trajectory of agent {agent} is not a numeric (N, 3) array: {exc}"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(
            f"trajectory of agent {agent} has shape {arr.shape}; expected (N, 3) rows of (x, y, t)"
        )
    if arr.shape[0] == 0 and not allow_empty:
        raise ValueError(f"trajectory of agent {agent} has no samples")
    if not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ValueError(f"trajectory of agent {agent} has a non-finite value in row {row}")
    steps = np.diff(arr[:, 2])
    if np.any(steps <= 0):
        row = int(np.argmax(steps <= 0)) + 1
        raise ValueError(
            f"times of agent {agent} must be strictly increasing: row {row} has "
            f"t={float(arr[row, 2])!r} after t={float(arr[row - 1, 2])!r}"
        )
    return arr


def check_times(times: Any) -> np.ndarray:
    """A 1-D, finite, strictly increasing time grid (a CasADi column is accepted)."""
    arr = np.asarray(times, dtype=float)
    if arr.ndim == 2 and 1 in arr.shape:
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
class Signals:
    """Positions of every agent on the common grid: x, y of shape (A, N), times (N,)."""

    x: np.ndarray
    y: np.ndarray
    times: np.ndarray

    @property
    def n_agents(self) -> int:
        return self.x.shape[0]


def shared_grid(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """The common time column of checked per-agent arrays, or a ValueError naming the gap."""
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
    return base


def signals(trajectories: TrajectoryLike) -> Signals:
    """Checked trajectories of one or several agents as :class:`Signals`."""
    items, _ = split_agents(trajectories)
    arrays = [check_trajectory(a, i) for i, a in enumerate(items)]
    base = shared_grid(arrays)
    stacked = np.stack(arrays)
    return Signals(x=stacked[:, :, 0], y=stacked[:, :, 1], times=base.copy())


def check_box(name: str, raw: Any) -> Box:
    """One region's box ``[x_min, x_max, y_min, y_max]``: four finite, ordered numbers."""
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


def region_boxes(formula: Formula, regions: RegionMap) -> dict[str, Box]:
    """The checked boxes of the regions the formula names (UnknownRegionError if missing)."""
    if not isinstance(regions, Mapping):
        raise TypeError(
            f"regions must map names to [x_min, x_max, y_min, y_max], got {type(regions).__name__}"
        )
    boxes: dict[str, Box] = {}
    for name in sorted(formula.regions()):
        if name not in regions:
            known = ", ".join(sorted(map(str, regions))) or "(none)"
            raise UnknownRegionError(f"unknown region {name!r}; known: {known}")
        boxes[name] = check_box(name, regions[name])
    return boxes


def check_formula(formula: Formula, n_agents: int) -> None:
    """Reject what has no meaning (placeholders, agents beyond those given) before evaluating."""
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


def check_sharpness(sharpness: float) -> float:
    """The smoothing sharpness k as a positive finite float."""
    k = float(sharpness)
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"sharpness must be a positive finite number, got {sharpness!r}")
    return k


def sample_index(times: np.ndarray, t: float) -> int:
    """Index of the sample at time ``t`` (within TIME_TOL), or a ValueError."""
    t = float(t)
    k = int(np.clip(np.searchsorted(times, t), 0, len(times) - 1))
    best = min((k, k - 1), key=lambda i: abs(times[i] - t) if i >= 0 else math.inf)
    if not abs(times[best] - t) <= TIME_TOL:
        raise ValueError(
            f"t={t!r} is not a sample time of the trajectory (samples run from "
            f"{float(times[0])!r} to {float(times[-1])!r}); evaluate at a sample time"
        )
    return best


def window_bounds(
    times: np.ndarray, interval: Interval, at: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per sample k (all of them, or the indices ``at``), the index range ``[lo_k, hi_k)``
    of the samples j with ``t_k + a <= t_j <= t_k + b`` (within TIME_TOL), never before k.

    Both bounds are non-decreasing in k; an empty window has ``lo_k == hi_k``.
    """
    n = len(times)
    ks = np.arange(n) if at is None else np.asarray(at, dtype=np.intp)
    tk = times[ks]
    lo = np.searchsorted(times, tk + interval.start - TIME_TOL, side="left")
    lo = np.maximum(lo, ks)  # never look back, even on sub-tolerance grids
    if interval.end == math.inf:
        hi = np.full(len(ks), n)
    else:
        hi = np.searchsorted(times, tk + interval.end + TIME_TOL, side="right")
    return lo.astype(np.intp), np.maximum(hi, lo).astype(np.intp)


@contextmanager
def recursion_room(formula: Formula) -> Iterator[None]:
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


__all__ = [
    "TIME_TOL",
    "Box",
    "RegionMap",
    "Signals",
    "TrajectoryLike",
    "UnknownRegionError",
    "check_box",
    "check_formula",
    "check_sharpness",
    "check_times",
    "check_trajectory",
    "coerce_formula",
    "recursion_room",
    "region_boxes",
    "sample_index",
    "shared_grid",
    "signals",
    "split_agents",
    "window_bounds",
]
