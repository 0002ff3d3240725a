"""LLMs as task planners (paper III-B): the LLM picks the regions, the STL planner moves.

Each sub-task "enter region R" becomes the formula ``F enter(R)``, planned by
the STL planner from where the previous sub-task ended, for one robot at a
time (as in the paper, robots are not coordinated with each other).

- ``task_naive``: the whole sequence at once, executed without checks.
- ``task_feedback``: the whole sequence, each sub-task checked with the
  planner; infeasible ones are fed back and the LLM re-plans (up to 5 times).
- ``saycan``: one sub-task at a time: the LLM scores every candidate (each
  region, and ``done``); the top K=5 are checked with the planner and the best
  product likelihood x feasibility is taken. The likelihood is SayCan's own
  (the summed token log-probabilities of the candidate's text after the
  prompt, normalised over the candidates) where the backend gives them
  (``client.score``; an OpenAI-compatible server such as vLLM), else a rating
  by prompt: the LLM writes a probability per candidate (Anthropic's API has
  no log-probabilities). ``scoring="auto"`` (the default) picks the first and
  falls back to the second once a backend refuses; ``"logprobs"`` and
  ``"rating"`` force one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from agents.base import Agent, Chat, fill
from agents.llm import LLMClient, ScoringUnsupportedError
from agents.parsing import ResponseParseError, extract_plan, extract_ratings
from planners import PlanResult
from planners.stl import Enter, Finally

MAX_REPROMPTS = 5
TOP_K = 5
SCORING = ("auto", "logprobs", "rating")


@dataclass
class Route:
    """One robot's plan built leg by leg: waypoint rows and where it stands now."""

    rows: list[list[float]]
    problems: list[str] = field(default_factory=list)

    @property
    def position(self) -> tuple[float, float]:
        return (self.rows[-1][0], self.rows[-1][1])

    @property
    def time(self) -> float:
        return self.rows[-1][2]

    def extend(self, result: PlanResult) -> None:
        w = np.asarray(result.waypoints[0], dtype=float)
        t0 = self.time
        self.rows += [[float(x), float(y), float(t) + t0] for x, y, t in w[1:]]


class TaskPlanner(Agent):
    """Shared machinery: plan a region sequence for one robot, leg by leg."""

    family: ClassVar[str] = "LLMs as Task Planners"

    def leg(self, route: Route, agent: int, region: str, *, last: bool) -> PlanResult | None:
        ctx = self.context
        limit = ctx.time_limit if ctx.time_limit is not None else ctx.horizon
        remaining = limit - route.time
        if remaining <= 0:
            route.problems.append(
                f"enter({region}): no time left (the plan already takes {route.time:.2f} s "
                f"of {limit:g} s)"
            )
            return None
        goal = ctx.goals[agent] if (last and ctx.goals is not None) else None
        problem = ctx.single_agent_problem(
            Finally(Enter(region)), agent, route.position, goal=goal, horizon=remaining
        )
        result = self.run_planner(problem, agent=ctx.agents[agent])
        if not result.solved:
            x, y = route.position
            route.problems.append(
                f"enter({region}) from ({x:.2f}, {y:.2f}): the motion planner found no "
                f"feasible path in the {remaining:.2f} s left ({result.status}: {result.message})"
            )
        return result

    def route(self, agent: int, regions: list[str]) -> Route:
        route = Route([[*self.context.starts[agent], 0.0]])
        for j, region in enumerate(regions):
            result = self.leg(route, agent, region, last=j == len(regions) - 1)
            if result is not None and result.waypoints:
                route.extend(result)
        return route

    def routes(self, sequences: dict[str, list[str]]) -> dict[str, Route]:
        return {a: self.route(i, sequences[a]) for i, a in enumerate(self.context.agents)}

    def as_plan(self, routes: dict[str, Route]) -> dict[str, np.ndarray]:
        return {a: np.array(r.rows, dtype=float) for a, r in routes.items()}

    def read_plan(self, answer: str) -> tuple[dict[str, list[str]] | None, list[str]]:
        """The sub-task sequences of an answer, or None and what was wrong with it."""
        try:
            plans = extract_plan(answer, self.context.regions, list(self.context.agents))
        except ResponseParseError as error:
            self.trace.add("check", problems=error.problems)
            return None, error.problems
        self.trace.add("subtasks", plans=plans)
        return plans, []


class TaskNaive(TaskPlanner):
    method: ClassVar[str] = "task_naive"
    label: ClassVar[str] = "Task Planning (naive)"

    def plan(self, text: str) -> dict[str, np.ndarray]:
        answer = self.chat.ask(fill("task_plan", environment=text), stage="plan")
        sequences, _ = self.read_plan(answer)
        if sequences is None:
            return self.stay("no readable sub-task plan")
        if self.context.n_agents > 1:
            # The method as the paper describes it: a collision between robots is its failure.
            self.trace.add(
                "note",
                reason="robots planned separately; collisions between them "
                "are not avoided (the paper's naive task planning)",
            )
        return self.as_plan(self.routes(sequences))


class TaskFeedback(TaskPlanner):
    method: ClassVar[str] = "task_feedback"
    label: ClassVar[str] = "Task Planning (feedback)"
    multi_agent: ClassVar[bool] = False

    def plan(self, text: str) -> dict[str, np.ndarray]:
        answer = self.chat.ask(fill("task_plan", environment=text), stage="plan")
        routes = None
        for round_ in range(MAX_REPROMPTS + 1):
            sequences, problems = self.read_plan(answer)
            if sequences is None:
                previous = "(none)"
            else:
                routes = self.routes(sequences)
                problems = [p for r in routes.values() for p in r.problems]
                previous = ", ".join(sequences[self.context.agents[0]])
            if not problems or round_ == MAX_REPROMPTS:
                break
            prompt = fill("task_feedback_fix", infeasible="\n".join(problems), previous=previous)
            answer = self.chat.ask(prompt, stage="plan_fix")
        if routes is None:
            return self.stay("no readable sub-task plan")
        return self.as_plan(routes)


class SayCan(TaskPlanner):
    method: ClassVar[str] = "saycan"
    label: ClassVar[str] = "SayCan"
    multi_agent: ClassVar[bool] = False

    def __init__(self, llm: LLMClient | None = None, *, scoring: str = "auto", **options: Any):
        super().__init__(llm, **options)
        if scoring not in SCORING:
            raise ValueError(f"saycan scoring must be one of {SCORING}, not {scoring!r}")
        if scoring == "logprobs" and not getattr(llm, "can_score", False):
            raise ValueError(
                "saycan scoring='logprobs' needs a client with token log-probabilities "
                "(client.score), such as an OpenAI-compatible server; use 'auto' or 'rating'"
            )
        self.scoring = scoring

    def plan(self, text: str) -> dict[str, np.ndarray]:
        ctx = self.context
        names = list(ctx.regions)
        candidates = [f"enter({r})" for r in names] + ["done"]
        route = Route([[*ctx.starts[0], 0.0]])
        done: list[str] = []
        for step in range(2 * len(names) + 2):
            values = {
                "environment": text,
                "instruction": ctx.instruction,
                "previous": ", ".join(f"enter({r})" for r in done) or "none",
            }
            likelihoods = self.likelihoods(step, values, candidates)
            if likelihoods is None:
                break
            choice = self.choose(route, candidates, likelihoods)
            if choice is None or choice[0] == "done":
                break
            region, result = choice
            route.extend(result)
            done.append(region)
        if ctx.goals is not None and ctx.goals[0] is not None and done:
            route = self.route(0, done)  # the same legs, the last one ending at the goal
        return self.as_plan({ctx.agents[0]: route})

    def likelihoods(self, step: int, values: dict, candidates: list[str]) -> list[float] | None:
        """How likely each candidate is as the next step; None (traced) when unreadable."""
        if self.scoring == "logprobs" or (
            self.scoring == "auto" and getattr(self.llm, "can_score", False)
        ):
            prompt = fill("saycan_score", **values).rstrip()
            try:
                reply = self.llm.score(prompt, [f" {c}" for c in candidates])
            except ScoringUnsupportedError as error:
                self.trace.add("check", problems=[str(error)])
                if self.scoring == "logprobs":
                    return None
                self.trace.add("scoring", fallback="rating", reason=str(error))
            else:
                self.trace.llm(f"score_{step}", prompt, reply)
                logp = np.asarray(reply.logprobs, dtype=float)
                weights = np.exp(logp - logp.max())
                return list(weights / weights.sum())
        listed = "\n".join(f"{k}. {c}" for k, c in enumerate(candidates, start=1))
        prompt = fill("saycan_rate", **values, candidates=listed)
        # Each step is its own prompt, as in SayCan: the history is in $previous.
        answer = Chat(self.llm, self.trace, max_tokens=self.max_tokens).ask(
            prompt, stage=f"rate_{step}"
        )
        try:
            return extract_ratings(answer, len(candidates))
        except ResponseParseError as error:
            self.trace.add("check", problems=error.problems)
            return None

    def choose(
        self, route: Route, candidates: list[str], ratings: list[float]
    ) -> tuple[str, PlanResult | None] | None:
        """The top-K candidate with the best likelihood x feasibility; None if none is feasible."""
        order = sorted(range(len(candidates)), key=lambda k: -ratings[k])[:TOP_K]
        best, best_score = None, 0.0
        scores = {}
        for k in order:
            if candidates[k] == "done":
                feasible, result = 1.0, None
            else:
                region = candidates[k][len("enter(") : -1]
                probe = Route(list(route.rows))
                result = self.leg(probe, 0, region, last=False)
                feasible = 1.0 if result is not None and result.solved else 0.0
            scores[candidates[k]] = ratings[k] * feasible
            if ratings[k] * feasible > best_score:
                best_score = ratings[k] * feasible
                best = ("done", None) if candidates[k] == "done" else (region, result)
        self.trace.add("saycan", scores=scores)
        return best
