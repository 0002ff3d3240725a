"""Each level of a family as a registered scenario: ids, dataset, per-reset layouts.

:func:`register_family` makes one :class:`ProcgenScenario` subclass per level
(``Maze-L3``: ``gym.make("autotamp/Maze-L3-v0")``, ``parallel_env("Maze-L3")``,
``dataset.load("Maze-L3")``, ``autotamp eval --scenario Maze-L3``). Building
the scenario generates nothing; its instances (one layout per dataset case)
are generated when first read, so importing the package stays fast.
"""

from __future__ import annotations

import copy
import hashlib
import json
import sys
from collections.abc import Iterator, Sequence
from typing import Any, ClassVar

import numpy as np

from autotamp_envs.procgen.family import Family, GeneratedCase, generate
from autotamp_envs.registry import register_scenario
from autotamp_envs.scenario import Instance, LayoutBounds, Scenario, Task

#: The one seed every level's dataset comes from (each case gets its own stream of it).
SEED = 20261218
#: Cases per level in the dataset.
CASES_PER_LEVEL = 50
#: Part of the seed of layouts drawn per reset (never a dataset case's stream).
FRESH = 7


class _Layouts(Sequence):
    """The instances of a level: case ``i``'s layout, generated on first use and kept."""

    def __init__(self, scenario: ProcgenScenario, count: int) -> None:
        self._scenario = scenario
        self._count = count

    def __len__(self) -> int:
        return self._count

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self._count))]
        i = int(index)
        if i < 0:
            i += self._count
        if not 0 <= i < self._count:
            raise IndexError(index)
        return self._scenario.layout(i)

    def __iter__(self) -> Iterator[Instance]:
        return (self[i] for i in range(self._count))


class _EpisodeLayouts(_Layouts):
    """A level's layouts plus one slot at the end that each per-reset draw replaces."""

    def __init__(self, base: _Layouts, scenario: ProcgenScenario) -> None:
        super().__init__(scenario, len(base) + 1)
        self._base = base
        self.slot: Instance | None = None

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return super().__getitem__(index)
        i = int(index) + (self._count if int(index) < 0 else 0)
        if i == self._count - 1:
            if self.slot is None:
                return self._base[0]  # before the first fresh draw: a stand-in
            return self.slot
        return self._base[i]


class ProcgenScenario(Scenario):
    """One level of a family. Subclasses (made by :func:`register_family`) set the class
    attributes; everything else comes from the family."""

    family: ClassVar[Family]
    level: ClassVar[int]
    knobs: ClassVar[Any]
    cases: ClassVar[int] = CASES_PER_LEVEL
    hard_time_limit = True
    start_jitter = 0.0
    tier = "procgen"

    def __init__(self) -> None:
        self._generated: dict[int, GeneratedCase] = {}
        self._fresh: GeneratedCase | None = None
        super().__init__()

    # --- what Scenario needs -----------------------------------------------------------

    def data(self) -> tuple[dict[str, Any], dict[str, Any]]:
        horizon = self.family.horizon(self.knobs)
        facts = {"workspace": list(self.family.workspace(self.knobs)), "tmax": horizon}
        return facts, {"radius": self.family.radius, "horizon": horizon}

    def build_instances(self, facts: dict[str, Any], choices: dict[str, Any]) -> Any:
        return _Layouts(self, self.cases)

    def layout_bounds(self) -> LayoutBounds:
        return LayoutBounds(
            regions=self.family.max_regions(self.knobs),
            obstacles=self.family.max_obstacles(self.knobs),
            vmax=self.family.vmax,
            longest=self.family.horizon(self.knobs),
        )

    def task_formula(self, instance: Instance, task: int) -> str:
        return self.case_of(instance).formula

    def instructions(self) -> list[tuple[int, str, list[str]]]:
        """One task whose "paraphrases" are the cases' generated instructions (no files)."""
        texts = [self.case(i).instruction for i in range(self.cases)]
        return [(1, texts[0], texts)]

    # --- the cases --------------------------------------------------------------------------

    def case_seed(self, index: int) -> list[int]:
        return [SEED, self.family.code, self.level, index]

    def case(self, index: int) -> GeneratedCase:
        """Dataset case ``index`` (from 0) as generated (kept after the first call)."""
        got = self._generated.get(index)
        if got is None:
            got = self._generated[index] = generate(self.family, self.knobs, self.case_seed(index))
        return got

    def instance_name(self, index: int) -> str:
        return f"{self.name.lower()}-{index + 1:03d}"

    def layout(self, index: int) -> Instance:
        return self.case(index).instance(self.instance_name(index), self._source())

    def case_of(self, instance: Instance) -> GeneratedCase:
        """The generated case behind an instance (a dataset layout or the fresh one)."""
        if self._fresh is not None and instance.name == self._fresh_name():
            return self._fresh
        prefix = self.name.lower() + "-"
        if not instance.name.startswith(prefix):
            raise KeyError(f"{instance.name} is not a layout of {self.name}")
        return self.case(int(instance.name[len(prefix) :]) - 1)

    def _source(self) -> str:
        return f"generated: family {self.family.name}, level {self.level} (autotamp_envs.procgen)"

    def _task(self, case: GeneratedCase, instance: int, index: int | None) -> Task:
        return Task(
            instruction=case.instruction,
            formula=case.formula,
            starts=case.starts,
            instance=instance,
            goals=case.goals,
            time_limit=case.time_limit,
            case=index,
            extra={"witness_waypoints": case.witness_waypoints},
        )

    def default_task(self, instance: int, rng: np.random.Generator) -> Task:
        """A reset without a case on fixed layouts: that layout's dataset task."""
        return self._task(self.case(instance), instance, None)

    def generated_cases(self) -> dict[str, Any]:
        """Tasks and cases in the dataset's stored form, built by the generator."""
        cases = []
        formulas = {}
        for i in range(self.cases):
            c = self.case(i)
            formulas[self.instance_name(i)] = c.formula
            row: dict[str, Any] = {
                "key": f"i{i + 1}/t01/p01/s1",
                "instance": i,
                "task": 1,
                "paraphrase": 1,
                "draw": 1,
                "starts": [list(s) for s in c.starts],
                "instruction": c.instruction,
                "limits": {
                    self.name: {
                        "time_limit": c.time_limit,
                        "reference_duration": round(c.witness_duration, 4),
                        "reference": "the generator's witness plan",
                        "source_limit": None,
                    }
                },
            }
            if c.goals is not None:
                row["goals"] = [list(g) for g in c.goals]
            cases.append(row)
        task = {
            "task": 1,
            "base_instruction": "",
            "paraphrases": [],
            "reference_stl": formulas,
        }
        return {"scenario": self.name, "tasks": [task], "cases": cases}

    # --- per-reset layouts ------------------------------------------------------------------

    def _fresh_name(self) -> str:
        return f"{self.name.lower()}-fresh"

    def episode_copy(self) -> ProcgenScenario:
        twin = copy.copy(self)
        twin._fresh = None
        twin.instances = _EpisodeLayouts(self.instances, twin)
        return twin

    def fresh_task(self, rng: np.random.Generator) -> Task:
        """A new layout from ``rng`` in the copy's last slot, and its task."""
        layouts = self.instances
        if not isinstance(layouts, _EpisodeLayouts):
            raise ValueError("fresh_task needs the scenario's episode_copy()")
        draw = [int(v) for v in rng.integers(0, 2**32, size=2)]
        case = generate(self.family, self.knobs, [SEED, self.family.code, self.level, FRESH, *draw])
        self._fresh = case
        layouts.slot = case.instance(self._fresh_name(), self._source())
        return self._task(case, len(layouts) - 1, None)


def digests() -> dict[str, str]:
    """The digest of every registered procedural level (what the tests compare with)."""
    from autotamp_envs.registry import scenario_class, scenario_names

    return {
        n: digest(n) for n in scenario_names() if issubclass(scenario_class(n), ProcgenScenario)
    }


def register_family(family: Family) -> list[type[ProcgenScenario]]:
    """Register every level of ``family`` as a scenario ``<name>-L<k>``; the classes."""
    module = sys.modules[__name__]
    out = []
    for level, knobs in sorted(family.levels.items()):
        name = f"{family.name}-L{level}"
        cls_name = f"{family.name}L{level}"
        cls = type(
            cls_name,
            (ProcgenScenario,),
            {
                "name": name,
                "family": family,
                "level": level,
                "knobs": knobs,
                "n_agents": family.agents(knobs),
                "waypoint_budget": family.waypoint_budget(knobs),
                "constraint": f"{family.constraint}, level {level}",
                "summary": f"{family.generalises}; level {level}: {family.summary(knobs)}",
                "__module__": __name__,
                "__qualname__": cls_name,
            },
        )
        setattr(module, cls_name, cls)  # picklable by reference, as a module's class
        register_scenario(cls)
        out.append(cls)
    return out


def digest(scenario: str) -> str:
    """SHA-256 of a level's dataset: its stored form plus every layout and witness."""
    from autotamp_envs.registry import get_scenario

    sc = get_scenario(scenario)
    data = sc.generated_cases()
    data["layouts"] = [
        {
            "regions": [[r.name, r.color, r.function, list(r.box)] for r in c.regions],
            "obstacles": [[o.name, list(o.box)] for o in c.obstacles],
            "witness": [np.round(w, 6).tolist() for w in c.witness],
        }
        for c in (sc.case(i) for i in range(sc.cases))
    ]
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
