"""The autotamp application: command line, evaluation runner, report site, benchmarks.

The libraries it drives live beside it: ``planners`` (the STL language and planner),
``autotamp_envs`` (the scenarios as Gymnasium and PettingZoo environments) and ``agents``
(the planning methods and LLM clients). The conveniences below are the ones a script
needs most::

    import autotamp
    env = autotamp.make("HouseWorld1")            # gym.make("autotamp/HouseWorld1-v0")
    agent = autotamp.make_agent("oracle")
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from agents import METHODS, make_agent
from autotamp_envs import get_scenario, parallel_env, scenario_names

try:
    __version__ = version("autotamp")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"


def make(name: str, **kwargs: Any) -> Any:
    """The Gymnasium env of scenario ``name`` (``gym.make("autotamp/<name>-v0", **kwargs)``)."""
    import gymnasium

    from autotamp_envs import env_id

    return gymnasium.make(env_id(name), **kwargs)


__all__ = [
    "METHODS",
    "__version__",
    "get_scenario",
    "make",
    "make_agent",
    "parallel_env",
    "scenario_names",
]
