"""What a run's rows were computed with: digests of the code and of each scenario.

A resumed run adds rows to the ones already in its folder; if the code or a
scenario changed in between, the table would mix two experiments. The run
records both digests in ``command.json`` and the next run into the same
folder compares them (:mod:`autotamp.eval.command` refuses a change unless
``--force``).

* The code's digest covers every file of the four packages (``planners``,
  ``autotamp_envs``, ``agents``, ``autotamp``): sources, prompts and data.
* A scenario's digest covers what a case of it is made of: the source file of
  the module that defines its class (a plugin's module, for a plugin), its
  facts and choices (:meth:`~autotamp_envs.scenario.Scenario.data`), its
  instructions and its dataset cases (draws, reference formulas, limits).
"""

from __future__ import annotations

import hashlib
import inspect
import json
from pathlib import Path
from typing import Any

import agents
import autotamp
import autotamp_envs
import planners
from autotamp_envs import dataset, get_scenario, scenario_class

PACKAGES = (planners, autotamp_envs, agents, autotamp)
#: Hex digits kept of each digest: plenty to tell versions apart, short enough to read.
DIGEST_LENGTH = 16


def _digest(parts: list[bytes]) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()[:DIGEST_LENGTH]


def code_digest() -> str:
    """The digest of every file of the four packages (byte for byte, by relative path)."""
    parts = []
    for package in PACKAGES:
        root = Path(package.__file__).parent
        for path in sorted(root.rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                parts += [str(path.relative_to(root.parent)).encode(), path.read_bytes()]
    return _digest(parts)


def _json(value: Any) -> bytes:
    return json.dumps(value, sort_keys=True, default=repr).encode()


def scenario_digest(name: str) -> str:
    """The digest of what the cases of scenario ``name`` are made of (see the module's text)."""
    cls = scenario_class(name)
    scenario = get_scenario(name)
    source = inspect.getsourcefile(cls)
    parts = [
        name.encode(),
        Path(source).read_bytes() if source else cls.__qualname__.encode(),
        _json([scenario.facts, scenario.choices]),
        _json(scenario.instructions()),
        _json(dataset.group_data(cls.group())),
    ]
    return _digest(parts)


def run_identity(scenarios: list[str]) -> dict[str, Any]:
    """``{"code": digest, "scenarios": {name: digest}}`` of a run over ``scenarios``."""
    return {"code": code_digest(), "scenarios": {s: scenario_digest(s) for s in scenarios}}


def identity_changes(earlier: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """What differs between two identities, in words (empty when nothing a run shares does)."""
    changes = []
    if earlier.get("code") and earlier["code"] != now["code"]:
        changes.append(f"the code changed (digest {earlier['code']} -> {now['code']})")
    before = earlier.get("scenarios") or {}
    for name, digest in now["scenarios"].items():
        if name in before and before[name] != digest:
            changes.append(f"scenario {name} changed (digest {before[name]} -> {digest})")
    return changes
