"""Planning: the STL language (:mod:`planners.stl`) and the STL planner (:mod:`planners.planning`).

>>> from planners import PlanningProblem, STLPlanner
>>> problem = PlanningProblem("F enter(goal)", {"goal": [4, 5, 4, 5]}, [(0.5, 0.5)], vmax=2.0)
>>> STLPlanner().solve(problem).status
'solved'
"""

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
