"""The autotamp application: command line, evaluation runner, report site, benchmarks.

The libraries it drives live beside it: ``planners`` (the STL language and planner),
``autotamp_envs`` (the scenarios as Gymnasium and PettingZoo environments) and ``agents``
(the planning methods and LLM clients). The conveniences below are the ones a script
needs most::

    import autotamp
    env = autotamp.make("HouseWorld1")            # gym.make("autotamp/HouseWorld1-v0")
    agent = autotamp.make_agent("oracle")

They are resolved on first use: every ``autotamp`` command imports this package
first, and importing the methods and scenarios here would add about 1 s (CasADi
among them) to ``autotamp --help`` and ``autotamp stl check``.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__ = version("autotamp")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

#: Convenience name -> the module it comes from (imported when first asked for).
_LAZY = {
    "METHODS": "agents",
    "make_agent": "agents",
    "get_scenario": "autotamp_envs",
    "parallel_env": "autotamp_envs",
    "scenario_names": "autotamp_envs",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'autotamp' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


def make(name: str, **kwargs: Any) -> Any:
    """The Gymnasium env of scenario ``name`` (``gym.make("autotamp/<name>-v0", **kwargs)``)."""
    import gymnasium  # on first use, as the names above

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
