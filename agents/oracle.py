"""The oracle: plans the case's reference STL. No LLM; the planner's upper bound.

It is the only method built with the reference formula in its context, and
the offline default of the evaluation command.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from agents.base import Agent
from planners.stl import as_formula, to_infix


class Oracle(Agent):
    method: ClassVar[str] = "oracle"
    family: ClassVar[str] = "Planner upper bound"
    label: ClassVar[str] = "Oracle (reference STL)"
    needs_llm: ClassVar[bool] = False
    needs_reference: ClassVar[bool] = True

    def plan(self, text: str) -> dict[str, np.ndarray]:
        formula = as_formula(self.context.reference)
        self.trace.add("stl", formula=to_infix(formula), source="reference")
        result = self.solve(formula)
        return self.plan_of(result, f"the planner found no plan ({result.status})")
