"""The STL planner's public names (implemented in :mod:`planners.planning`)."""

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
