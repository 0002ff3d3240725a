"""The CasADi STL planner: problems, the planner, its results and the plan checker.

>>> from planners.planning import PlanningProblem, STLPlanner
>>> problem = PlanningProblem("F enter(A)", {"A": [2, 3, 2, 3]}, [(0, 0)], vmax=1.0, horizon=10)
>>> result = STLPlanner().solve(problem)
>>> result.status
'solved'
"""

from planners.planning.planner import PlannerOptions, STLPlanner
from planners.planning.problem import PlanningProblem
from planners.planning.result import STATUSES, PlanResult
from planners.planning.verify import Verification, verify

__all__ = [
    "STATUSES",
    "PlanResult",
    "PlannerOptions",
    "PlanningProblem",
    "STLPlanner",
    "Verification",
    "verify",
]
