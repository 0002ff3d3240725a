"""The AutoTAMP scenarios as Gymnasium and PettingZoo environments.

>>> import gymnasium as gym, autotamp_envs
>>> env = gym.make("autotamp/Wall-v0")                    # any scenario: Gymnasium
>>> par = autotamp_envs.parallel_env("Wall", instance=1)  # any scenario: PettingZoo

Importing this package registers the built-in scenarios (:mod:`autotamp_envs.scenarios`):
each gets ``autotamp/<Name>-v0`` with Gymnasium (several robots centrally
controlled: joint action, team reward) and with PettingZoo's registry
(parallel and AEC forms). A scenario of your own becomes an
environment, a dataset group and an eval scenario the same way:
``autotamp_envs.register_scenario(MyScenario)`` (docs/architecture.md).
Gymnasium 1.x has no plugin entry points, so the import is what registers;
``gym.make("autotamp_envs:autotamp/HouseWorld1-v0")`` imports it for you.
"""

from __future__ import annotations

from typing import Any

import autotamp_envs.scenarios  # noqa: F401 (registers the built-in scenarios, then procgen's)
from autotamp_envs.env import AutoTAMPEnv, AutoTAMPParallelEnv, CheckedEnv
from autotamp_envs.registry import (
    env_id,
    get_scenario,
    load_plugins,
    register_scenario,
    scenario_class,
    scenario_names,
    single_agent_names,
    unregister_scenario,
)
from autotamp_envs.scenario import Instance, Obstacle, Region, Scenario, Task


def parallel_env(name: str, **kwargs: Any) -> AutoTAMPParallelEnv:
    """A PettingZoo ``ParallelEnv`` of any registered scenario.

    Keywords: ``instance`` (index or name, ``None`` = drawn per reset),
    ``control`` (``"waypoints"`` or ``"velocity"``), ``max_attempts``,
    ``feedback`` (``"physical"`` or ``"full"``), ``render_mode``, ``strict``,
    ``max_waypoints``, ``dt``, ``step_dt``, ``layout`` (``"fixed"``, or ``"per_reset"``
    for a procedural level: a fresh layout drawn from each reset's seed).
    """
    return AutoTAMPParallelEnv(get_scenario(name), **kwargs)


def aec_env(name: str, **kwargs: Any) -> Any:
    """The turn-based (AEC) form of :func:`parallel_env`."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(name, **kwargs))


def _make_vector(name: str, num_envs: int, **kwargs: Any) -> Any:
    """The ids' vector entry point (:func:`autotamp_envs.vector.make_vector`)."""
    from autotamp_envs.vector import make_vector

    return make_vector(name, num_envs, **kwargs)


def _make_gym(name: str, **kwargs: Any) -> CheckedEnv:
    """The Gymnasium id's entry point, with the passive checker applied here (see CheckedEnv)."""
    return CheckedEnv(AutoTAMPEnv(get_scenario(name), **kwargs))


__all__ = [
    "AutoTAMPEnv",
    "AutoTAMPParallelEnv",
    "CheckedEnv",
    "Instance",
    "Obstacle",
    "Region",
    "Scenario",
    "Task",
    "aec_env",
    "env_id",
    "get_scenario",
    "load_plugins",
    "parallel_env",
    "register_scenario",
    "scenario_class",
    "scenario_names",
    "single_agent_names",
    "unregister_scenario",
]
