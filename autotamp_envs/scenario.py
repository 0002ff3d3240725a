"""What a scenario is: workspace, regions, obstacles, robots, limits, instances and tasks.

A scenario is data (``data/scenarios.json``: the facts from the paper's code,
``data/suite.json``: this project's choices and the instances designed here)
plus a small subclass of :class:`Scenario` that owns every fact about it: its
instances, its task formulas, its instruction files, its start draws and its
time-limit rule. All the machinery (simulation, checker, text, rendering, the
dataset build) works on these objects only; :func:`autotamp_envs.register_scenario`
makes a subclass an environment, a dataset group and an eval scenario.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache, cached_property
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from autotamp_envs.routes import Box, Point, as_box, distance_to_box, timed_polyline

#: The hard time limit, where the paper derives it, is the duration of the
#: correct trajectory when moving at this fraction of vmax (paper, section IV).
LIMIT_SPEED_FRACTION = 0.8


@cache
def load_data(name: str) -> dict[str, Any]:
    """One JSON file of ``autotamp_envs/data`` (cached; treat the result as read-only)."""
    text = resources.files("autotamp_envs").joinpath("data", name).read_text(encoding="utf-8")
    return json.loads(text)


#: The colours a region may have, as drawn (RGB). The text observation names the
#: colour; the pictures paint it. Anything else is an error, not a silent grey.
REGION_COLORS: dict[str, tuple[int, int, int]] = {
    "cyan": (0, 190, 215),
    "red": (215, 45, 45),
    "green": (45, 165, 65),
    "pink": (240, 130, 190),
    "blue": (55, 105, 230),
    "yellow": (235, 200, 30),
    "purple": (140, 65, 180),
    "orange": (245, 140, 25),
    "gray": (128, 128, 128),
    "black": (0, 0, 0),
    "white": (250, 250, 250),  # an opening (a gap in a wall): drawn as the floor
}


@dataclass(frozen=True)
class Region:
    """A named box the task talks about (rooms, keys, doors, goals): never an obstacle.

    ``color`` is one of :data:`REGION_COLORS`.
    """

    name: str
    color: str
    function: str
    box: Box

    def __post_init__(self) -> None:
        if self.color not in REGION_COLORS:
            raise ValueError(
                f"region {self.name!r}: unknown colour {self.color!r}; the colours are "
                f"{', '.join(REGION_COLORS)}"
            )


@dataclass(frozen=True)
class Obstacle:
    """A static box robots collide with; ``kind`` is ``"wall"`` or ``"inadmissible"``."""

    name: str
    box: Box
    kind: str = "wall"


@dataclass(frozen=True)
class Instance:
    """One variant of a scenario's geometry, with where each piece comes from.

    ``route`` is the reference solution of the default task: per agent, the via
    points after its start, followed at one common speed after waiting
    ``delays[i]`` metres' worth of that speed (a delay scales with the speed,
    so the plan stays collision free at any speed). ``None`` where the
    scenario computes its reference instead (HouseWorld).
    """

    name: str
    regions: tuple[Region, ...]
    obstacles: tuple[Obstacle, ...]
    starts: tuple[Point, ...]
    vmax: float
    source: str
    new: bool = False
    time_limit: float | None = None
    goal_regions: tuple[str, ...] | None = None
    route: tuple[tuple[Point, ...], ...] | None = None
    delays: tuple[float, ...] | None = None

    def region(self, name: str) -> Region:
        for r in self.regions:
            if r.name == name:
                return r
        raise KeyError(f"no region {name!r} in instance {self.name}")

    def region_boxes(self) -> dict[str, list[float]]:
        """Region name -> ``[x_min, x_max, y_min, y_max]``, as the STL tools take them."""
        return {r.name: list(r.box) for r in self.regions}


@dataclass(frozen=True)
class Task:
    """What one episode asks: instruction, reference STL (infix text), starts, goals, limit.

    ``goals`` are end points the robots must finish at (HouseWorld), ``None``
    per agent without one; ``goal_regions`` name each agent's goal region
    (Wall). ``time_limit`` is the hard limit in seconds, ``None`` for none.
    ``case`` is the dataset index it came from, ``None`` for the default task.
    """

    instruction: str
    formula: str
    starts: tuple[Point, ...]
    instance: int = 0
    goals: tuple[Point | None, ...] | None = None
    goal_regions: tuple[str | None, ...] | None = None
    time_limit: float | None = None
    case: int | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class LayoutBounds:
    """The most any layout an env of the scenario may show: what sizes the spaces.

    ``regions`` and ``obstacles`` are the padded lengths of the observation's
    box arrays, ``vmax`` the fastest robot speed, ``longest`` the longest time
    an episode may last (seconds).
    """

    regions: int
    obstacles: int
    vmax: float
    longest: float


def _round2(p: Point) -> Point:
    return (round(float(p[0]), 2) + 0.0, round(float(p[1]), 2) + 0.0)


def max_velocity_steps(scenario: Scenario, step_dt: float) -> int:
    """Steps of the longest velocity episode: the longest time allowed over ``step_dt``."""
    return math.ceil(scenario.layout_bounds().longest / step_dt - 1e-9)


class Scenario:
    """Base class: subclasses set the class attributes and fill the hooks.

    Hooks: :meth:`build_instances` (data -> instances) and :meth:`task_formula`
    (the reference STL of each task); optionally :meth:`data`,
    :meth:`instructions`, :meth:`sample_starts`, :meth:`sample_goals`,
    :meth:`draw_case` and :meth:`reference_plan` / :meth:`case_reference_plan`.
    The default task of an episode reset without a dataset case is task 1.
    """

    #: Registry name (``HouseWorld1`` ...), also the id ``autotamp/<name>-v0``.
    name: ClassVar[str]
    #: Key of the scenario in ``scenarios.json`` and ``suite.json`` (default: ``name``).
    data_key: ClassVar[str | None] = None
    n_agents: ClassVar[int]
    #: Whether plans must end by a hard time limit (HouseWorld2, multi-agent).
    hard_time_limit: ClassVar[bool] = True
    #: Half-width of the uniform jitter added to nominal starts (the source's +-0.1).
    start_jitter: ClassVar[float] = 0.1
    #: One line for the docs and the text observation.
    summary: ClassVar[str] = ""
    #: What the tables print under the scenario's column ("Hard Time Constraint").
    constraint: ClassVar[str] = ""
    #: Dataset group: scenarios of one group share their cases (HouseWorld1 and 2).
    dataset_group: ClassVar[str | None] = None
    #: Instruction files: a folder of ``data/instructions`` (built-in scenarios), or a
    #: path of your own (relative: to the folder of the module defining the class).
    instruction_dir: ClassVar[str | os.PathLike[str] | None] = None
    #: Start (and goal) draws per paraphrase in the dataset.
    draws: ClassVar[int] = 5
    #: Part of every case's random seed, so that groups never share draws
    #: (default: derived from the group's name).
    seed_code: ClassVar[int | None] = None
    #: Where the built cases are stored (default: the package's ``dataset.json``); a
    #: relative path is read from the folder of the module defining the class.
    dataset_file: ClassVar[str | os.PathLike[str] | None] = None

    #: Most waypoints a plan may have here, whatever the env allows (``None``: no budget
    #: of its own); the env's ``max_waypoints`` is capped at it (procedural levels).
    waypoint_budget: ClassVar[int | None] = None
    #: ``"fixed"`` (instances of its own: the paper's tables) or ``"procgen"`` (a level
    #: of a procedural family: difficulty curves); see ``registry.scenario_names``.
    tier: ClassVar[str] = "fixed"

    def __init__(self) -> None:
        facts, choices = self.data()
        self.facts = facts
        self.choices = choices
        self.workspace: Box = as_box(facts["workspace"])
        self.radius: float = float(choices["radius"])
        #: Longest plan accepted where there is no hard limit (the source's tmax).
        self.horizon: float = float(choices.get("horizon", facts.get("tmax", 50.0)))
        #: How close (m) a robot must end to its goal point, where the task has one.
        self.goal_tolerance: float = float(choices.get("goal_tolerance", 0.1))
        built = self.build_instances(facts, choices)
        # A list becomes a tuple; a Sequence of its own (a procedural family's lazy
        # layouts) is kept as it is, so that building the scenario generates nothing.
        if isinstance(built, list) or not isinstance(built, Sequence):
            built = tuple(built)
        self.instances: Sequence[Instance] = built
        if not len(self.instances):
            raise ValueError(f"{self.name}: no instances")

    @classmethod
    def group(cls) -> str:
        """The dataset group the scenario's cases are stored under."""
        return cls.dataset_group or cls.name

    @classmethod
    def built_in(cls) -> bool:
        """Whether the class is one of the package's own (its files are package data)."""
        return cls.__module__.split(".")[0] == "autotamp_envs"

    @classmethod
    def own_path(cls, path: str | os.PathLike[str]) -> Path:
        """A file of the scenario's: absolute as given, relative against the folder of the
        module that defines the class (never the working folder, which changes)."""
        path = Path(path).expanduser()
        if path.is_absolute():
            return path
        module = sys.modules.get(cls.__module__)
        where = getattr(module, "__file__", None)
        return (Path(where).resolve().parent if where else Path.cwd()) / path

    @classmethod
    def cases_path(cls) -> Path | None:
        """Where the group's built cases are read from: :attr:`dataset_file`, resolved."""
        return None if cls.dataset_file is None else cls.own_path(cls.dataset_file)

    @classmethod
    def case_seed_code(cls) -> int:
        """The group's part of every case seed (stable across machines and versions)."""
        if cls.seed_code is not None:
            return int(cls.seed_code)
        return zlib.crc32(cls.group().encode("utf-8"))

    # --- hooks -------------------------------------------------------------

    def data(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """``(facts, choices)``: the scenario's entries of ``scenarios.json`` and ``suite.json``.

        ``facts`` needs ``workspace``; ``choices`` needs ``radius``. A scenario
        defined outside the package returns its own dictionaries.
        """
        key = self.data_key or self.name
        return load_data("scenarios.json")[key], load_data("suite.json")[key]

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> list[Instance]:
        raise NotImplementedError

    def task_formula(self, instance: Instance, task: int) -> str:
        """The reference STL (infix) of task ``task`` (from 1) on ``instance``."""
        raise NotImplementedError

    def instructions(self) -> list[tuple[int, str, list[str]]]:
        """``(task, base instruction, paraphrases)`` per task, from the instruction files.

        Default: each ``taskNN.txt`` of :attr:`instruction_dir` is task NN; its
        first paragraph is the base instruction, the others its paraphrases.
        """
        return [(k, p[0], p[1:]) for k, p in self.instruction_files()]

    def sample_starts(self, instance: Instance, rng: np.random.Generator) -> tuple[Point, ...]:
        """Nominal starts plus uniform jitter, rounded to 0.01 so the text shows them exactly."""
        for _ in range(100):
            starts = tuple(
                _round2(
                    (
                        x + rng.uniform(-self.start_jitter, self.start_jitter),
                        y + rng.uniform(-self.start_jitter, self.start_jitter),
                    )
                )
                for x, y in instance.starts
            )
            if self.starts_clear(instance, starts):
                return starts
        raise RuntimeError(f"{self.name}: could not draw clear starts")  # pragma: no cover

    def sample_goals(
        self, instance: Instance, rng: np.random.Generator
    ) -> tuple[Point | None, ...] | None:
        """End points the robots must finish at; none by default."""
        return None

    def draw_case(
        self, instance: int, task: int, paraphrase: int, draw: int, rng: np.random.Generator
    ) -> tuple[tuple[Point, ...], tuple[Point | None, ...] | None]:
        """Starts and end points of one dataset case, from the case's own random stream."""
        inst = self.instances[instance]
        return self.sample_starts(inst, rng), self.sample_goals(inst, rng)

    def reference_plan(
        self,
        instance: Instance,
        starts: tuple[Point, ...],
        goals: tuple[Point | None, ...] | None,
        speed: float,
    ) -> list[np.ndarray]:
        """A correct plan of task 1 at ``speed``: the instance's route data."""
        if instance.route is None:
            raise NotImplementedError(f"{self.name}/{instance.name} has no reference route")
        delays = instance.delays or (0.0,) * self.n_agents
        return [
            timed_polyline([start, *via], speed, delay / speed)
            for start, via, delay in zip(starts, instance.route, delays, strict=True)
        ]

    def case_reference_plan(
        self,
        instance: int,
        task: int,
        draw: int,
        starts: tuple[Point, ...],
        goals: tuple[Point | None, ...] | None,
        speed: float,
    ) -> tuple[list[np.ndarray], str] | None:
        """A hand-made correct plan of a case at ``speed`` and what it is, where there is one.

        The dataset build verifies it and keeps the shortest of it and the
        planner's plan as the case's reference (its time limit comes from it).
        """
        inst = self.instances[instance]
        if inst.route is None:
            return None
        return self.reference_plan(inst, starts, goals, speed), "the instance's reference route"

    # --- shared -------------------------------------------------------------

    def instruction_folder(self) -> Any:
        """The folder of the instruction files (a path or a package resource)."""
        folder = self.instruction_dir
        if folder is None:
            raise ValueError(f"{self.name} has no instruction files (set instruction_dir)")
        if self.built_in() and isinstance(folder, str) and not os.path.isabs(folder):
            return resources.files("autotamp_envs").joinpath("data", "instructions", folder)
        return self.own_path(folder)

    def paragraphs(self, filename: str) -> list[str]:
        """Blank-line separated paragraphs of one instruction file, each joined into one line."""
        text = self.instruction_folder().joinpath(filename).read_text(encoding="utf-8")
        out = []
        for block in text.replace("\r\n", "\n").split("\n\n"):
            line = " ".join(block.split())
            if line:
                out.append(line)
        return out

    def instruction_files(self) -> list[tuple[int, list[str]]]:
        """``(task, paragraphs)`` of every ``taskNN.txt`` of the instruction folder, in order."""
        names = sorted(
            p.name for p in self.instruction_folder().iterdir() if _TASK_FILE.fullmatch(p.name)
        )
        return [(int(n[4:6]), self.paragraphs(n)) for n in names]

    @cached_property
    def _task_one(self) -> tuple[int, str, list[str]]:
        for item in self.instructions():
            if item[0] == 1:
                return item
        raise ValueError(f"{self.name} has no task 1 in its instructions")

    def default_spec(self, instance: Instance) -> tuple[str, str]:
        """``(instruction, formula)`` of the default task: task 1's base instruction and STL."""
        return self._task_one[1], self.task_formula(instance, 1)

    def starts_clear(self, instance: Instance, starts: tuple[Point, ...]) -> bool:
        """No start touches an obstacle or another robot, all inside the workspace."""
        r = self.radius
        x0, x1, y0, y1 = self.workspace
        for i, p in enumerate(starts):
            if not (x0 + r <= p[0] <= x1 - r and y0 + r <= p[1] <= y1 - r):
                return False
            if any(distance_to_box(o.box, p) <= r * 1.05 for o in instance.obstacles):
                return False
            for q in starts[:i]:
                if math.hypot(p[0] - q[0], p[1] - q[1]) <= 2.1 * r:
                    return False
        return True

    def instance_index(self, instance: int | str) -> int:
        """Index of an instance given by index or by name."""
        if isinstance(instance, str):
            names = [inst.name for inst in self.instances]
            if instance not in names:
                raise ValueError(f"{self.name} has no instance {instance!r}; instances: {names}")
            return names.index(instance)
        idx = int(instance)
        if not 0 <= idx < len(self.instances):
            raise ValueError(
                f"{self.name} has instances 0..{len(self.instances) - 1}, got {instance!r}"
            )
        return idx

    def time_limit(self, instance: Instance, reference_duration: float | None) -> float | None:
        """The hard limit rule (paper, IV): the reference plan's duration at 0.8 vmax, rounded
        up to 0.01 s, or the source's limit where that is larger; ``None`` without a hard limit.
        """
        if not self.hard_time_limit:
            return None
        source = instance.time_limit
        if reference_duration is None:
            if source is None:
                raise ValueError(f"{self.name}/{instance.name}: no reference plan and no limit")
            return float(source)
        derived = math.ceil(reference_duration * 100 - 1e-9) / 100
        return derived if source is None else max(derived, float(source))

    def time_limit_for(
        self,
        instance: Instance,
        starts: tuple[Point, ...],
        goals: tuple[Point | None, ...] | None,
    ) -> float | None:
        """The hard limit of task 1 from these starts (:meth:`time_limit` of its reference plan)."""
        if not self.hard_time_limit:
            return None
        speed = LIMIT_SPEED_FRACTION * instance.vmax
        try:
            plans = self.reference_plan(instance, starts, goals, speed)
        except NotImplementedError:
            return self.time_limit(instance, None)
        return self.time_limit(instance, max(float(p[-1, 2]) for p in plans))

    def default_task(self, instance: int, rng: np.random.Generator) -> Task:
        """The task of an episode reset without a dataset case: a start drawn from ``rng``."""
        inst = self.instances[instance]
        starts = self.sample_starts(inst, rng)
        goals = self.sample_goals(inst, rng)
        instruction, formula = self.default_spec(inst)
        return Task(
            instruction=instruction,
            formula=formula,
            starts=starts,
            instance=instance,
            goals=goals,
            goal_regions=inst.goal_regions,
            time_limit=self.time_limit_for(inst, starts, goals),
        )

    def build_world(
        self, task: Task, *, dt: float = 0.01, agent_names: Sequence[str] | None = None
    ) -> Any:
        """The pymunk world of ``task`` (its instance's walls, its starts): the one place
        every user (environments, benchmarks) builds it."""
        from autotamp_envs.sim import World

        inst = self.instances[self.instance_index(task.instance)]
        return World(
            self.workspace,
            [(o.name, o.box) for o in inst.obstacles],
            self.radius,
            task.starts,
            vmax=inst.vmax,
            dt=dt,
            agent_names=agent_names,
        )

    def layout_bounds(self) -> LayoutBounds:
        """Bounds over every layout an env may show (default: over the instances).

        A procedural family overrides it with bounds from its knobs, so that
        fresh layouts drawn per episode fit the spaces made at construction.
        """
        limits = [i.time_limit for i in self.instances]
        longest = (
            max(limits)
            if self.hard_time_limit and all(t is not None for t in limits)
            else self.horizon
        )
        return LayoutBounds(
            regions=max(len(i.regions) for i in self.instances),
            obstacles=max(len(i.obstacles) for i in self.instances),
            vmax=max(i.vmax for i in self.instances),
            longest=float(longest),
        )

    def generated_cases(self) -> dict[str, Any] | None:
        """The dataset group's tasks and cases, for a scenario that builds them itself
        (a procedural family, without planning); ``None``: they are read from a file."""
        return None

    def episode_copy(self) -> Scenario:
        """A private copy an env with ``layout="per_reset"`` works on (it then calls
        :meth:`fresh_task` at each reset without a case). Only procedural families have one."""
        raise ValueError(
            f"{self.name} has fixed layouts; layout='per_reset' needs a procedural family "
            "(autotamp_envs.procgen)"
        )

    def fresh_task(self, rng: np.random.Generator) -> Task:
        """A task on a layout drawn from ``rng`` (on an :meth:`episode_copy`)."""
        raise ValueError(f"{self.name} draws no fresh layouts")

    def plan_horizon(self, task: Task) -> float:
        """Longest plan accepted: the hard limit, or the scenario's horizon without one."""
        return float(task.time_limit) if task.time_limit is not None else self.horizon

    def planning_problem(
        self,
        formula: Any,
        task: Task,
        *,
        vmax: float | None = None,
        horizon: float | None = None,
    ) -> Any:
        """A :class:`planners.PlanningProblem` for ``formula`` on this task's geometry.

        ``formula`` is what the method produced (a Formula or infix text), never
        taken from the task: the reference STL is the checker's, not the planner's.
        ``vmax`` and ``horizon`` override the instance's and the task's (the
        dataset build plans at 0.8 vmax with a long horizon).
        """
        from planners import PlanningProblem  # lazy: heavier than the envs need

        inst = self.instances[task.instance]
        goals = None  # end points go to the planner only where every robot has one
        if task.goals is not None and all(g is not None for g in task.goals):
            goals = [list(g) for g in task.goals]
        return PlanningProblem(
            formula,
            inst.region_boxes(),
            [list(s) for s in task.starts],
            obstacles=[list(o.box) for o in inst.obstacles],
            goals=goals,
            workspace=list(self.workspace),
            radius=self.radius,
            vmax=inst.vmax if vmax is None else vmax,
            horizon=self.plan_horizon(task) if horizon is None else horizon,
        )

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}: {len(self.instances)} instance(s)>"


_TASK_FILE = re.compile(r"task\d\d\.txt")


def numbered(instance: Instance, prefix: str) -> list[str]:
    """Region names ``<prefix><number>`` of an instance, by number (``key1, key2, ..., key10``)."""
    names = [r.name for r in instance.regions if re.fullmatch(re.escape(prefix) + r"\d+", r.name)]
    return sorted(names, key=lambda n: int(n[len(prefix) :]))


def any_of(names: list[str] | tuple[str, ...]) -> str:
    """``enter(a)`` for one name, ``(enter(a) | enter(b) | ...)`` for several."""
    names = list(names)
    if len(names) == 1:
        return f"enter({names[0]})"
    return "(" + " | ".join(f"enter({n})" for n in names) + ")"


def regions_from(raw: list[dict[str, Any]]) -> tuple[Region, ...]:
    """Regions from the data files' ``{"name", "color", "function", "box"}`` records."""
    return tuple(
        Region(str(r["name"]), str(r["color"]), str(r["function"]), as_box(r["box"])) for r in raw
    )


def walls_from(
    raw: list[list[float]], inadmissible: list[float] | None = None
) -> tuple[Obstacle, ...]:
    """Obstacles from boxes, named ``wall1``...; a box equal to ``inadmissible`` gets that kind."""
    out: list[Obstacle] = []
    square = None if inadmissible is None else as_box(inadmissible)
    n = 0
    for box in raw:
        b = as_box(box)
        if square is not None and b == square:
            out.append(Obstacle("inadmissible square", b, "inadmissible"))
        else:
            n += 1
            out.append(Obstacle(f"wall{n}", b))
    return tuple(out)


def points_from(raw: list[list[float]]) -> tuple[Point, ...]:
    return tuple((float(p[0]), float(p[1])) for p in raw)


def route_from(raw: list[list[list[float]]] | None) -> tuple[tuple[Point, ...], ...] | None:
    return None if raw is None else tuple(points_from(r) for r in raw)


def suite_instance(raw: dict[str, Any], facts: dict[str, Any], **fields: Any) -> Instance:
    """An instance of ``suite.json``: the bookkeeping every entry shares (its name, where it
    comes from, whether it is new here, its reference route and delays), plus ``fields``."""
    return Instance(
        name=raw["name"],
        source=raw.get("source", facts["source"]),
        new=bool(raw.get("new", False)),
        route=route_from(raw.get("route")),
        delays=tuple(raw["delays"]) if "delays" in raw else None,
        **fields,
    )
