"""The planning problem: geometry, agents, limits and the STL task, checked once.

A :class:`PlanningProblem` is what every planner call starts from. It is built
by the environments (``Scenario.planning_problem(case, formula)``) and by the
LLM methods; its constructor rejects malformed input with a ``ValueError``
naming the problem, so the planner itself never has to guess what a NaN or an
unknown region was meant to be. Whether a well-formed problem can be solved is
the planner's business (it answers ``"infeasible"``), not the constructor's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from planners.planning.geometry import Box, as_box
from planners.stl.formula import Formula


def _points(what: str, raw: Any) -> np.ndarray:
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected one (x, y) per agent, got {raw!r}") from None
    if arr.ndim == 1 and arr.shape == (2,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise ValueError(f"{what}: expected one (x, y) per agent, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        i = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ValueError(f"{what}: agent {i} has a non-finite coordinate {list(arr[i])}")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


def _positive(what: str, value: Any, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        rule = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{what} must be finite and {rule}, got {value!r}")
    return v


def inside_box(p: np.ndarray, box: Box) -> bool:
    """Whether point p lies strictly inside the box."""
    return box[0] < p[0] < box[1] and box[2] < p[1] < box[3]


class PlanningProblem:
    """A multi-robot STL motion planning problem on axis-aligned boxes.

    ``formula``: the task (a :class:`~planners.stl.formula.Formula` or infix
    text); ``regions``: name -> box ``[x_min, x_max, y_min, y_max]``;
    ``starts``: one ``(x, y)`` per agent; ``obstacles``: boxes no robot may
    touch; ``goals``: one ``(x, y)`` per agent where each plan must end, or
    None; ``workspace``: the box robots stay in (default: the bounding box of
    everything given); ``radius``: robot radius; ``vmax``: speed limit;
    ``horizon``: time limit in seconds.
    """

    formula: Formula
    regions: Mapping[str, Box]
    starts: np.ndarray
    obstacles: tuple[Box, ...]
    goals: np.ndarray | None
    workspace: Box
    radius: float
    vmax: float
    horizon: float

    __slots__ = (
        "_key",
        "formula",
        "goals",
        "horizon",
        "obstacles",
        "radius",
        "regions",
        "starts",
        "vmax",
        "workspace",
    )

    def __init__(
        self,
        formula: Formula | str,
        regions: Mapping[str, Sequence[float]],
        starts: Sequence[Sequence[float]] | np.ndarray,
        *,
        obstacles: Sequence[Sequence[float]] = (),
        goals: Sequence[Sequence[float]] | np.ndarray | None = None,
        workspace: Sequence[float] | None = None,
        radius: float = 0.0,
        vmax: float = 1.0,
        horizon: float = 10.0,
    ) -> None:
        if not isinstance(regions, Mapping):
            raise ValueError(f"regions must map names to boxes, got {type(regions).__name__}")
        boxes = {str(name): as_box(b, f"region {name!r}") for name, b in regions.items()}
        starts_arr = _points("starts", starts)
        n = starts_arr.shape[0]
        obs = tuple(as_box(b, f"obstacle {i}") for i, b in enumerate(obstacles))
        goals_arr = None
        if goals is not None:
            goals_arr = _points("goals", goals)
            if goals_arr.shape[0] != n:
                raise ValueError(f"goals: {goals_arr.shape[0]} goal(s) for {n} agent(s)")
        r = _positive("radius", radius, allow_zero=True)
        v = _positive("vmax", vmax)
        h = _positive("horizon", horizon)
        f = self._formula(formula, boxes, n)
        if workspace is None:
            pts = [starts_arr] + ([goals_arr] if goals_arr is not None else [])
            xs = [p[:, 0] for p in pts] + [np.array([b[0], b[1]]) for b in (*boxes.values(), *obs)]
            ys = [p[:, 1] for p in pts] + [np.array([b[2], b[3]]) for b in (*boxes.values(), *obs)]
            allx, ally = np.concatenate(xs), np.concatenate(ys)
            ws = (float(allx.min()), float(allx.max()), float(ally.min()), float(ally.max()))
            if ws[0] == ws[1] or ws[2] == ws[3]:
                raise ValueError(
                    f"workspace: everything given lies on one line or point {list(ws)}, so the "
                    "default workspace (their bounding box) has no room; pass workspace=[...]"
                )
        else:
            ws = as_box(workspace, "workspace", allow_flat=False)
        for i, p in enumerate(starts_arr):
            if not (ws[0] <= p[0] <= ws[1] and ws[2] <= p[1] <= ws[3]):
                raise ValueError(f"start of agent {i} {tuple(p)} lies outside the workspace {ws}")
            for j, b in enumerate(obs):
                if inside_box(p, b):
                    raise ValueError(
                        f"start of agent {i} {tuple(p)} lies inside obstacle {j} {list(b)}"
                    )
        for i in range(n):
            for j in range(i + 1, n):
                d = float(np.linalg.norm(starts_arr[i] - starts_arr[j]))
                if d < 2 * r or d == 0.0:
                    raise ValueError(
                        f"agents {i} and {j} overlap at the start: {d:.4g} apart, "
                        f"less than two radii ({2 * r:.4g})"
                    )
        set_ = object.__setattr__
        set_(self, "formula", f)
        set_(self, "regions", MappingProxyType(dict(boxes)))
        set_(self, "starts", starts_arr)
        set_(self, "obstacles", obs)
        set_(self, "goals", goals_arr)
        set_(self, "workspace", ws)
        set_(self, "radius", r)
        set_(self, "vmax", v)
        set_(self, "horizon", h)
        key = (
            tuple(sorted(boxes.items())),
            obs,
            ws,
            r,
            v,
            h,
            n,
            goals_arr is not None,
        )
        set_(self, "_key", key)

    @staticmethod
    def _formula(formula: Formula | str, boxes: Mapping[str, Box], n: int) -> Formula:
        if isinstance(formula, str):
            from planners.stl.parser import parse

            return parse(formula, boxes, n_agents=n)  # STLSyntaxError is a ValueError
        if not isinstance(formula, Formula):
            raise ValueError(
                f"formula must be an STL Formula or its infix text, got {type(formula).__name__}"
            )
        unknown = sorted(formula.regions() - set(boxes))
        if unknown:
            known = ", ".join(sorted(boxes)) or "(none)"
            raise ValueError(
                f"formula names unknown region(s) {', '.join(unknown)}; known: {known}"
            )
        bad = sorted(a for a in formula.agents() if not 0 <= a < n)
        if bad:
            raise ValueError(
                f"formula names agent {bad[0]} but there are {n} agent(s) (0..{n - 1})"
            )
        props = formula.propositions()
        if props:
            raise ValueError(
                f"formula has placeholder proposition(s) {', '.join(sorted(props))}; "
                "substitute them before planning"
            )
        return formula

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("PlanningProblem is immutable; use .replace(...) for a changed copy")

    # --- derived facts -----------------------------------------------------

    @property
    def n_agents(self) -> int:
        return int(self.starts.shape[0])

    @property
    def scale(self) -> float:
        """The workspace diagonal: the length unit tolerances are relative to."""
        ws = self.workspace
        return float(math.hypot(ws[1] - ws[0], ws[3] - ws[2]))

    @property
    def geometry_key(self) -> tuple:
        """Hashable signature of everything but the formula, starts and goals."""
        return self._key

    def replace(self, **changes: Any) -> PlanningProblem:
        """A copy with some fields changed (e.g. a corrected formula), validated again."""
        args: dict[str, Any] = {
            "formula": self.formula,
            "regions": self.regions,
            "starts": self.starts,
            "obstacles": self.obstacles,
            "goals": self.goals,
            "workspace": self.workspace,
            "radius": self.radius,
            "vmax": self.vmax,
            "horizon": self.horizon,
        }
        unknown = set(changes) - set(args)
        if unknown:
            raise TypeError(f"unknown field(s) {sorted(unknown)}")
        args.update(changes)
        formula = args.pop("formula")
        regions = args.pop("regions")
        starts = args.pop("starts")
        return PlanningProblem(formula, regions, starts, **args)

    def __repr__(self) -> str:
        return (
            f"PlanningProblem(formula={str(self.formula)!r}, regions={sorted(self.regions)}, "
            f"agents={self.n_agents}, obstacles={len(self.obstacles)}, "
            f"goals={'yes' if self.goals is not None else 'no'}, radius={self.radius}, "
            f"vmax={self.vmax}, horizon={self.horizon})"
        )
