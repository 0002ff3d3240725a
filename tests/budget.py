"""The work budget the tests plan with, so that their results do not depend on the machine's
load: the search stops on counts, never on the clock (docs/planner.md, "Work budgets")."""

from __future__ import annotations

#: Above what any dataset case's search evaluates, so it cuts nothing an idle machine finds.
WORK = {"max_expansions": 4000}
#: Only a safety stop under a work budget: far above any test case's run time.
SAFETY_TIMEOUT = 300.0
#: What ``make_agent`` takes for that budget.
AGENT = {"planner_timeout": SAFETY_TIMEOUT, "planner_options": WORK}
#: What ``autotamp eval`` takes for it.
EVAL = ["--planner-expansions", str(WORK["max_expansions"]), "--planner-timeout", "300"]
