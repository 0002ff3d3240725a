"""What a family is: a seeded generator of whole cases, with named levels of knobs.

A family turns knobs and a random stream into a :class:`GeneratedCase`:
layout, task tree, instruction, reference formula and a witness plan. The
time limit is not the family's to choose: :func:`generate` derives it from
the witness by the suite's rule (the witness runs at 0.8 vmax; the limit is
its duration rounded up to 0.01 s, paper section IV).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

import numpy as np

from autotamp_envs.procgen.task import TaskTree
from autotamp_envs.routes import Box, Point
from autotamp_envs.scenario import LIMIT_SPEED_FRACTION, Instance, Obstacle, Region

#: Draws tried per case before a family's knobs are declared unworkable.
MAX_TRIES = 200


class Redraw(Exception):
    """Raised by a family's ``generate`` when this draw does not fit (the next one is tried).

    Draws are never redrawn because of the planner: only because the layout or
    the witness breaks the level's bounds (too long, too many waypoints).
    """


@dataclass(frozen=True)
class GeneratedCase:
    """One generated case. ``witness`` is one timed plan ``(N, 3)`` per robot at
    :data:`~autotamp_envs.scenario.LIMIT_SPEED_FRACTION` of vmax, accepted by the checker."""

    regions: tuple[Region, ...]
    obstacles: tuple[Obstacle, ...]
    starts: tuple[Point, ...]
    tree: TaskTree
    instruction: str
    formula: str
    witness: tuple[np.ndarray, ...]
    vmax: float
    goals: tuple[Point | None, ...] | None = None
    time_limit: float = 0.0
    stats: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def witness_duration(self) -> float:
        return max(float(w[-1, 2]) for w in self.witness)

    @property
    def witness_waypoints(self) -> int:
        return max(len(w) for w in self.witness)

    def instance(self, name: str, source: str) -> Instance:
        """The case's geometry as a scenario instance."""
        return Instance(
            name=name,
            regions=self.regions,
            obstacles=self.obstacles,
            starts=self.starts,
            vmax=self.vmax,
            source=source,
            new=True,
        )


class Family:
    """Base class of a family (see the contract in :mod:`autotamp_envs.procgen`)."""

    #: Scenario names are ``<name>-L<k>``; ids ``autotamp/<name>-L<k>-v0``.
    name: ClassVar[str]
    #: Part of every case seed (never reuse another family's).
    code: ClassVar[int]
    #: Which scenarios of the paper it generalises (docs and the text observation).
    generalises: ClassVar[str]
    n_agents: ClassVar[int] = 1
    radius: ClassVar[float]
    vmax: ClassVar[float]
    #: Level number -> knobs (a frozen dataclass); level 1 is about the paper's difficulty.
    levels: ClassVar[dict[int, Any]]
    #: What the tables print under the level's column.
    constraint: ClassVar[str] = "Procedural"

    def workspace(self, knobs: Any) -> Box:
        raise NotImplementedError

    def max_regions(self, knobs: Any) -> int:
        raise NotImplementedError

    def max_obstacles(self, knobs: Any) -> int:
        raise NotImplementedError

    def horizon(self, knobs: Any) -> float:
        """Longest time limit a case of these knobs may get (a draw beyond it is redrawn)."""
        raise NotImplementedError

    def agents(self, knobs: Any) -> int:
        """Robots at this level (``n_agents`` unless the level's knobs say otherwise)."""
        return int(getattr(knobs, "robots", self.n_agents))

    def waypoint_budget(self, knobs: Any) -> int:
        """Most waypoints a plan may have at this level (the env enforces it)."""
        return int(knobs.waypoints)

    def generate(self, knobs: Any, rng: np.random.Generator) -> GeneratedCase:
        """One case (``time_limit`` left at 0: :func:`generate` sets it), or :class:`Redraw`."""
        raise NotImplementedError

    def summary(self, knobs: Any) -> str:
        """One line on a level, for the docs and the text observation."""
        return ", ".join(f"{f.name}={getattr(knobs, f.name)}" for f in fields(knobs))

    def knobs(self, level: int | None = None, **overrides: Any) -> Any:
        """The knobs of a named level (default 1) with ``overrides`` (raw knobs for users)."""
        base = self.levels[1 if level is None else level]
        return replace(base, **overrides) if overrides else base


def limit_from_witness(duration: float) -> float:
    """The suite's rule on the witness's duration at 0.8 vmax: rounded up to 0.01 s."""
    return math.ceil(duration * 100 - 1e-9) / 100


def witness_speed(family: Family) -> float:
    return LIMIT_SPEED_FRACTION * family.vmax


def generate(family: Family, knobs: Any, seed: list[int]) -> GeneratedCase:
    """The case of ``seed``: the first draw of its streams that fits the level's bounds.

    Each try ``k`` uses ``numpy.random.default_rng([*seed, k])``, so a case is
    a function of its seed alone (the same bytes on every machine).
    """
    horizon = family.horizon(knobs)
    for k in range(MAX_TRIES):
        rng = np.random.default_rng([*seed, k])
        try:
            case = family.generate(knobs, rng)
        except Redraw:
            continue
        limit = limit_from_witness(case.witness_duration)
        if (
            limit > horizon
            or case.witness_waypoints > family.waypoint_budget(knobs)
            or len(case.obstacles) > family.max_obstacles(knobs)
            or len(case.regions) > family.max_regions(knobs)
        ):
            continue
        return replace(case, time_limit=limit, stats={**case.stats, "tries": k + 1})
    raise RuntimeError(f"{family.name}: no draw of seed {seed} fits the knobs {knobs}")
