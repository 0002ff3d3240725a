"""Random planning problems that are known to be satisfiable: witness first, formula second.

A *world* is drawn first (a scenario map with its starts, or a random box world
of regions, obstacles and one to three robots), then a *witness*: per robot a
few region visits joined by shortest collision-free paths at half the speed
limit, with random stays, robots kept apart. Formulas are then drawn from a
grammar over every operator (``F``, ``G``, ``U`` with and without windows,
``->``, ``|``, ``<->``, ``each_agent``, agent-indexed atoms) up to a nesting
depth of 4, and a formula is kept only when the witness, as a plan, passes the
planner's own acceptance check (:func:`planners.planning.verify`) with exact
robustness above 5% of the smallest half-size of the regions it names, and
when robots that stay at their starts do *not* satisfy it (no problem is solved
by doing nothing). Every problem therefore has a known solution, the witness.

Each problem carries the operator class it was drawn for (the operator the
formula is guaranteed to contain) and its nesting depth (operators on the
longest path from a top-level conjunct down to an atom), so results can be
tabulated per class and depth.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

import autotamp_envs
from planners.planning import PlanningProblem, verify
from planners.planning.roadmap import Roadmap
from planners.planning.seeding import append_path
from planners.planning.spacetime import pair_conflicts
from planners.planning.verify import dense_trajectories
from planners.stl import robustness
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
    Or,
    Until,
    conjuncts,
)
from planners.stl.rewrite import rebuild, transform

OPERATOR_CLASSES = (
    "F",
    "G",
    "U",
    "F[a,b]",
    "G[a,b]",
    "U[a,b]",
    "->",
    "|",
    "<->",
    "each_agent",
    "agent atom",
)
"""The operator each problem is drawn to contain; "agent atom" only with several robots."""

MAX_DEPTH = 4
SCENARIO_WORLDS = ("HouseWorld1", "ChipsChallenge", "Overcooked", "Rover", "Wall")


@dataclass(frozen=True)
class GeneratedProblem:
    """A satisfiable problem, the witness that proves it, and what it was drawn for."""

    problem: PlanningProblem
    world: str  # "Scenario/instance" or "boxes"
    op_class: str
    depth: int
    witness: list[np.ndarray]
    witness_robustness: float


@dataclass
class _World:
    name: str
    regions: dict[str, list[float]]
    obstacles: list[list[float]]
    starts: np.ndarray
    workspace: list[float]
    radius: float
    vmax: float


def nesting_depth(formula: Formula) -> int:
    """Operators on the longest path from a top-level conjunct to an atom (``!`` counts)."""
    return max(c.depth() - 1 for c in conjuncts(formula))


def operator_classes(formula: Formula) -> set[str]:
    """The operator classes a formula contains (as in :data:`OPERATOR_CLASSES`)."""
    out: set[str] = set()
    for node in formula.walk():
        interval = getattr(node, "interval", None)
        windowed = interval is not None and not interval.is_default
        for kind, label in ((Finally, "F"), (Globally, "G"), (Until, "U")):
            if isinstance(node, kind):
                out.add(f"{label}[a,b]" if windowed else label)
        if isinstance(node, Implies):
            out.add("->")
        elif isinstance(node, Or):
            out.add("|")
        elif isinstance(node, Equiv):
            out.add("<->")
        elif isinstance(node, EachAgent):
            out.add("each_agent")
        elif isinstance(node, Enter) and node.agent is not None:
            out.add("agent atom")
    return out


# --- worlds -----------------------------------------------------------------------


def _scenario_world(rng: np.random.Generator) -> _World:
    name = SCENARIO_WORLDS[int(rng.integers(len(SCENARIO_WORLDS)))]
    sc = autotamp_envs.get_scenario(name)
    i = int(rng.integers(len(sc.instances)))
    inst = sc.instances[i]
    task = sc.default_task(i, rng)
    return _World(
        f"{name}/{inst.name}",
        inst.region_boxes(),
        [list(o.box) for o in inst.obstacles],
        np.array(task.starts, dtype=float),
        list(sc.workspace),
        float(sc.radius),
        float(inst.vmax),
    )


def _box_world(rng: np.random.Generator) -> _World:
    """4-6 regions and 0-4 obstacles in a 10 x 10 workspace, 1-3 robots of radius 0.2."""
    placed: list[list[float]] = []

    def draw_box(lo: float, hi: float, gap: float) -> list[float] | None:
        for _ in range(100):
            w, h = rng.uniform(lo, hi, size=2)
            x, y = rng.uniform(0.3, 9.7 - w), rng.uniform(0.3, 9.7 - h)
            box = [round(x, 2), round(x + w, 2), round(y, 2), round(y + h, 2)]
            if all(
                box[0] > b[1] + gap
                or b[0] > box[1] + gap
                or box[2] > b[3] + gap
                or b[2] > box[3] + gap
                for b in placed
            ):
                placed.append(box)
                return box
        return None

    regions = {}
    for k in range(int(rng.integers(4, 7))):
        box = draw_box(1.0, 2.5, 0.3)
        if box is not None:
            regions[f"region{k + 1}"] = box
    obstacles = []
    for _ in range(int(rng.integers(0, 5))):
        thin = rng.random() < 0.5
        box = draw_box(0.2, 0.4, 0.8) if thin else draw_box(0.6, 1.5, 0.8)
        if box is not None:
            if thin:  # a wall segment: stretch one side
                j = int(rng.integers(2))
                box[2 * j + 1] = round(min(box[2 * j] + rng.uniform(1.5, 3.0), 9.7), 2)
            obstacles.append(box)
    n = int(rng.integers(1, 4))
    radius = 0.2
    starts: list[np.ndarray] = []
    while len(starts) < n:
        q = rng.uniform(0.5, 9.5, size=2).round(2)
        near_obstacle = any(
            b[0] - 2 * radius < q[0] < b[1] + 2 * radius
            and b[2] - 2 * radius < q[1] < b[3] + 2 * radius
            for b in obstacles
        )
        if not near_obstacle and all(np.linalg.norm(q - s) > 6 * radius for s in starts):
            starts.append(q)
    return _World("boxes", regions, obstacles, np.array(starts), [0, 10, 0, 10], radius, 1.0)


# --- witnesses --------------------------------------------------------------------


def _witness(world: _World, rng: np.random.Generator) -> list[np.ndarray] | None:
    """Per robot 1-4 region visits at half the speed limit with random stays; robots apart."""
    scale = math.hypot(
        world.workspace[1] - world.workspace[0], world.workspace[3] - world.workspace[2]
    )
    keep = world.radius + 0.02 * scale
    obstacles = np.array(world.obstacles, dtype=float).reshape(-1, 4)
    inflated = obstacles + np.array([-keep, keep, -keep, keep])
    r = world.radius
    ws = world.workspace
    roadmap = Roadmap(inflated, np.array([ws[0] + r, ws[1] - r, ws[2] + r, ws[3] - r]), scale)
    names = sorted(world.regions)
    speed = 0.5 * world.vmax
    for _attempt in range(20):
        plans = []
        for q0 in world.starts:
            rows = [(float(q0[0]), float(q0[1]), 0.0)]
            q, t = q0.astype(float), 0.0
            for _ in range(int(rng.integers(1, 5))):
                box = np.array(world.regions[names[int(rng.integers(len(names)))]], dtype=float)
                half = 0.5 * min(box[1] - box[0], box[3] - box[2])
                inner = box + np.array([1, -1, 1, -1]) * 0.5 * half
                goal = np.array([rng.uniform(inner[0], inner[1]), rng.uniform(inner[2], inner[3])])
                if not roadmap.free(goal[None, :])[0]:
                    continue
                _cost, path = roadmap.path(q, goal)
                if path is None:
                    continue
                t = append_path(rows, path, t, speed)
                q = path[-1]
                if rng.random() < 0.5:
                    t += float(rng.uniform(0.5, 3.0))
                    rows.append((float(q[0]), float(q[1]), t))
            plans.append(np.array(rows))
        if any(len(w) < 2 for w in plans):
            continue
        end = max(float(w[-1, 2]) for w in plans)
        plans = [w if w[-1, 2] >= end else np.vstack([w, [*w[-1, :2], end]]) for w in plans]
        if len(plans) > 1 and pair_conflicts(plans, 2 * world.radius + 0.01 * scale):
            continue
        return plans
    return None


# --- formulas ---------------------------------------------------------------------


class _Grammar:
    """Random formulas over a world's regions and robots, with windows in its time span."""

    def __init__(self, world: _World, witness: list[np.ndarray], rng: np.random.Generator):
        self.rng = rng
        self.n = len(world.starts)
        self.span = max(float(w[-1, 2]) for w in witness)
        boxes = {k: np.array(v) for k, v in world.regions.items()}
        # regions the witness passes through are likelier atoms (formulas it can satisfy)
        visited = []
        for name, b in boxes.items():
            for w in witness:
                dense = np.linspace(0, 1, 200)[:, None]
                pts = w[:-1, None, :2] + dense[None] * (w[1:, None, :2] - w[:-1, None, :2])
                pts = pts.reshape(-1, 2)
                if np.any(
                    (pts[:, 0] > b[0])
                    & (pts[:, 0] < b[1])
                    & (pts[:, 1] > b[2])
                    & (pts[:, 1] < b[3])
                ):
                    visited.append(name)
                    break
        self.visited = visited or sorted(boxes)
        self.all = sorted(boxes)
        # where robots start: the left side of an until between atoms must hold there
        self.at_start = [
            name
            for name, b in boxes.items()
            if any(b[0] < q[0] < b[1] and b[2] < q[1] < b[3] for q in world.starts)
        ]

    def pick(self, items):
        return items[int(self.rng.integers(len(items)))]

    def atom(self, indexed: bool | None = None) -> Formula:
        region = self.pick(self.visited) if self.rng.random() < 0.8 else self.pick(self.all)
        if indexed is None:
            indexed = self.n > 1 and self.rng.random() < 0.4
        agent = int(self.rng.integers(self.n)) if indexed else None
        return Enter(region, agent)

    def window(self, short: bool = False) -> Interval:
        q = lambda x: round(2 * x) / 2  # noqa: E731 (half seconds)
        if short:
            a = q(self.rng.uniform(0, self.span))
            return Interval(a, a + q(self.rng.uniform(0.5, 3.0)))
        a = q(self.rng.uniform(0, 0.4 * self.span))
        return Interval(a, max(a + 0.5, q(a + self.rng.uniform(0.3, 1.1) * self.span)))

    def node(self, kind: str, depth: int) -> Formula:
        """A formula of nesting depth exactly ``depth`` whose root is ``kind``."""
        sub = depth - 1
        one = self.draw(sub)
        other = self.draw(int(self.rng.integers(0, sub + 1)))
        if self.rng.random() < 0.5:
            one, other = other, one
        if kind == "F":
            return Finally(self.draw(sub))
        if kind == "G":
            return Globally(self.draw(sub))
        if kind in ("U", "U[a,b]") and sub == 0 and self.at_start:
            one = Enter(self.pick(self.at_start))
        if kind == "U":
            return Until(one, other)
        if kind == "F[a,b]":
            return Finally(self.draw(sub), self.window())
        if kind == "G[a,b]":
            return Globally(self.draw(sub), self.window(short=True))
        if kind == "U[a,b]":
            return Until(one, other, self.window())
        if kind == "->":
            return Implies(one, other)
        if kind == "|":
            return Or(one, other)
        if kind == "<->":
            return Equiv(one, other)
        if kind == "each_agent":
            return EachAgent(self.draw(sub, bare=True))
        if kind == "!":
            return Not(self.draw(sub))
        if kind == "&":
            return And(one, other)
        raise ValueError(f"unknown operator kind {kind!r}")

    def draw(self, depth: int, *, bare: bool = False) -> Formula:
        """Any formula of nesting depth ``depth`` (``bare``: atoms without agent index)."""
        if depth <= 0:
            return self.atom(indexed=False if bare else None)
        kinds = ["F", "G", "U", "F[a,b]", "G[a,b]", "U[a,b]", "->", "|", "&", "!", "!", "F", "F"]
        kind = self.pick(kinds)
        if kind == "!" and depth == 1:
            return Not(self.atom(indexed=False if bare else None))
        out = self.node(kind, depth)
        return _strip_agents(out) if bare else out

    def formula(self, op_class: str, depth: int) -> Formula:
        """A conjunction of 1-3 clauses, the first rooted at (or containing) ``op_class``."""
        if op_class == "agent atom":
            head = self.node(self.pick(["F", "F[a,b]", "U", "G", "->"]), depth)
            head = _index_one_atom(head, self.rng, self.n)
        else:
            head = self.node(op_class, depth)
        parts = [head]
        for _ in range(int(self.rng.integers(0, 3))):
            parts.append(
                self.node(
                    self.pick(["F", "F", "G", "F[a,b]", "U", "->"]),
                    int(self.rng.integers(1, depth + 1)),
                )
            )
        self.rng.shuffle(parts)
        out = parts[0]
        for p in parts[1:]:
            out = And(out, p)
        return out


def _strip_agents(formula: Formula) -> Formula:
    """``formula`` with every atom's agent index dropped (the body of an ``each_agent``)."""
    return transform(formula, lambda n: Enter(n.region) if isinstance(n, Enter) else None)


def _index_one_atom(formula: Formula, rng: np.random.Generator, n: int) -> Formula:
    """``formula`` with one of its bare atoms outside ``each_agent`` bound to a random robot."""
    bound = {id(a) for e in formula.walk() if isinstance(e, EachAgent) for a in e.walk()}
    bare = [
        a for a in formula.walk() if isinstance(a, Enter) and a.agent is None and id(a) not in bound
    ]
    if not bare:
        return formula
    pick = bare[int(rng.integers(len(bare)))]
    agent = int(rng.integers(n))
    done = False

    def walk(node: Formula) -> Formula:
        nonlocal done
        if node is pick and not done:
            done = True
            return Enter(node.region, agent)
        if isinstance(node, EachAgent) or not node.children():
            return node
        return rebuild(node, [walk(c) for c in node.children()])

    return walk(formula)


# --- the generator ------------------------------------------------------------------


def generate(
    count: int, seed: int = 0, *, attempts: int = 400, box_share: float = 0.5
) -> Iterator[GeneratedProblem]:
    """``count`` satisfiable problems, cycling through every operator class and depth.

    Deterministic for a seed. A (class, depth) cell whose formulas the witness
    of ``attempts`` draws never satisfies gets a fresh world and witness.
    """
    rng = np.random.default_rng(seed)
    cells = [(c, d) for d in range(1, MAX_DEPTH + 1) for c in OPERATOR_CLASSES]
    made = 0
    k = 0
    while made < count:
        op_class, depth = cells[k % len(cells)]
        k += 1
        if depth == 1 and op_class in ("each_agent",):
            depth = 2  # each_agent over a bare atom only binds the atom at t = 0
        for _world_try in range(20):
            world = _box_world(rng) if rng.random() < box_share else _scenario_world(rng)
            if op_class == "agent atom" and len(world.starts) < 2:
                continue
            witness = _witness(world, rng)
            if witness is None:
                continue
            found = _draw_kept(world, witness, op_class, depth, rng, attempts)
            if found is not None:
                made += 1
                yield found
                break


def _draw_kept(
    world: _World,
    witness: list[np.ndarray],
    op_class: str,
    depth: int,
    rng: np.random.Generator,
    attempts: int,
) -> GeneratedProblem | None:
    grammar = _Grammar(world, witness, rng)
    horizon = math.ceil(1.2 * grammar.span)
    base = PlanningProblem(
        Finally(Enter(sorted(world.regions)[0])),
        world.regions,
        world.starts,
        obstacles=world.obstacles,
        workspace=world.workspace,
        radius=world.radius,
        vmax=world.vmax,
        horizon=horizon,
    )
    still = [np.array([[*q, 0.0], [*q, horizon]]) for q in world.starts]
    for _ in range(attempts):
        formula = grammar.formula(op_class, depth)
        if nesting_depth(formula) != depth or op_class not in operator_classes(formula):
            continue
        problem = base.replace(formula=formula)
        smallest = min(
            0.5 * min(b[1] - b[0], b[3] - b[2])
            for b in (world.regions[r] for r in formula.regions())
        )
        need = 0.05 * smallest
        rho = robustness(formula, dense_trajectories(problem, witness), world.regions)
        if not rho > need:
            continue
        if robustness(formula, dense_trajectories(problem, still), world.regions) > 0:
            continue  # satisfied by staying put: no planning problem
        check = verify(problem, witness)
        if check.ok and check.robustness > need:
            return GeneratedProblem(problem, world.name, op_class, depth, witness, check.robustness)
    return None
