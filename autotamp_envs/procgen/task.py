"""The task tree, and the two texts made from it: the reference STL and the English instruction.

A task is a conjunction of *parts*; each part is one construct of the
grammar below. The formula (:func:`formula`) and the instruction
(:func:`instruction`) are both written from the same tree, so they agree by
construction; :mod:`autotamp_envs.procgen.readback` reads an instruction back
into constructs and the tests compare them with the formula's.

Grammar (``S`` = a set of regions given by a :class:`Ref`)::

    part  := Seq(step, step, ...)          visit the steps in this order
           | Avoid(S)                      never enter any region of S
           | Deadline(S, t)                reach S by time t (from the start)
           | Until(S_avoid, S_first)       no region of S_avoid before S_first
           | Either(Seq, Seq)              one of two sequences
           | IfThen(S_if, S_then)          whenever in S_if, visit S_then afterwards
           | Between(S_a, S_x, S_b)        after S_a, go through S_x before S_b
    step  := Visit(S, within=None)         reach S (within w seconds of the previous step)
           | Stay(S, d, within=None)       stay inside one region of S for d seconds

A :class:`Ref` names its set by one of the region's attributes (its name, its
colour, its function, or colour and function together); the family checks
that the description picks exactly the set meant, so no instruction is
ambiguous. Several phrasings are written per construct; the phrasing index
of every construct comes from the case's random stream.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from autotamp_envs.scenario import Region
from planners.stl import format_number

# --- region references ------------------------------------------------------------------


@dataclass(frozen=True)
class Ref:
    """A set of regions described by ``by`` = ``"name"``, ``"color"``, ``"function"`` or
    ``"color function"``; ``regions`` are the names it stands for (sorted)."""

    by: str
    value: str
    regions: tuple[str, ...]


def plural(word: str) -> str:
    """English plural of a function word (the families only use regular ones)."""
    return word + "es" if word.endswith(("s", "x", "ch", "sh")) else word + "s"


def matches(region: Region, by: str, value: str) -> bool:
    """Whether a region fits the description ``(by, value)``."""
    if by == "name":
        return region.name == value
    if by == "color":
        return region.color == value
    if by == "function":
        return region.function == value
    if by == "color function":
        color, function = value.split(" ", 1)
        return region.color == color and region.function == function
    raise ValueError(f"unknown description kind {by!r}")


def resolve(regions: Sequence[Region], by: str, value: str) -> tuple[str, ...]:
    """Names of the regions a description picks (sorted)."""
    return tuple(sorted(r.name for r in regions if matches(r, by, value)))


#: The ways a region set may be described: by name, colour ("the blue rooms": for
#: families whose regions are rooms), function, or colour and function ("the red key").
KINDS = ("name", "color", "function", "color function")


def describe_set(
    regions: Sequence[Region],
    names: Sequence[str],
    rng: np.random.Generator,
    kinds: Sequence[str] = KINDS,
) -> Ref:
    """A description picking exactly ``names`` among ``regions``, chosen at random among
    those of ``kinds`` that do (a single region can always be named by its name)."""
    target = tuple(sorted(names))
    options: list[tuple[str, str]] = []
    if len(target) == 1 and "name" in kinds:
        options.append(("name", target[0]))
    first = next(r for r in regions if r.name == target[0])
    for by, value in (
        ("color", first.color),
        ("function", first.function),
        ("color function", f"{first.color} {first.function}"),
    ):
        if by in kinds and resolve(regions, by, value) == target:
            options.append((by, value))
    if not options:
        raise ValueError(f"no description picks exactly {list(target)}")
    by, value = options[int(rng.integers(len(options)))]
    return Ref(by, value, target)


# --- the tree ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Visit:
    ref: Ref
    within: float | None = None


@dataclass(frozen=True)
class Stay:
    ref: Ref
    duration: float
    within: float | None = None


Step = Visit | Stay


@dataclass(frozen=True)
class Seq:
    steps: tuple[Step, ...]


@dataclass(frozen=True)
class Avoid:
    ref: Ref


@dataclass(frozen=True)
class Deadline:
    ref: Ref
    time: float


@dataclass(frozen=True)
class Until:
    avoid: Ref
    first: Ref


@dataclass(frozen=True)
class Either:
    left: Seq
    right: Seq


@dataclass(frozen=True)
class IfThen:
    cond: Ref
    then: Ref


@dataclass(frozen=True)
class Between:
    a: Ref
    x: Ref
    b: Ref


# --- parts of several robots (robots named by their agent names: agent_0, agent_1, ...)


@dataclass(frozen=True)
class Some:
    """Some robot (any one) reaches S."""

    ref: Ref


@dataclass(frozen=True)
class Assigned:
    """Robot ``agent`` itself does the sequence."""

    agent: int
    seq: Seq


@dataclass(frozen=True)
class Respond:
    """Each robot that enters S_cond reaches S_then afterwards (within ``within`` s of
    leaving S_cond): the same robot, not some other."""

    cond: Ref
    then: Ref
    within: float | None = None


@dataclass(frozen=True)
class Recharge:
    """Each robot outside S is back in S within ``within`` s (a recurring visit)."""

    ref: Ref
    within: float


@dataclass(frozen=True)
class Joint:
    """At one moment robot ``i`` is in its set for every ``(i, S)`` of ``goals`` (for
    ``hold`` s together, where given)."""

    goals: tuple[tuple[int, Ref], ...]
    hold: float | None = None


Part = (
    Seq | Avoid | Deadline | Until | Either | IfThen | Between
    | Some | Assigned | Respond | Recharge | Joint
)  # fmt: skip


@dataclass(frozen=True)
class TaskTree:
    """A task: the conjunction of its parts, with the phrasing index of each part."""

    parts: tuple[Part, ...]
    phrasings: tuple[int, ...]


# --- formula -------------------------------------------------------------------------------


def _num(x: float) -> str:
    return format_number(float(x))


def _enter(name: str, agent: int | None) -> str:
    return f"enter({name})" if agent is None else f"enter({name}, {agent})"


def _any(ref: Ref, agent: int | None = None) -> str:
    if len(ref.regions) == 1:
        return _enter(ref.regions[0], agent)
    return "(" + " | ".join(_enter(n, agent) for n in ref.regions) + ")"


def _none(ref: Ref) -> str:
    if len(ref.regions) == 1:
        return f"!enter({ref.regions[0]})"
    return "(" + " & ".join(f"!enter({n})" for n in ref.regions) + ")"


def _eventually(within: float | None) -> str:
    return "F" if within is None else f"F[0,{_num(within)}]"


def _step_core(step: Step, agent: int | None = None) -> str:
    if isinstance(step, Stay):
        return f"G[0,{_num(step.duration)}] {_any(step.ref, agent)}"
    return _any(step.ref, agent)


def seq_formula(seq: Seq, agent: int | None = None) -> str:
    """``F (a & F (b & F c))``: each step after the previous one (within its window);
    with ``agent``, every step by that robot."""
    out = ""
    for step in reversed(seq.steps):
        core = _step_core(step, agent)
        if not out and isinstance(step, Visit):
            out = f"{_eventually(step.within)} {core}"
        else:
            body = f"{core} & {out}" if out else core
            out = f"{_eventually(step.within)} ({body})"
    return out


def part_formula(part: Part) -> str:
    """The STL (infix) of one part."""
    if isinstance(part, Seq):
        return seq_formula(part)
    if isinstance(part, Avoid):
        return " & ".join(f"G !enter({n})" for n in part.ref.regions)
    if isinstance(part, Deadline):
        return f"F[0,{_num(part.time)}] {_any(part.ref)}"
    if isinstance(part, Until):
        return f"({_none(part.avoid)} U {_any(part.first)})"
    if isinstance(part, Either):
        return f"(({seq_formula(part.left)}) | ({seq_formula(part.right)}))"
    if isinstance(part, IfThen):
        return f"G ({_any(part.cond)} -> F {_any(part.then)})"
    if isinstance(part, Between):
        return (
            f"F ({_any(part.a)} & F {_any(part.b)}) & "
            f"G ({_any(part.a)} -> ({_none(part.b)} U {_any(part.x)}))"
        )
    if isinstance(part, Some):
        return f"F {_any(part.ref)}"
    if isinstance(part, Assigned):
        return seq_formula(part.seq, part.agent)
    if isinstance(part, Respond):
        return f"each_agent(G ({_any(part.cond)} -> {_eventually(part.within)} {_any(part.then)}))"
    if isinstance(part, Recharge):
        ref = part.ref
        return f"each_agent(G ({_none(ref)} -> F[0,{_num(part.within)}] {_any(ref)}))"
    if isinstance(part, Joint):
        goals = " & ".join(_any(ref, i) for i, ref in part.goals)
        return f"F ({goals})" if part.hold is None else f"F G[0,{_num(part.hold)}] ({goals})"
    raise TypeError(f"not a task part: {part!r}")


def formula(tree: TaskTree) -> str:
    """The reference STL of the whole task: the conjunction of its parts."""
    return " & ".join(part_formula(p) for p in tree.parts)


# --- instruction ---------------------------------------------------------------------------


def one_of(ref: Ref) -> str:
    """A noun phrase for "some region of the set" (what a visit needs)."""
    if ref.by == "name":
        return ref.value
    many = len(ref.regions) > 1
    noun = {"color": "room", "function": None, "color function": None}[ref.by]
    if ref.by == "color":
        return f"one of the {ref.value} {plural(noun)}" if many else f"the {ref.value} {noun}"
    return f"one of the {plural(ref.value)}" if many else f"the {ref.value}"


def every(ref: Ref) -> str:
    """A noun phrase for "every region of the set" (what an avoidance needs)."""
    if ref.by == "name":
        return ref.value
    many = len(ref.regions) > 1
    if ref.by == "color":
        return f"any {ref.value} room" if many else f"the {ref.value} room"
    return f"any {ref.value}" if many else f"the {ref.value}"


def _secs(x: float) -> str:
    return f"{_num(x)} s"


#: Phrasings of each construct: ``{slot}`` fields are filled by :func:`_fill`.
#: The read-back parser (:mod:`autotamp_envs.procgen.readback`) reads these same templates.
PHRASES: dict[str, tuple[str, ...]] = {
    "first": ("Go to {a}", "Start by visiting {a}", "First reach {a}"),
    "then": ("then go to {a}", "after that visit {a}", "next reach {a}"),
    "stay_first": (
        "Go to {a} and stay there for {d}",
        "Start by spending {d} inside {a}",
    ),
    "stay_then": ("then stay in {a} for {d}", "after that spend {d} inside {a}"),
    "within": ("within {w} of the previous step", "no more than {w} later"),
    "avoid": ("Never enter {s}", "Keep out of {s} the whole time", "Stay away from {s}"),
    "deadline": ("Reach {a} by t = {t}", "Be in {a} no later than {t} after the start"),
    "until": (
        "Do not enter {s} before you have visited {a}",
        "Stay out of {s} until you have been to {a}",
    ),
    "either": ("Either {l}, or {r}", "Do one of two things: {l}; or {r}"),
    "ifthen": (
        "If you ever enter {c}, go to {a} afterwards",
        "Whenever you are in {c}, you must visit {a} later",
    ),
    "between": (
        "Visit {a} and later {b}, and every time after being in {a} pass through {x} "
        "before entering {b}",
        "Go to {a} and afterwards to {b}; after each stay in {a}, go through {x} before "
        "entering {b}",
    ),
    # several robots ({n}: a robot's agent name; {q}: a sequence; {g}: a list of robots
    # each in its region)
    "some": ("Some robot must reach {a}", "One of the robots has to visit {a}"),
    "assigned": ("{n} must {q}", "The job of {n}: {q}"),
    "respond": (
        "Any robot that enters {c} must go to {a} afterwards",
        "Whichever robot visits {c} has to go on to {a} later",
    ),
    "respond_within": (
        "Any robot that enters {c} must reach {a} no more than {w} after leaving it",
        "Whichever robot visits {c} has to bring it to {a} within {w} of leaving",
    ),
    "recharge": (
        "Whenever a robot is not on {a}, it must get back to {a} within {w}",
        "Each robot recharges: once off {a}, it has to return to {a} within {w}",
    ),
    "joint": (
        "At one moment {g}, all at the same time",
        "There must be a moment when {g} simultaneously",
    ),
    "joint_hold": (
        "At one moment {g}, and they all stay there together for {d}",
        "There must be a moment from which {g} for {d} without a break",
    ),
}


def robot(agent: int) -> str:
    """How the instructions name a robot: its agent name, as the env lists it."""
    return f"agent_{agent}"


def _joint_text(goals: Sequence[tuple[int, Ref]]) -> str:
    items = [f"{robot(i)} is in {one_of(ref)}" for i, ref in goals]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _seq_text(seq: Seq, k: int, *, inner: bool) -> str:
    words = []
    for i, step in enumerate(seq.steps):
        stay = isinstance(step, Stay)
        key = ("stay_first" if stay else "first") if i == 0 else ("stay_then" if stay else "then")
        options = PHRASES[key]
        text = options[k % len(options)].format(
            a=one_of(step.ref), d=_secs(step.duration) if stay else ""
        )
        if inner and i == 0:
            text = text[0].lower() + text[1:]
        if step.within is not None:
            w = PHRASES["within"]
            text += " " + w[k % len(w)].format(w=_secs(step.within))
        words.append(text)
    return ", ".join(words)


def part_text(part: Part, k: int) -> str:
    """One sentence for a part, in phrasing ``k`` (taken modulo the phrasings there are)."""

    def pick(key: str) -> str:
        options = PHRASES[key]
        return options[k % len(options)]

    if isinstance(part, Seq):
        return _seq_text(part, k, inner=False)
    if isinstance(part, Avoid):
        return pick("avoid").format(s=every(part.ref))
    if isinstance(part, Deadline):
        return pick("deadline").format(a=one_of(part.ref), t=_secs(part.time))
    if isinstance(part, Until):
        return pick("until").format(s=every(part.avoid), a=one_of(part.first))
    if isinstance(part, Either):
        return pick("either").format(
            l=_seq_text(part.left, k, inner=True), r=_seq_text(part.right, k, inner=True)
        )
    if isinstance(part, IfThen):
        return pick("ifthen").format(c=one_of(part.cond), a=one_of(part.then))
    if isinstance(part, Between):
        return pick("between").format(a=one_of(part.a), x=one_of(part.x), b=one_of(part.b))
    if isinstance(part, Some):
        return pick("some").format(a=one_of(part.ref))
    if isinstance(part, Assigned):
        return pick("assigned").format(n=robot(part.agent), q=_seq_text(part.seq, k, inner=True))
    if isinstance(part, Respond):
        key = "respond" if part.within is None else "respond_within"
        w = "" if part.within is None else _secs(part.within)
        return pick(key).format(c=one_of(part.cond), a=one_of(part.then), w=w)
    if isinstance(part, Recharge):
        return pick("recharge").format(a=one_of(part.ref), w=_secs(part.within))
    if isinstance(part, Joint):
        key = "joint" if part.hold is None else "joint_hold"
        d = "" if part.hold is None else _secs(part.hold)
        return pick(key).format(g=_joint_text(part.goals), d=d)
    raise TypeError(f"not a task part: {part!r}")


def instruction(tree: TaskTree) -> str:
    """The English instruction: one sentence per part, in the tree's phrasings."""
    return " ".join(part_text(p, k) + "." for p, k in zip(tree.parts, tree.phrasings, strict=True))


def choose_phrasings(parts: Sequence[Part], rng: np.random.Generator) -> TaskTree:
    """A tree of ``parts`` with a phrasing index per part drawn from ``rng``."""
    return TaskTree(tuple(parts), tuple(int(rng.integers(6)) for _ in parts))
