"""What every method shares: the agent interface, its trace, conversations, prompts, planning.

An agent is built once (``make_agent``), then for each case ``reset(context)``
and ``act(observation)`` until the episode ends. ``act`` returns a plan: a dict
from agent name to an ``(N, 3)`` array of timed waypoints. Everything the
agent did (prompts, answers, formulas, checker messages, planner calls,
timings) is appended to ``trace``; ``summary()`` totals it for a results row.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from importlib import resources
from string import Template
from typing import Any, ClassVar

import numpy as np

from agents.context import TaskContext
from agents.llm import Completion, LLMClient
from planners import PlanningProblem, PlanResult, STLPlanner
from planners.stl import Formula, to_infix


def load_prompt(name: str) -> Template:
    """A prompt file of ``agents/prompts`` as a ``string.Template``."""
    text = resources.files("agents").joinpath("prompts", f"{name}.txt").read_text()
    return Template(text)


def fill(name: str, **values: Any) -> str:
    return load_prompt(name).substitute(**{k: str(v) for k, v in values.items()})


class Trace(list):
    """Events in order, each a dict with a ``kind``: ``llm``, ``stl``, ``check``, ``planner``..."""

    def add(self, kind: str, **data: Any) -> dict[str, Any]:
        event = {"kind": kind, **data}
        self.append(event)
        return event

    def llm(self, stage: str, prompt: str, reply: Completion) -> dict[str, Any]:
        """One paid exchange with the LLM (a completion or a scoring request)."""
        return self.add(
            "llm",
            stage=stage,
            prompt=prompt,
            response=reply.text,
            model=reply.model,
            input_tokens=reply.input_tokens,
            output_tokens=reply.output_tokens,
            cost_usd=reply.cost_usd,
            latency_s=reply.latency_s,
            cached=reply.cached,
        )

    def summary(self) -> dict[str, Any]:
        calls = [e for e in self if e["kind"] == "llm"]
        costs = [e["cost_usd"] for e in calls]
        plans = [e for e in self if e["kind"] == "planner"]
        stls = [e["formula"] for e in self if e["kind"] == "stl" and e.get("formula")]
        checks = [e for e in self if e["kind"] == "semantic"]
        return {
            "llm_calls": len(calls),
            "input_tokens": sum(e["input_tokens"] for e in calls),
            "output_tokens": sum(e["output_tokens"] for e in calls),
            "cost_usd": None if any(c is None for c in costs) else float(sum(costs)),
            "llm_time_s": float(sum(e["latency_s"] for e in calls)),
            "planner_calls": len(plans),
            "planner_time_s": float(sum(e["solve_time"] for e in plans)),
            "final_stl": stls[-1] if stls else None,
            "semantic_rounds": len(checks),
            # Rounds that showed the model the planner's failure instead of a plan.
            "failure_checks": sum(e.get("shown") == "planner_failure" for e in checks),
        }


class Chat:
    """One conversation with an LLM; every exchange is traced."""

    def __init__(self, llm: LLMClient, trace: Trace, *, max_tokens: int = 2048):
        self.llm = llm
        self.trace = trace
        self.max_tokens = max_tokens
        self.messages: list[dict[str, str]] = []

    def ask(self, prompt: str, *, stage: str) -> str:
        self.messages.append({"role": "user", "content": prompt})
        reply: Completion = self.llm.complete(self.messages, max_tokens=self.max_tokens)
        self.messages.append({"role": "assistant", "content": reply.text})
        self.trace.llm(stage, prompt, reply)
        return reply.text


class Agent:
    """Base class of every method; subclasses implement :meth:`plan`."""

    method: ClassVar[str] = ""
    #: The family and the row label of the method in the tables (the paper's wording).
    family: ClassVar[str] = "Other"
    label: ClassVar[str] = ""
    needs_llm: ClassVar[bool] = True
    multi_agent: ClassVar[bool] = True
    needs_reference: ClassVar[bool] = False
    #: How many attempts the environment should allow (end2end re-plans on feedback).
    attempts: ClassVar[int] = 1

    def __init__(
        self,
        llm: LLMClient | None = None,
        *,
        planner: STLPlanner | None = None,
        planner_timeout: float = 30.0,
        planner_options: dict[str, Any] | None = None,
        seed: int = 0,
        max_tokens: int = 2048,
    ):
        if self.needs_llm and llm is None:
            raise ValueError(
                f"method {self.method!r} needs an LLM: pass llm=<client> or a spec such as "
                "'anthropic:MODEL', 'openai:URL#MODEL', 'replay:DIR', 'scripted:FILE', 'human' "
                "or 'files:DIR'"
            )
        self.llm = llm
        # planner_options: PlannerOptions fields, e.g. {"max_expansions": 4000} for a work
        # budget that makes the agent's plans independent of the machine's load
        self.planner = planner or STLPlanner(
            seed=seed, timeout=planner_timeout, **(planner_options or {})
        )
        self.max_tokens = max_tokens
        self.context: TaskContext | None = None
        self.trace = Trace()

    # --- the interface ---------------------------------------------------------

    def reset(self, context: TaskContext) -> None:
        if context.n_agents > 1 and not self.multi_agent:
            raise ValueError(
                f"method {self.method!r} is single-agent only, as in the paper (it is not "
                f"straightforwardly adaptable to several robots); {context.scenario} has "
                f"{context.n_agents}"
            )
        if self.needs_reference and context.reference is None:
            raise ValueError(f"method {self.method!r} needs a context built with the reference")
        self.context = context
        self.trace = Trace()
        self.chat = Chat(self.llm, self.trace, max_tokens=self.max_tokens) if self.llm else None

    def act(self, observation: Any) -> dict[str, np.ndarray]:
        if self.context is None:
            raise RuntimeError("call reset(context) before act()")
        start = time.perf_counter()
        text = observation_text(observation)
        try:
            plan = self.plan(text)
        finally:
            self.trace.add("act", seconds=time.perf_counter() - start)
        return plan

    def plan(self, text: str) -> dict[str, np.ndarray]:
        raise NotImplementedError

    # --- shared tools ------------------------------------------------------------

    def stay(self, reason: str) -> dict[str, np.ndarray]:
        """The plan of a method that has none: every robot stays at its start (it fails)."""
        self.trace.add("no_plan", reason=reason)
        ctx = self.context
        return {a: np.array([[*ctx.starts[i], 0.0]]) for i, a in enumerate(ctx.agents)}

    def solve(self, formula: Formula, **changes: Any) -> PlanResult:
        """Plans ``formula`` on the case (the STL planner), traced."""
        return self.run_planner(self.context.problem(formula, **changes))

    def run_planner(self, problem: PlanningProblem, **note: Any) -> PlanResult:
        result = self.case_planner().solve(problem)
        self.trace.add(
            "planner",
            formula=to_infix(problem.formula),
            status=result.status,
            robustness=float(result.robustness),
            solve_time=float(result.solve_time),
            message=result.message,
            **note,
        )
        return result

    def case_planner(self) -> STLPlanner:
        """The planner held to the case's waypoint budget (the env's ``max_waypoints``)
        where that is below the planner's own limit: a plan over it would be refused."""
        limit = getattr(self.context, "max_waypoints", None)
        own = self.planner.options.max_waypoints
        if limit is None or (own is not None and own <= limit):
            return self.planner
        planner = copy.copy(self.planner)  # shares the warm starts
        planner.options = dataclasses.replace(self.planner.options, max_waypoints=int(limit))
        return planner

    def plan_of(self, result: PlanResult, reason: str) -> dict[str, np.ndarray]:
        """The planner's waypoints as an action, or staying put when it found none."""
        if not result.waypoints:
            return self.stay(reason)
        return {
            a: np.asarray(w, dtype=float)
            for a, w in zip(self.context.agents, result.waypoints, strict=True)
        }


def observation_text(observation: Any) -> str:
    """The text of a Gymnasium observation, a PettingZoo one (any agent's), or plain text."""
    if isinstance(observation, str):
        return observation
    if isinstance(observation, dict):
        if "text" in observation:
            return str(observation["text"])
        for value in observation.values():
            if isinstance(value, dict) and "text" in value:
                return str(value["text"])
    raise ValueError("observation has no 'text': pass the environment's observation")


def feedback_lines(text: str) -> list[str]:
    """The environment's feedback on the last failed attempt, if the text has any."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("Feedback:"):
            return [ln.strip() for ln in lines[i:] if ln.strip()]
    return []
