"""The one table of scenarios: every other list (ids, dataset groups, eval) is read from it.

>>> from autotamp_envs import register_scenario, Scenario
>>> @register_scenario
... class MyRoom(Scenario): ...                      # doctest: +SKIP

Registering a class makes it a Gymnasium id (several robots centrally
controlled) and a PettingZoo id, a group of dataset cases and a scenario ``autotamp eval``
runs. The built-in scenarios register themselves when
:mod:`autotamp_envs.scenarios` is imported (the package does that at import).
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

import gymnasium

from autotamp_envs.scenario import Scenario, max_velocity_steps

try:
    import pettingzoo
    from pettingzoo.env_registry.registration import aec_registry, parallel_registry
except ImportError:  # pragma: no cover - older pettingzoo without a registry
    pettingzoo = None

NAMESPACE = "autotamp"
VERSION = 0

_CLASSES: dict[str, type[Scenario]] = {}
_OBJECTS: dict[str, Scenario] = {}
#: Called with a scenario's name when it is unregistered (the dataset drops its cases).
_ON_UNREGISTER: list[Callable[[str], None]] = []

S = TypeVar("S", bound="type[Scenario]")


def env_id(name: str) -> str:
    """``autotamp/<name>-v0``."""
    return f"{NAMESPACE}/{name}-v{VERSION}"


def register_scenario(cls: S) -> S:
    """Add a :class:`~autotamp_envs.scenario.Scenario` subclass to the table (a decorator).

    Registering the same class again is a no-op; another class under a taken
    name is a ``ValueError``, so two plugins cannot silently shadow each other.
    """
    if not (isinstance(cls, type) and issubclass(cls, Scenario)):
        raise TypeError(f"register_scenario takes a Scenario subclass, got {cls!r}")
    name = getattr(cls, "name", None)
    # A hyphen is allowed inside (a procedural level: ``Maze-L3``), as in Gymnasium ids.
    if not isinstance(name, str) or not name.replace("-", "_").isidentifier():
        raise ValueError(
            f"{cls.__name__}.name must be an identifier (hyphens allowed), got {name!r}"
        )
    if not isinstance(getattr(cls, "n_agents", None), int) or cls.n_agents < 1:
        raise ValueError(f"{cls.__name__}.n_agents must be a positive integer")
    known = _CLASSES.get(name)
    if known is not None and known is not cls:
        raise ValueError(
            f"scenario name {name!r} is taken by {known.__module__}.{known.__qualname__}"
        )
    _CLASSES[name] = cls
    try:
        _register_ids(name, cls.n_agents)  # builds the scenario once: a bad one fails here
    except Exception:
        if known is None:
            del _CLASSES[name]
            _OBJECTS.pop(name, None)
        raise
    return cls


def unregister_scenario(name: str) -> None:
    """Remove a registered scenario and its ids again (a test's or a notebook's clean-up)."""
    scenario_class(name)  # the same error as everywhere for an unknown name
    del _CLASSES[name]
    _OBJECTS.pop(name, None)
    gymnasium.registry.pop(env_id(name), None)
    if pettingzoo is not None:
        for registry in (parallel_registry, aec_registry):
            registry.pop(env_id(name), None)
    for listener in _ON_UNREGISTER:
        listener(name)


def on_unregister(listener: Callable[[str], None]) -> None:
    """Call ``listener(name)`` whenever a scenario is unregistered.

    Modules that keep something per scenario (the dataset's cases) subscribe,
    so the registry needs to know none of them.
    """
    if listener not in _ON_UNREGISTER:
        _ON_UNREGISTER.append(listener)


class PluginError(ImportError):
    """A plugin could not be imported, or its scenarios are not valid (the message says why)."""


def load_plugins(modules: Iterable[str]) -> list[str]:
    """Import each plugin module (it registers its scenarios at import); returns their names.

    A plugin is a module name importable from the current folder or ``sys.path``
    (``my_rooms``, ``mypackage.scenarios``) or the path of a ``.py`` file, whose
    folder is then put on ``sys.path``. The evaluation calls this in the command
    and again in every worker, so a plugin's scenarios exist wherever a case runs.
    A :class:`PluginError` (an ``ImportError``) names the plugin that could not be
    imported, or whose scenario is not valid (a bad name, an unknown region colour).
    """
    names = []
    for module in modules:
        name = module
        if module.endswith(".py") or "/" in module or "\\" in module:
            path = Path(module).expanduser().resolve()
            if not path.is_file():
                raise PluginError(f"no plugin file {module!r}")
            folder = str(path.parent)
            if folder not in sys.path:
                sys.path.insert(0, folder)
            name = path.stem
        elif os.getcwd() not in sys.path:
            # The console script does not search the working folder; `python -m` does.
            sys.path.append(os.getcwd())
        try:
            importlib.import_module(name)
        except (ImportError, ValueError, TypeError) as error:
            raise PluginError(f"cannot import plugin {module!r}: {error}") from error
        names.append(name)
    return names


def scenario_names(tier: str | None = None) -> tuple[str, ...]:
    """Registered names, in registration order (the order of the paper's tables).

    ``tier``: only that tier's (``Scenario.tier``): ``"fixed"``, the paper's
    scenarios and plugins with instances of their own; ``"procgen"``, the
    levels of the procedural families. ``None``: all.
    """
    return tuple(n for n, c in _CLASSES.items() if tier is None or c.tier == tier)


def single_agent_names() -> tuple[str, ...]:
    """Registered scenarios with one robot."""
    return tuple(n for n, c in _CLASSES.items() if c.n_agents == 1)


def scenario_class(name: str) -> type[Scenario]:
    """The registered class of ``name`` (``ValueError`` naming the known ones otherwise)."""
    try:
        return _CLASSES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown scenario {name!r}; scenarios: {', '.join(_CLASSES)}") from None


def get_scenario(name: str) -> Scenario:
    """The scenario object of a registered name (built once, shared: it is read-only)."""
    cls = scenario_class(name)
    obj = _OBJECTS.get(name)
    if obj is None or type(obj) is not cls:
        obj = _OBJECTS[name] = cls()
    return obj


def _register_ids(name: str, n_agents: int) -> None:
    if env_id(name) not in gymnasium.registry:
        gymnasium.register(
            id=env_id(name),
            entry_point="autotamp_envs:_make_gym",
            # gym.make_vec(..., vectorization_mode="vector_entry_point"): the native one
            vector_entry_point="autotamp_envs:_make_vector",
            kwargs={"name": name},
            # The env's own longest velocity episode at the default step_dt (0.1 s).
            max_episode_steps=max_velocity_steps(get_scenario(name), 0.1),
            disable_env_checker=True,  # the entry point applies CheckedEnv instead
        )
    if pettingzoo is None:  # pragma: no cover
        return
    entries: dict[str, Any] = {
        "parallel": (parallel_registry, "autotamp_envs:parallel_env"),
        "aec": (aec_registry, "autotamp_envs:aec_env"),
    }
    for kind, (registry, entry_point) in entries.items():
        if env_id(name) not in registry:
            pettingzoo.register(kind, env_id(name), entry_point=entry_point, kwargs={"name": name})
