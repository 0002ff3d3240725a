"""Which scenarios of a run are levels of a procedural family (``Maze-L3``), by family.

Kept apart from :mod:`autotamp.eval.curves` so the paper's tables can leave the levels out
without importing what draws their curves.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

_LEVEL = re.compile(r"^(?P<family>.+)-L(?P<level>\d+)$")


def procgen_levels(scenarios: Iterable[str]) -> dict[str, list[tuple[int, str]]]:
    """Family -> its ``(level, scenario)`` among ``scenarios`` that are procedural levels."""
    from autotamp_envs import scenario_class

    out: dict[str, list[tuple[int, str]]] = {}
    for name in scenarios:
        m = _LEVEL.match(name)
        try:
            procedural = m is not None and scenario_class(name).tier == "procgen"
        except ValueError:  # a scenario of a run whose plugin is not loaded here
            procedural = m is not None
        if procedural:
            out.setdefault(m["family"], []).append((int(m["level"]), name))
    return {f: sorted(v) for f, v in sorted(out.items())}
