"""What a formula asks of the motion, as far as a discrete search needs to know.

The NLP optimises the whole formula; the discrete search that seeds it only
needs a coarse reading: which regions must be *visited* (atoms that appear
with positive polarity), for how long (``G[c,d]`` under the visit), within
which absolute window (a top-level ``F[a,b]``), which regions must be
*avoided* (negative polarity), from when (the start, or each entry of some
region) and until which other region is visited (``!enter(door) U
enter(key)``), and which visit must come last. The reading may be
incomplete or loose: every candidate plan is judged by exact robustness, so a
wrong guess costs search time, never a wrong answer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Equiv,
    Finally,
    Formula,
    Globally,
    Implies,
    Not,
    NotEnter,
    Or,
    Until,
    chain_operands,
    conjuncts,
    postorder,
)
from planners.stl.rewrite import transform, without_agents

EACH = -1
"""Agent marker: a bare predicate inside ``each_agent`` (bound to every agent in turn)."""


@dataclass(frozen=True)
class Target:
    """A region some agent should visit: ``agent`` None = any agent."""

    region: str
    agent: int | None
    dwell: float = 0.0  # seconds to stay once inside; inf = until the end
    earliest: float = 0.0  # absolute time the visit must not end before
    deadline: float = math.inf  # absolute time by which to arrive
    last: bool = False  # no other target after it ("finally in A, and never again elsewhere")
    # recurrence (G[a,b] F[c,d] enter(R)): the robot must be in R at some time of every
    # window [s, s + period] for s from ``earliest`` (a + c) to ``span_end`` (b + c);
    # ``repeats`` visits spaced 0.9 period apart would cover the span
    period: float = 0.0
    repeats: int = 0
    span_end: float = 0.0

    @property
    def terminal(self) -> bool:
        return math.isinf(self.dwell)

    @property
    def closing(self) -> bool:
        """Whether the visit must end the agent's sequence."""
        return self.terminal or self.last


@dataclass
class TaskReading:
    """The coarse reading of a formula for ``n_agents`` agents."""

    targets: list[Target]
    avoid: set[str] = field(default_factory=set)  # regions with negative polarity
    unlock: dict[str, set[str]] = field(default_factory=dict)  # region -> regions lifting it
    # region -> regions whose every entry puts its avoidance in force (again): the premise
    # of G (enter(a) -> (!r U enter(b))), the witness region a of F (enter(a) & G !r)
    rearm: dict[str, set[str]] = field(default_factory=dict)
    # avoidances in force from t = 0 (the others start with a region of ``rearm``:
    # "F (enter(x) & G !y)" keeps y out only once x is entered)
    from_start: set[str] = field(default_factory=set)
    conjuncts: list[Formula] = field(default_factory=list)  # top-level conjunction
    # regions visited "then" after another visit (F (enter(a) & F enter(b)): b): a robot's
    # sequence is scored as if it went to one of them after its last visit
    followups: set[str] = field(default_factory=set)

    def blocked(self, visited: Sequence[str]) -> set[str]:
        """Regions to keep out of, given the regions visited so far, in order."""
        out = set()
        for r in self.avoid:
            arms = self.rearm.get(r, set())
            last = max((i for i, v in enumerate(visited) if v in arms), default=-1)
            if last < 0 and r not in self.from_start:
                continue  # not armed yet
            keys = self.unlock.get(r, set())
            if any(v in keys for v in visited[last + 1 :]):
                continue
            out.add(r)
        return out


def _interval_end(node: Finally | Globally) -> float:
    return node.interval.end


def read_task(formula: Formula, n_agents: int) -> TaskReading:
    """Visit targets, avoided regions and unlock relations of a formula."""
    raw: dict[tuple[str, int | None], Target] = {}
    avoid: set[str] = set()
    unlock: dict[str, set[str]] = {}
    rearm: dict[str, set[str]] = {}
    from_start: set[str] = set()
    followups: set[str] = set()
    after: dict[str, set[str]] = {}  # F (enter(x) & G !y ...): regions kept out once in x

    def add_target(
        region: str,
        agent: int | None,
        dwell: float,
        lo: float,
        hi: float,
        recurrence: tuple[float, int, float] = (0.0, 0, 0.0),
    ) -> None:
        agents: list[int | None] = list(range(n_agents)) if agent == EACH else [agent]
        for a in agents:
            key = (region, a)
            old = raw.get(key)
            if old is None:
                raw[key] = Target(region, a, dwell, lo, hi, False, *recurrence)
            else:
                if old.repeats > recurrence[1]:
                    recurrence = (old.period, old.repeats, old.span_end)
                raw[key] = Target(
                    region,
                    a,
                    max(old.dwell, dwell),
                    max(old.earliest, lo),
                    min(old.deadline, hi),
                    False,
                    *recurrence,
                )

    # walk: (node, polarity, bound agent marker, top-level window or None, temporal stack,
    # arm: None where an avoidance holds from t = 0, else the regions whose entry starts
    # it: the premise of enter(a) -> ..., the regions an F's witness is in, F (enter(a) & ...))
    # window: absolute (lo, hi) of a top-level F chain; under anything else it is None.
    stack: list[tuple[Formula, int, int | None, tuple[float, float] | None, tuple, frozenset]] = [
        (formula, 1, None, (0.0, 0.0), (), None)
    ]
    while stack:
        node, pol, bound, window, temporal, arm = stack.pop()
        if isinstance(node, (Enter, NotEnter)):
            agent = node.agent if node.agent is not None else bound
            positive = (pol > 0) == isinstance(node, Enter)
            if not positive:
                avoid.add(node.region)
                if arm is None:
                    from_start.add(node.region)
                else:
                    rearm.setdefault(node.region, set()).update(arm)
                continue
            if (
                pol > 0
                and len(temporal) >= 2
                and all(isinstance(t, Finally) for t in temporal[-2:])
            ):
                followups.add(node.region)
            dwell = 0.0
            lo, hi = window if window is not None else (0.0, math.inf)
            if temporal and isinstance(temporal[-1], Globally) and pol > 0:
                g = temporal[-1]
                dwell = g.interval.end - g.interval.start
                lo, hi = lo + g.interval.start, hi + g.interval.start
                # the visit must last until the end of the G window
                lo = lo + (0.0 if math.isinf(dwell) else dwell)
            recurrence = _recurrence(temporal) if pol > 0 else None
            if recurrence is not None:
                first, period, repeats, end = recurrence
                add_target(node.region, agent, 0.0, first, math.inf, (period, repeats, end))
                continue
            add_target(node.region, agent, dwell, 0.0 if math.isinf(dwell) else lo, hi)
            continue
        if isinstance(node, Not):
            stack.append((node.arg, -pol, bound, None, temporal, arm))
        elif isinstance(node, Or) and (common := _agent_symmetric(node)) is not None:
            # "robot 0 does phi or robot 1 does phi": some robot does phi, whichever the
            # search assigns (exact robustness judges the assignment)
            stack.append((common, pol, bound, window, temporal, arm))
        elif isinstance(node, And | Or):
            keep = window if (isinstance(node, And) and pol > 0) else None
            stack.append((node.right, pol, bound, keep, temporal, arm))
            stack.append((node.left, pol, bound, keep, temporal, arm))
        elif isinstance(node, Implies):
            triggers = _atoms(node.left, 1)
            fire = _armed_by(arm, triggers) if pol > 0 else arm
            stack.append((node.right, pol, bound, None, temporal, fire))
            if pol > 0 and triggers and isinstance(node.right, Finally):
                # a response (P -> F Q): entering P is allowed, it asks for a later Q
                followups.update(a.region for a in _atoms(node.right, 1))
            else:
                stack.append((node.left, -pol, bound, None, temporal, arm))
        elif isinstance(node, Equiv):
            for side in (node.left, node.right):
                stack.append((side, pol, bound, None, temporal, arm))
                stack.append((side, -pol, bound, None, temporal, arm))
        elif isinstance(node, EachAgent):
            stack.append((node.arg, pol, EACH if bound is None else bound, window, temporal, arm))
        elif isinstance(node, Finally | Globally):
            if isinstance(node, Finally) and pol > 0:
                _note_final_visits(node.arg, after)
            inner = None
            if isinstance(node, Finally) and pol > 0 and window is not None and not temporal:
                a, b = node.interval.start, node.interval.end
                inner = (window[0] + a, window[1] + b)
            elif isinstance(node, Globally) and pol > 0 and window is not None:
                inner = window
            # under negation F and G swap roles; record the effective operator
            if pol > 0:
                eff: Formula = node
            elif isinstance(node, Finally):
                eff = Globally(node.arg, node.interval)
            else:
                eff = Finally(node.arg, node.interval)
            witness = isinstance(node, Finally) and pol > 0
            later = _armed_by(arm, _now_atoms(node.arg)) if witness else arm
            stack.append((node.arg, pol, bound, inner, (*temporal, eff), later))
        elif isinstance(node, Until):
            if pol > 0:
                lefts = {
                    n.region
                    for n in _atoms(node.left, -1)  # regions the left side keeps out of
                }
                # the avoidance lifts when the right side starts to hold: its atoms that
                # hold "now", not those under an F (task 8: Bedroom, not the later Kitchen)
                now = _now_atoms(node.right) or _atoms(node.right, 1)
                rights = {n.region for n in now}
                for r in lefts:
                    unlock.setdefault(r, set()).update(rights)
            later = _armed_by(arm, _now_atoms(node.right)) if pol > 0 else arm
            stack.append((node.right, pol, bound, None, (*temporal, Finally(node.right)), later))
            stack.append((node.left, pol, bound, None, temporal, arm))
        else:
            for c in node.children():
                stack.append((c, pol, bound, None, temporal, arm))
    regions = {t.region for t in raw.values()}
    for key, t in raw.items():
        if t.region in after and regions - {t.region} <= after[t.region] and not t.repeats:
            raw[key] = replace(t, last=True)
    targets = sorted(raw.values(), key=lambda t: (t.region, -1 if t.agent is None else t.agent))
    reading = TaskReading(
        targets=targets,
        avoid=avoid,
        unlock=unlock,
        rearm=rearm,
        from_start=from_start,
        followups=followups,
    )
    reading.conjuncts = conjuncts(formula, split_each_agent=True)
    return reading


def _recurrence(temporal: tuple) -> tuple[float, float, int, float] | None:
    """For an atom under ``G[a,b] F[c,d]`` (b, d finite, c < d): the span of windows it
    must hit, ``[a + c, b + c]``, each ``d - c`` long, as (span start, window length,
    visits spaced 0.9 windows apart that cover it, span end)."""
    if len(temporal) < 2:
        return None
    g, f = temporal[-2], temporal[-1]
    if not (isinstance(g, Globally) and isinstance(f, Finally)):
        return None
    a, b = g.interval.start, g.interval.end
    c, d = f.interval.start, f.interval.end
    if math.isinf(b) or math.isinf(d) or d <= c:
        return None
    width = d - c
    repeats = max(1, math.ceil((b - a) / (0.9 * width)) + 1)
    return a + c, width, repeats, b + c


def _agent_symmetric(node: Or) -> Formula | None:
    """The common shape of a disjunction whose disjuncts differ only in agent indices
    (each naming robots), read with bare atoms; None for any other disjunction."""
    parts = [p for p, _count in chain_operands(node)]
    if not all(p.agents() for p in parts):
        return None
    shapes = {without_agents(p) for p in parts}
    if len(shapes) != 1:
        return None
    common = shapes.pop()
    # what must hold when the disjunct starts to hold is done by some robot; what comes
    # later (under a further F: "then bring it to the kitchen") by that same robot, which
    # the reading can only say as "by every robot" (each robot's later visit a target)
    now = set(_now_atoms(common.arg if isinstance(common, Finally) else common))
    return _each_later(common, now)


def _each_later(formula: Formula, now: set) -> Formula:
    """``formula`` with its atoms outside ``now`` put under ``each_agent``."""
    return transform(
        formula,
        lambda n: EachAgent(n) if isinstance(n, Enter) and n not in now else None,
    )


def _armed_by(arm: frozenset | None, atoms: list) -> frozenset:
    return frozenset(arm or ()) | {a.region for a in atoms}


def _note_final_visits(formula: Formula, after: dict[str, set[str]]) -> None:
    """For ``F (enter(x) & G !y & ...)``: once in x, y is kept out for good."""
    parts = conjuncts(formula, split_each_agent=True)
    here = [n.region for n in parts if isinstance(n, Enter)]
    kept_out = {
        a.region
        for n in parts
        if isinstance(n, Globally) and math.isinf(n.interval.end)
        for a in _atoms(n.arg, -1)
    }
    for x in here:
        after.setdefault(x, set()).update(kept_out)


def _now_atoms(formula: Formula) -> list[Enter]:
    """Positive atoms that must hold at the instant ``formula`` starts to hold."""
    out: list[Enter] = []
    stack = [formula]
    while stack:
        node = stack.pop()
        if isinstance(node, Enter):
            out.append(node)
        elif isinstance(node, And | Or):
            stack += [node.right, node.left]
        elif isinstance(node, EachAgent) or (
            isinstance(node, Globally) and node.interval.start == 0
        ):
            stack.append(node.arg)
    return out


def _atoms(formula: Formula, want: int) -> list[Enter | NotEnter]:
    """Atoms that, read as region membership, have polarity ``want`` (+1 visit, -1 avoid)."""
    out: list[Enter | NotEnter] = []
    stack: list[tuple[Formula, int]] = [(formula, 1)]
    while stack:
        node, pol = stack.pop()
        if isinstance(node, (Enter, NotEnter)):
            p = pol if isinstance(node, Enter) else -pol
            if p == want:
                out.append(node)
        elif isinstance(node, Not):
            stack.append((node.arg, -pol))
        elif isinstance(node, Implies):
            stack.append((node.left, -pol))
            stack.append((node.right, pol))
        elif isinstance(node, Equiv):
            for side in (node.left, node.right):
                stack.append((side, pol))
                stack.append((side, -pol))
        else:
            for c in node.children():
                stack.append((c, pol))
    return out


def formula_span(formula: Formula) -> float:
    """How long a trajectory must be for every bounded window of the formula to fit.

    ``F[a,b] phi`` needs ``b + span(phi)``; windows running to the end (``F``, ``G``
    without a bound) need nothing of their own. A plan shorter than this would make
    a window such as ``G[2,4]`` empty, and so vacuously true: the planner holds the
    robots still until this time instead (capped at the horizon).
    """
    memo: dict[int, float] = {}
    for node in postorder(formula):  # children first, shared subtrees once
        kids = node.children()
        inner = max((memo[id(c)] for c in kids), default=0.0)
        interval = getattr(node, "interval", None)
        own = 0.0 if interval is None or math.isinf(interval.end) else interval.end
        memo[id(node)] = own + inner
    return memo[id(formula)]
