"""The AutoTAMP scenarios as Gymnasium and PettingZoo environments.

>>> import gymnasium as gym, autotamp_envs
>>> env = gym.make("autotamp/HouseWorld1-v0")            # Gymnasium (any of the six)
>>> par = autotamp_envs.parallel_env("Wall", instance=1)  # any of the six: PettingZoo

Importing this package registers ``autotamp/<Name>-v0`` for all six with
Gymnasium (the multi-robot ones centrally controlled: joint action, team
reward) and with PettingZoo's registry (parallel and AEC forms). Gymnasium
1.x has no plugin entry points, so the import is what registers;
``gym.make("autotamp_envs:autotamp/HouseWorld1-v0")`` imports it for you.
"""

from __future__ import annotations

from functools import cache
from importlib import import_module
from typing import Any

import gymnasium

from autotamp_envs.env import AutoTAMPEnv, AutoTAMPParallelEnv, CheckedEnv, max_velocity_steps
from autotamp_envs.scenario import Instance, Obstacle, Region, Scenario, Task

#: The one table of scenarios: name -> "module:Class" (imported lazily).
SCENARIOS: dict[str, str] = {
    "HouseWorld1": "autotamp_envs.scenarios.houseworld:HouseWorld1",
    "HouseWorld2": "autotamp_envs.scenarios.houseworld:HouseWorld2",
    "ChipsChallenge": "autotamp_envs.scenarios.chips:ChipsChallenge",
    "Overcooked": "autotamp_envs.scenarios.overcooked:Overcooked",
    "Rover": "autotamp_envs.scenarios.rover:Rover",
    "Wall": "autotamp_envs.scenarios.wall:Wall",
}
#: Scenarios with one robot.
SINGLE_AGENT: tuple[str, ...] = ("HouseWorld1", "HouseWorld2", "ChipsChallenge")
NAMESPACE = "autotamp"
VERSION = 0


def env_id(name: str) -> str:
    """``autotamp/<name>-v0``."""
    return f"{NAMESPACE}/{name}-v{VERSION}"


@cache
def get_scenario(name: str) -> Scenario:
    """The scenario object of a registered name (built once, shared: it is read-only)."""
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; scenarios: {', '.join(SCENARIOS)}")
    module, cls = SCENARIOS[name].split(":")
    return getattr(import_module(module), cls)()


def parallel_env(name: str, **kwargs: Any) -> AutoTAMPParallelEnv:
    """A PettingZoo ``ParallelEnv`` of any of the six scenarios.

    Keywords: ``instance`` (index or name, ``None`` = drawn per reset),
    ``control`` (``"waypoints"`` or ``"velocity"``), ``max_attempts``,
    ``feedback`` (``"physical"`` or ``"full"``), ``render_mode``, ``strict``,
    ``max_waypoints``, ``dt``, ``step_dt``.
    """
    return AutoTAMPParallelEnv(get_scenario(name), **kwargs)


def aec_env(name: str, **kwargs: Any) -> Any:
    """The turn-based (AEC) form of :func:`parallel_env`."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(name, **kwargs))


def _make_gym(name: str, **kwargs: Any) -> CheckedEnv:
    return CheckedEnv(AutoTAMPEnv(get_scenario(name), **kwargs))


def max_episode_steps(name: str) -> int:
    """The spec's ``max_episode_steps``: the env's own longest velocity episode at the
    default ``step_dt`` (0.1 s). Waypoint episodes end after ``max_attempts`` steps."""
    return max_velocity_steps(get_scenario(name), 0.1)


def register_envs() -> None:
    """Register every id with Gymnasium and PettingZoo (done at import; idempotent)."""
    for name in SCENARIOS:  # the multi-robot ones centrally controlled
        if env_id(name) not in gymnasium.registry:
            gymnasium.register(
                id=env_id(name),
                entry_point="autotamp_envs:_make_gym",
                kwargs={"name": name},
                max_episode_steps=max_episode_steps(name),
                disable_env_checker=True,  # the entry point applies CheckedEnv instead
            )
    try:
        import pettingzoo
        from pettingzoo.env_registry.registration import aec_registry, parallel_registry
    except ImportError:  # pragma: no cover - older pettingzoo without a registry
        return
    for name in SCENARIOS:
        if env_id(name) not in parallel_registry:
            pettingzoo.register(
                "parallel",
                env_id(name),
                entry_point="autotamp_envs:parallel_env",
                kwargs={"name": name},
            )
        if env_id(name) not in aec_registry:
            pettingzoo.register(
                "aec", env_id(name), entry_point="autotamp_envs:aec_env", kwargs={"name": name}
            )


register_envs()

__all__ = [
    "SCENARIOS",
    "SINGLE_AGENT",
    "AutoTAMPEnv",
    "AutoTAMPParallelEnv",
    "Instance",
    "Obstacle",
    "Region",
    "Scenario",
    "Task",
    "aec_env",
    "env_id",
    "get_scenario",
    "max_episode_steps",
    "parallel_env",
    "register_envs",
]
