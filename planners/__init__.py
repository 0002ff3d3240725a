"""Planning: the STL language (:mod:`planners.stl`) and the STL planner (:mod:`planners.planning`).

>>> from planners import PlanningProblem, STLPlanner
>>> problem = PlanningProblem("F enter(goal)", {"goal": [4, 5, 4, 5]}, [(0.5, 0.5)], vmax=2.0)
>>> STLPlanner().solve(problem).status
'solved'
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from planners.planning import (
        STATUSES,
        PlannerOptions,
        PlanningProblem,
        PlanResult,
        STLPlanner,
        Verification,
        verify,
    )

__all__ = [
    "STATUSES",
    "PlanResult",
    "PlannerOptions",
    "PlanningProblem",
    "STLPlanner",
    "Verification",
    "verify",
]


def __getattr__(name: str) -> Any:
    if name in __all__:  # on first use: the planner loads CasADi
        import planners.planning

        return getattr(planners.planning, name)
    raise AttributeError(f"module 'planners' has no attribute {name!r}")
