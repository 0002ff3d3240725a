"""Depot layouts: conditional obligations per robot, as a model writes them for a warehouse.

A depot has shelves (walls) with one-robot aisles between them, pickups inside
the aisles, drop-offs along the front and robots starting between them. The
task is the shape a model writes for "every pickup is collected and whoever
picks something up brings it to a drop-off":

    F enter(pickup1) & ... & F enter(pickupK)
    & each_agent(G (enter(pickup1) | ... | enter(pickupK) -> F (enter(drop1) | enter(drop2))))

The time limit allows a balanced split of the pickups (about K / robots each,
with a return to a drop-off) at half the speed limit, so one robot doing most
of the pickups may not fit. Layouts are drawn for 2-8 robots and 4-12 pickups.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from planners.planning import PlanningProblem, PlanResult

RADIUS = 0.15
VMAX = 1.0


@dataclass(frozen=True)
class DepotProblem:
    """One depot layout and its task."""

    problem: PlanningProblem
    robots: int
    pickups: int
    aisles: int


def depot_formula(pickups: list[str], drops: list[str]) -> str:
    """Every pickup visited by some robot; each robot that enters one then reaches a drop-off."""
    visits = " & ".join(f"F enter({p})" for p in pickups)
    anyp = " | ".join(f"enter({p})" for p in pickups)
    anyd = " | ".join(f"enter({d})" for d in drops)
    return f"{visits} & each_agent(G ({anyp} -> F ({anyd})))"


def depot_problem(robots: int, pickups: int, seed: int = 0) -> DepotProblem:
    """A random depot for ``robots`` (1-8) robots and ``pickups`` (1-16) pickups."""
    if not (1 <= robots <= 8 and 1 <= pickups <= 16):
        raise ValueError(f"a depot takes 1-8 robots and 1-16 pickups, got {robots}, {pickups}")
    rng = np.random.default_rng([seed, robots, pickups])
    aisles = max(2, math.ceil(pickups / 2), math.ceil(robots / 2))
    aisle, shelf = 0.9, 0.5  # one robot (radius 0.15 plus clearance) at a time
    width = 1.0 + aisles * (aisle + shelf) + shelf
    height = 8.0
    x = 1.0
    obstacles: list[list[float]] = []
    slots: list[tuple[float, float]] = []  # (aisle left x, y) where a pickup may go
    for _ in range(aisles):
        obstacles.append([round(x, 3), round(x + shelf, 3), 3.0, 7.4])
        left = x + shelf
        for y in (3.6, 5.6):
            slots.append((left, y + float(rng.uniform(-0.3, 0.3))))
        x = left + aisle
    obstacles.append([round(x, 3), round(x + shelf, 3), 3.0, 7.4])
    regions: dict[str, list[float]] = {}
    order = rng.permutation(len(slots))[:pickups]
    names = []
    for k, j in enumerate(sorted(order)):
        left, y = slots[j]
        name = f"pickup{k + 1}"
        regions[name] = [
            round(left + 0.15, 3),
            round(left + aisle - 0.15, 3),
            round(y, 3),
            round(y + 0.6, 3),
        ]
        names.append(name)
    # drop-offs: loading docks along the front, room for the robots to wait side by side
    drops = ["drop1"] if rng.random() < 0.3 else ["drop1", "drop2"]
    dock = min(2.4, 0.5 * width - 0.4)
    regions["drop1"] = [0.2, round(0.2 + dock, 3), 0.2, 1.4]
    if len(drops) == 2:
        regions["drop2"] = [round(width - 0.2 - dock, 3), round(width - 0.2, 3), 0.2, 1.4]
    xs = np.linspace(1.6, width - 1.6, robots) if robots > 1 else np.array([width / 2])
    starts = [(round(float(q), 3), round(2.2 + float(rng.uniform(-0.2, 0.2)), 3)) for q in xs]
    # time for a balanced split: per robot its share of the pickups, each a trip into an
    # aisle and back, at half the speed limit, plus the way to a drop-off
    share = math.ceil(pickups / robots)
    trip = 2 * 5.0 + 0.5 * width
    horizon = math.ceil((share * trip + width) / (0.5 * VMAX))
    problem = PlanningProblem(
        depot_formula(names, drops),
        regions,
        starts,
        obstacles=obstacles,
        workspace=[0.0, round(width, 3), 0.0, height],
        radius=RADIUS,
        vmax=VMAX,
        horizon=float(horizon),
    )
    return DepotProblem(problem, robots, pickups, aisles)


SIZES = [(n, k) for n in (2, 3, 4, 6, 8) for k in (4, 6, 8, 12)]
"""The (robots, pickups) pairs of the benchmark, cycled."""


def generate(count: int, seed: int = 0) -> Iterator[DepotProblem]:
    """``count`` depots cycling through :data:`SIZES`; deterministic for a seed."""
    for k in range(count):
        robots, pickups = SIZES[k % len(SIZES)]
        yield depot_problem(robots, pickups, seed=seed * 1000 + k)


def pickups_per_robot(problem: PlanningProblem, result: PlanResult) -> list[int]:
    """How many pickups each robot was given: from the visit sequences of the seed the
    planner returned (regions passed on the way to another do not count); empty when the
    plan did not come from a seed of the search."""
    from planners.planning.reading import read_task
    from planners.stl import normal_form

    seeds = result.stats.get("seeds", [])
    if not result.solved or not seeds or not result.mechanism.startswith("search"):
        return []
    targets = read_task(normal_form(problem.formula, problem.horizon), problem.n_agents).targets
    return [
        sum(targets[ti].region.startswith("pickup") for ti in seq) for seq in seeds[-1]["state"]
    ]
