"""The CasADi STL planner: problems, the planner, its results and the plan checker.

>>> from planners.planning import PlanningProblem, STLPlanner
>>> problem = PlanningProblem("F enter(A)", {"A": [2, 3, 2, 3]}, [(0, 0)], vmax=1.0, horizon=10)
>>> result = STLPlanner().solve(problem)
>>> result.status
'solved'

The planner itself is imported on first use, so that the light parts (problems,
verification, the box geometry the environments share) do not load CasADi.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from planners.planning.problem import PlanningProblem
from planners.planning.result import STATUSES, PlanResult
from planners.planning.verify import Verification, verify

if TYPE_CHECKING:
    from planners.planning.planner import PlannerOptions, STLPlanner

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
    if name in ("PlannerOptions", "STLPlanner"):  # on first use: the planner loads CasADi
        from planners.planning import planner

        return getattr(planner, name)
    raise AttributeError(f"module 'planners.planning' has no attribute {name!r}")
