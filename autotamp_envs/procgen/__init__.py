"""Procedural scenario families: whole cases generated from a seed, at five named levels.

>>> import gymnasium as gym, autotamp_envs
>>> env = gym.make("autotamp/Maze-L3-v0")                      # the level's 50 dataset cases
>>> env = gym.make("autotamp/Maze-L3-v0", layout="per_reset")  # a fresh layout per reset(seed)
>>> from autotamp_envs import dataset
>>> len(dataset.load("Maze-L3"))
50

Every level ``<Family>-L<k>`` is a registered scenario, so Gymnasium,
PettingZoo, ``dataset``, ``autotamp eval``, the tables and the report know it.
A case is generated *witness first*: the family builds the layout, the task
tree and a plan that solves it; the checker accepts that plan; the time limit
follows from it by the suite's rule. Cases are never filtered by whether a
planner solves them. docs/procgen.md describes the families, knobs and levels.

How to add a family (the contract)
----------------------------------
1. Write one module ``autotamp_envs/procgen/<family>.py`` with:

   - a frozen dataclass of knobs (sizes, counts, widths, slack...), including
     ``waypoints: int``, the waypoint budget of a plan at that level;
   - ``LEVELS = {1: Knobs(...), ..., 5: Knobs(...)}``: level 1 about the paper's
     difficulty, 5 far beyond it; levels must grow along what is hard to do by
     hand (clutter off any grid, timing, shared passages, waypoint budgets), not
     only in size;
   - a subclass of :class:`~autotamp_envs.procgen.family.Family` setting
     ``name`` (``"Maze"``; scenarios become ``Maze-L1`` ... ``Maze-L5``),
     ``code`` (a seed code no other family uses), ``generalises``,
     ``constraint``, ``n_agents`` (or a ``robots`` knob, when the number of
     robots grows with the level: see ``Family.agents``), ``radius``, ``vmax``,
     ``levels``, and
     implementing ``workspace(knobs)``, ``max_regions(knobs)``,
     ``max_obstacles(knobs)`` (exact upper bounds: they size the observation
     spaces, also for per-reset layouts), ``horizon(knobs)`` (the longest time
     limit a case may get) and ``generate(knobs, rng) -> GeneratedCase``.

2. ``generate`` draws *only* from ``rng`` (a ``numpy.random.Generator``; no
   global state, no planner, no clock) and returns a
   :class:`~autotamp_envs.procgen.family.GeneratedCase`: ``regions``,
   ``obstacles`` (axis-aligned boxes, coordinates rounded to 0.001 m or
   coarser so the text shows them exactly), ``starts`` (rounded to 0.01),
   the task ``tree`` built from :mod:`autotamp_envs.procgen.task` (regions
   described with :func:`~autotamp_envs.procgen.task.describe_set`, phrasings
   from :func:`~autotamp_envs.procgen.task.choose_phrasings`), its
   ``instruction`` and ``formula`` (``task.instruction(tree)`` and
   ``task.formula(tree)``: never written by hand), and ``witness``: one timed
   plan ``(N, 3)`` per robot at 0.8 vmax
   (:func:`~autotamp_envs.procgen.family.witness_speed`) that the checker
   accepts (no contact, inside the workspace, the formula satisfied with
   positive robustness on the executed trajectory). Leave ``time_limit`` at
   0: :func:`~autotamp_envs.procgen.family.generate` sets it from the witness.
   Raise :class:`~autotamp_envs.procgen.family.Redraw` when a draw does not
   work out (the next stream of the same seed is tried); draws that break the
   level's bounds (limit beyond ``horizon``, witness over the budget) are
   redrawn automatically.

3. Register it at the end of this file: ``add_family(MyFamily())``.
   That makes five scenarios, their ids and their datasets (50 cases each, from
   :data:`~autotamp_envs.procgen.registration.SEED`).

4. Tests come from the registry (tests/envs/test_procgen.py runs over every
   registered family and level): add the new levels' dataset digests to
   tests/envs/procgen_digests.json (``python -m autotamp bench procgen
   --digests`` prints them), and make sure the read-back of instructions
   accepts your trees (new constructs need phrasings in ``task.PHRASES`` and
   both decoders of :mod:`autotamp_envs.procgen.readback`).
"""

from __future__ import annotations

from autotamp_envs.procgen.depot import Depot
from autotamp_envs.procgen.family import Family, GeneratedCase, Redraw, generate
from autotamp_envs.procgen.floorplan import FloorPlan
from autotamp_envs.procgen.gaps import Gaps
from autotamp_envs.procgen.maze import Maze
from autotamp_envs.procgen.registration import (
    CASES_PER_LEVEL,
    SEED,
    ProcgenScenario,
    digest,
    register_family,
)

FAMILIES: dict[str, Family] = {}


def add_family(family: Family) -> None:
    """Register a family's levels and list it in :data:`FAMILIES`."""
    register_family(family)
    FAMILIES[family.name] = family


def levels(family: str) -> list[str]:
    """The scenario names of a family's levels, in order (``["Maze-L1", ...]``)."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; families: {', '.join(FAMILIES)}")
    return [f"{family}-L{k}" for k in sorted(FAMILIES[family].levels)]


add_family(Maze())
add_family(FloorPlan())
add_family(Depot())
add_family(Gaps())

__all__ = [
    "CASES_PER_LEVEL",
    "FAMILIES",
    "SEED",
    "Family",
    "GeneratedCase",
    "ProcgenScenario",
    "Redraw",
    "add_family",
    "digest",
    "generate",
    "levels",
    "register_family",
]
