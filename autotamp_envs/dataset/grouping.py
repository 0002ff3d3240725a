"""Which registered scenarios share a group of cases, and which of them the cases are built on.

Kept apart from the reader (:mod:`autotamp_envs.dataset`) and the builder
(:mod:`autotamp_envs.dataset.build`), which both need it, so neither imports the other.
"""

from __future__ import annotations

from autotamp_envs.registry import get_scenario, scenario_class, scenario_names
from autotamp_envs.scenario import Scenario


def groups() -> dict[str, tuple[str, ...]]:
    """Dataset group -> its registered scenarios, in registration order."""
    out: dict[str, list[str]] = {}
    for name in scenario_names():
        out.setdefault(scenario_class(name).group(), []).append(name)
    return {g: tuple(names) for g, names in out.items()}


def members(group: str) -> tuple[str, ...]:
    """The registered scenarios of one group (``ValueError`` naming the groups otherwise)."""
    found = groups().get(group)
    if not found:
        raise ValueError(f"unknown dataset group {group!r}; groups: {', '.join(groups())}")
    return found


def limited_members(group: str) -> tuple[str, ...]:
    """The group's scenarios with a hard time limit (each stores a limit per case)."""
    return tuple(n for n in members(group) if scenario_class(n).hard_time_limit)


def group_scenario(group: str) -> Scenario:
    """The scenario whose geometry and limits a group's cases are built on: its first
    member with a hard time limit, else its first member."""
    return get_scenario((limited_members(group) or members(group))[0])
