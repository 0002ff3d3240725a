"""Held-out-style problems with recurring visits: witness first, formula second.

The shapes a model writes for "keep coming back": each robot (or one robot for
several regions at once) must be in a region within every window of a span,
``G[0,S] F[0,w] enter(R)``, while the team also makes one-off visits
(``F enter(O)``), visits in order (``F (enter(A) & F enter(B))``) and visits
by a deadline (``F[0,d] enter(O)``). One to three robots, on the random box
worlds and the scenario maps of :mod:`autotamp.bench.random_problems`.

Each problem is built from a *witness*: per robot a cyclic tour of its
recurrence regions at half the speed limit, with its one-off visits put into
the first rounds, robots kept apart. The span, the windows and the deadlines
are then read off the witness with slack (windows 1.25-1.6 times the longest
gap between the witness's visits), so the witness satisfies the formula by
construction; a formula is kept only when the witness passes the suite's
acceptance check (:func:`planners.planning.verify`, exact robustness above 5%
of the smallest half-size of the regions named), when rtamt (where installed)
also finds it satisfied on a uniform resampling, and when robots that stay at
their starts do not satisfy it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from autotamp.bench.random_problems import _box_world, _scenario_world, _World
from planners.planning import PlanningProblem, verify
from planners.planning.roadmap import Roadmap
from planners.planning.seeding import append_path
from planners.planning.spacetime import pair_conflicts
from planners.planning.verify import dense_trajectories, hold_until, required_duration
from planners.stl import robustness
from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Finally,
    Formula,
    Globally,
    Interval,
    Not,
    Or,
)

SHAPES = ("recurrence", "recurrences of one robot", "each_agent recurrence")
"""What each problem is drawn around (cycled): one recurrence per robot, one robot
serving two or three, every robot serving the same region."""


@dataclass(frozen=True)
class RecurringProblem:
    """A satisfiable problem with recurring visits, its witness, and what it mixes."""

    problem: PlanningProblem
    world: str
    shape: str
    goals: tuple[str, ...]  # the other goals mixed in: "visit", "order", "deadline"
    witness: list[np.ndarray]
    witness_robustness: float


def _half(q: float) -> float:
    return math.ceil(2 * q) / 2


def _tour(
    world: _World,
    roadmap: Roadmap,
    rng: np.random.Generator,
    rec: list[list[str]],
    once: list[list[str]],
) -> list[tuple[np.ndarray, list[tuple[str, float]]]] | None:
    """Per robot a timed witness plan and its visits (region, time deep inside)."""
    speed = 0.5 * world.vmax
    out = []
    shared = set(rec[0]).intersection(*rec[1:]) if len(rec) > 1 else set()
    # a region every robot visits: a strip each, in the order of the robots' starts, and
    # each robot patrols on its own side (fewer crossing paths)
    lane = {int(i): k for k, i in enumerate(np.argsort(world.starts[:, 0]))}
    for i, (q0, cycle, extra) in enumerate(zip(world.starts, rec, once, strict=True)):
        rows = [(float(q0[0]), float(q0[1]), 0.0)]
        q, t = q0.astype(float), 0.0
        rounds = int(rng.integers(3, 5))
        order: list[str | None] = []
        for k in range(rounds):
            # one region: a patrol that leaves it (a free point) and comes back
            order += [*cycle, None] if len(cycle) == 1 else cycle
            if k == 0:  # the one-off visits go into the first round
                for name in extra:
                    order.insert(int(rng.integers(1, len(order) + 1)), name)
        order += cycle
        visits = []
        ws = world.workspace
        for name in order:
            if name is None:  # somewhere near the patrolled region, clear of obstacles
                home = np.array(world.regions[cycle[0]], dtype=float)
                if cycle[0] in shared:
                    q = world.starts[i]
                    home = np.array([q[0], q[0], q[1], q[1]], dtype=float)
                reach = 0.25 * (ws[1] - ws[0])
                inner = np.array(
                    [
                        max(ws[0] + 0.5, home[0] - reach),
                        min(ws[1] - 0.5, home[1] + reach),
                        max(ws[2] + 0.5, home[2] - reach),
                        min(ws[3] - 0.5, home[3] + reach),
                    ]
                )
            else:
                box = np.array(world.regions[name], dtype=float)
                half = 0.5 * min(box[1] - box[0], box[3] - box[2])
                inner = box + np.array([1, -1, 1, -1]) * 0.5 * half
                if name in shared:  # strips along the longer side, apart from each other
                    k, m = lane[i], len(rec)
                    axis = 0 if box[1] - box[0] >= box[3] - box[2] else 2
                    lo, size = box[axis], box[axis + 1] - box[axis]
                    inner[axis : axis + 2] = [lo + (k + 0.3) * size / m, lo + (k + 0.7) * size / m]
            for _draw in range(10):
                goal = np.array([rng.uniform(inner[0], inner[1]), rng.uniform(inner[2], inner[3])])
                if roadmap.free(goal[None, :])[0]:
                    break
            else:
                return None
            _cost, path = roadmap.path(q, goal)
            if path is None:
                return None
            t = append_path(rows, path, t, speed)
            q = path[-1]
            if rng.random() < 0.3:
                t += float(rng.uniform(0.3, 1.5))
                rows.append((float(q[0]), float(q[1]), t))
            if name is not None:
                visits.append((name, t))
        out.append((np.array(rows), visits))
    return out


def _formula(
    world: _World,
    shape: str,
    tours: list[tuple[np.ndarray, list[tuple[str, float]]]],
    rec: list[list[str]],
    once: list[list[str]],
    rng: np.random.Generator,
) -> tuple[Formula, tuple[str, ...]]:
    """The recurrences, windows and deadlines read off the witness, with slack."""
    n = len(tours)
    parts: list[Formula] = []
    slack = float(rng.uniform(1.25, 1.6))
    windows: dict[tuple[int, str], tuple[float, float, float]] = {}  # from, window, to
    for i, ((_, visits), cycle) in enumerate(zip(tours, rec, strict=True)):
        for r in cycle:
            times = [t for name, t in visits if name == r]
            gap = max(b - a for a, b in itertools.pairwise(times))
            # the span: from the first visit to before the last (which covers its end)
            end = math.floor(2 * 0.95 * times[-1]) / 2
            windows[(i, r)] = (math.floor(2 * times[0]) / 2, _half(slack * gap + 0.5), end)
    if shape == "each_agent recurrence":
        r = rec[0][0]
        start = max(windows[(i, r)][0] for i in range(n))
        w = max(windows[(i, r)][1] for i in range(n))
        span = min(windows[(i, r)][2] for i in range(n))
        parts.append(EachAgent(Globally(Finally(Enter(r), Interval(0, w)), Interval(start, span))))
    for (i, r), (start, w, span) in windows.items():
        if shape == "each_agent recurrence" and r == rec[0][0]:
            continue
        atom = Enter(r, i if n > 1 else None)
        parts.append(Globally(Finally(atom, Interval(0, w)), Interval(start, span)))
    goals: list[str] = []
    for i, ((_, visits), extra) in enumerate(zip(tours, once, strict=True)):
        for name in extra:
            first = min(t for v, t in visits if v == name)
            kind = str(rng.choice(["visit", "order", "deadline"]))
            later = [v for v, t in visits if t > first and v != name]
            if kind == "deadline":
                parts.append(Finally(Enter(name), Interval(0, _half(1.3 * first + 1.0))))
            elif kind == "order" and later:
                then = later[int(rng.integers(len(later)))]
                agent = i if n > 1 else None
                parts.append(Finally(And(Enter(name, agent), Finally(Enter(then, agent)))))
            else:
                kind = "visit"
                parts.append(Finally(Enter(name)))
            goals.append(kind)
    if rng.random() < 0.3 and len(world.regions) > sum(
        len(c) + len(e) for c, e in zip(rec, once, strict=True)
    ):
        used = {r for c in rec for r in c} | {r for e in once for r in e}
        free = [r for r in sorted(world.regions) if r not in used]
        avoid = free[int(rng.integers(len(free)))]
        passed = any(_passes(plan, world.regions[avoid]) for plan, _visits in tours)
        if not passed:
            parts.append(Globally(Not(Enter(avoid))))
            goals.append("avoid")
    rng.shuffle(parts)  # type: ignore[arg-type]
    out = parts[0]
    for p in parts[1:]:
        out = And(out, p)
    return out, tuple(goals)


def _extent(box: list[float]) -> tuple[float, float]:
    return (box[1] - box[0], box[3] - box[2])


def _recurring(formula: Formula) -> bool:
    """Whether every ``G[a,b] F[0,w]`` spans at least one and a half windows (a real
    recurrence, not one visit in a late window)."""
    for node in formula.walk():
        if isinstance(node, Globally) and isinstance(node.arg, Finally):
            g, f = node.interval, node.arg.interval
            if g.end - g.start < 1.5 * f.end:
                return False
    return True


def _passes(plan: np.ndarray, box: list[float]) -> bool:
    dense = np.linspace(0, 1, 50)[:, None]
    pts = plan[:-1, None, :2] + dense[None] * (plan[1:, None, :2] - plan[:-1, None, :2])
    pts = pts.reshape(-1, 2)
    return bool(
        np.any(
            (pts[:, 0] > box[0] - 0.3)
            & (pts[:, 0] < box[1] + 0.3)
            & (pts[:, 1] > box[2] - 0.3)
            & (pts[:, 1] < box[3] + 0.3)
        )
    )


def generate(count: int, seed: int = 0, *, box_share: float = 0.6) -> Iterator[RecurringProblem]:
    """``count`` satisfiable problems with recurring visits, cycling through :data:`SHAPES`.

    Deterministic for a seed."""
    rng = np.random.default_rng([seed, 23])
    made = 0
    k = 0
    while made < count:
        shape = SHAPES[k % len(SHAPES)]
        k += 1
        for _try in range(50):
            world = _box_world(rng) if rng.random() < box_share else _scenario_world(rng)
            found = _draw(world, shape, rng)
            if found is not None:
                made += 1
                yield found
                break


def _draw(world: _World, shape: str, rng: np.random.Generator) -> RecurringProblem | None:
    n = len(world.starts)
    names = sorted(world.regions)
    if n > 3 or len(names) < 3 or (shape == "each_agent recurrence" and n < 2):
        return None
    picks = [str(x) for x in rng.permutation(names)]
    rec: list[list[str]] = []
    once: list[list[str]] = []
    pool = list(picks)
    if shape == "each_agent recurrence":  # the widest region, room for a strip per robot
        pool.sort(key=lambda x: max(_extent(world.regions[x])))
    common = pool.pop()
    if shape == "each_agent recurrence" and max(_extent(world.regions[common])) < 0.8 * n:
        return None
    for i in range(n):
        if shape == "recurrences of one robot" and i == 0:
            size = min(int(rng.integers(2, 4)), len(pool))
        else:
            size = 1
        mine = [common] if shape == "each_agent recurrence" else []
        while len(mine) < size and pool:
            mine.append(pool.pop())
        if not mine:
            mine = [common]
        rec.append(mine)
    for _i in range(n):
        extra = []
        if pool and rng.random() < 0.8:
            extra.append(pool.pop())
        once.append(extra)
    if not any(once):
        once[0].append(picks[0] if picks[0] not in rec[0] else picks[-1])
        once[0] = [x for x in once[0] if x not in rec[0]]
    scale = math.hypot(
        world.workspace[1] - world.workspace[0], world.workspace[3] - world.workspace[2]
    )
    keep = world.radius + 0.02 * scale
    obstacles = np.array(world.obstacles, dtype=float).reshape(-1, 4)
    inflated = obstacles + np.array([-keep, keep, -keep, keep])
    r, ws = world.radius, world.workspace
    roadmap = Roadmap(inflated, np.array([ws[0] + r, ws[1] - r, ws[2] + r, ws[3] - r]), scale)
    tours = _tour(world, roadmap, rng, rec, once)
    if tours is None:
        return None
    for _shift in range(16):  # robots that meet: one starts its tour a little later
        plans = [plan for plan, _ in tours]
        end = max(float(w[-1, 2]) for w in plans)
        plans = [w if w[-1, 2] >= end else np.vstack([w, [*w[-1, :2], end]]) for w in plans]
        if n == 1 or not pair_conflicts(plans, 2 * world.radius + 0.01 * scale):
            break
        i = int(rng.integers(n))
        delay = float(rng.uniform(1.0, max(6.0, 0.1 * end)))
        plan, visits = tours[i]
        later = np.vstack([plan[:1], plan + np.array([0.0, 0.0, delay])])
        tours[i] = (later, [(v, t + delay) for v, t in visits])
    else:
        return None
    try:
        formula, goals = _formula(world, shape, tours, rec, once, rng)
    except ValueError:  # a span that ends before it starts: no recurrence to ask for
        return None
    if not _recurring(formula):
        return None
    base = PlanningProblem(
        formula,
        world.regions,
        world.starts,
        obstacles=world.obstacles,
        workspace=world.workspace,
        radius=world.radius,
        vmax=world.vmax,
        horizon=1.0,
    )
    horizon = math.ceil(1.2 * max(end, required_duration(base.replace(horizon=1e9))))
    problem = base.replace(horizon=horizon)
    need = 0.05 * min(
        0.5 * min(b[1] - b[0], b[3] - b[2]) for b in (world.regions[x] for x in formula.regions())
    )
    still = [np.array([[*q, 0.0], [*q, horizon]]) for q in world.starts]
    if robustness(formula, dense_trajectories(problem, still), world.regions) > 0:
        return None
    check = verify(problem, plans)
    if not (check.ok and check.robustness > need):
        return None
    if rtamt_robustness(problem, plans) is False:
        return None
    return RecurringProblem(problem, world.name, shape, goals, plans, check.robustness)


# --- rtamt, the independent judge ---------------------------------------------------


def rtamt_available() -> bool:
    """Whether rtamt can be imported (its wheels exist below Python 3.12)."""
    try:
        import rtamt  # noqa: F401
    except ImportError:
        return False
    return True


def rtamt_robustness(problem: PlanningProblem, plans: list[np.ndarray]) -> bool | None:
    """rtamt's verdict (robustness > 0) on the plan resampled uniformly (no robot moving
    more than the acceptance check's resolution between samples, at most 3,000 samples)
    and held still to the end of the formula's windows; None where rtamt is not
    installed. Window bounds must be multiples of 0.5 s (as the generator draws them)."""
    if not rtamt_available():
        return None
    import rtamt

    from planners.planning.geometry import interpolate
    from planners.planning.verify import resolution

    plans = hold_until(plans, required_duration(problem))
    end = max(float(w[-1, 2]) for w in plans)
    dt = max(min(0.1, resolution(problem) / problem.vmax), end / 3000)
    # a binary fraction of 0.5 s: the generator's bounds are exact multiples of it
    dt = 0.5 / 2 ** math.ceil(math.log2(0.5 / dt))
    times = np.arange(0.0, end + 0.5 * dt, dt)
    spec = rtamt.StlDiscreteTimeSpecification()
    data: dict[str, list[float]] = {"time": times.tolist()}
    for i, w in enumerate(plans):
        xy = interpolate(w, times)
        spec.declare_var(f"x{i}", "float")
        spec.declare_var(f"y{i}", "float")
        data[f"x{i}"] = xy[:, 0].tolist()
        data[f"y{i}"] = xy[:, 1].tolist()
    spec.set_sampling_period(dt, "s", 0.1)
    spec.spec = to_rtamt(problem.formula, problem.regions, problem.n_agents, end + dt)
    spec.parse()
    out = spec.evaluate(data)
    return float(out[0][1]) > 0


def to_rtamt(formula: Formula, regions: dict, n_agents: int, horizon: float) -> str:
    """rtamt text with the same meaning: a box as four half-planes, agents spelled out
    (a bare atom: some robot; ``each_agent``: every robot)."""

    def box(region: str, i: int) -> str:
        x0, x1, y0, y1 = (float(v) for v in regions[region])
        return f"((x{i} > {x0!r}) and (x{i} < {x1!r}) and (y{i} > {y0!r}) and (y{i} < {y1!r}))"

    def iv(interval: Interval) -> str:
        if interval.is_default:
            return ""
        e = horizon if math.isinf(interval.end) else interval.end
        return f"[{float(interval.start)!r}:{float(e)!r}]"

    def go(g: Formula, bound: int | None) -> str:
        if isinstance(g, Enter):
            who = g.agent if g.agent is not None else bound
            agents = range(n_agents) if who is None else [who]
            return "(" + " or ".join(box(g.region, i) for i in agents) + ")"
        if isinstance(g, Not):
            return f"(not {go(g.arg, bound)})"
        if isinstance(g, (And, Or)):
            word = "and" if isinstance(g, And) else "or"
            return f"({go(g.left, bound)} {word} {go(g.right, bound)})"
        if isinstance(g, EachAgent):
            return "(" + " and ".join(go(g.arg, i) for i in range(n_agents)) + ")"
        if isinstance(g, Finally):
            return f"(eventually{iv(g.interval)}{go(g.arg, bound)})"
        if isinstance(g, Globally):
            return f"(always{iv(g.interval)}{go(g.arg, bound)})"
        raise TypeError(f"no rtamt form for {type(g).__name__} in this generator")

    return go(formula, None)
