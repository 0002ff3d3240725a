"""What a planner call returns: the plan, whether it is verified, and how it was found."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

Status = Literal["solved", "infeasible", "timeout", "failed"]

STATUSES: tuple[str, ...] = ("solved", "infeasible", "timeout", "failed")


@dataclass
class PlanResult:
    """The outcome of :meth:`STLPlanner.solve`.

    ``status`` is ``"solved"`` only for a plan whose exact robustness on a dense
    resampling is positive and that respects vmax, the horizon, the goals and
    every clearance (checked, not assumed); ``"infeasible"`` when the problem
    provably has no solution (``message`` says why); ``"timeout"`` when the
    budget ran out; ``"failed"`` when every attempt was spent without a plan.
    ``waypoints`` holds one ``(N, 3)`` array of ``(x, y, t)`` per agent (the
    best plan found, even when not solved; empty when there is none), first row
    the start at ``t = 0``. ``mechanism`` names what produced the returned
    plan: ``"search"`` (the discrete search's seed verified as it is),
    ``"search+prioritized"`` (its robots re-timed by the space-time search),
    ``"...+nlp"`` (repaired or polished by IPOPT), ``"...+nlp+continuation"``
    (needed a sharper smoothing level), ``"multistart<k>+nlp..."``,
    ``"warm-start"`` (the previous solution still verifies), ``"given+nlp"``
    (:meth:`STLPlanner.refine`); ``"(shallow)"`` marks seeds that enter regions
    less deeply. ``iterations`` counts the work done: candidate plans the
    search evaluated plus IPOPT iterations (both also in ``stats``).
    """

    status: Status
    waypoints: list[np.ndarray]
    robustness: float
    solve_time: float
    iterations: int
    message: str
    mechanism: str = ""
    violations: list[str] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    @property
    def duration(self) -> float:
        """Time of the plan's last waypoint (0 when there is no plan)."""
        if not self.waypoints:
            return 0.0
        return float(max(w[-1, 2] for w in self.waypoints))

    def __repr__(self) -> str:
        return (
            f"PlanResult(status={self.status!r}, robustness={self.robustness:.4g}, "
            f"solve_time={self.solve_time:.3f}s, iterations={self.iterations}, "
            f"mechanism={self.mechanism!r}, message={self.message!r})"
        )
