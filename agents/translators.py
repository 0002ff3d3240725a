"""LLMs as translators (paper III-C): English to STL, then the STL planner.

One class serves the four variants, which differ only in how many correction
rounds they allow: ``translate`` (none), ``translate_syntax`` (up to 5 syntax
re-prompts), ``autotamp`` (syntax, then up to 3 semantic rounds that show the
LLM the planned state sequence, or the planner's failure in words when it found
no plan, and stop once the formula stops changing), and
``nl2tl`` (a two-stage translation through lifted propositions, then the same
checks as ``autotamp``).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from agents.base import Agent, Chat, fill
from agents.parsing import ResponseParseError, extract_lifting, extract_stl
from agents.semantic import failure_report, unmet_parts, visits_text
from planners import PlanResult
from planners.stl import Formula, check_syntax, substitute, to_infix, to_preorder


class Translate(Agent):
    method: ClassVar[str] = "translate"
    family: ClassVar[str] = "LLMs as Translators"
    label: ClassVar[str] = "No Corrections"
    syntax_rounds: ClassVar[int] = 0
    semantic_rounds: ClassVar[int] = 0

    def plan(self, text: str) -> dict[str, np.ndarray]:
        formula = self.first_formula(text)
        if formula is None:
            return self.stay("no syntactically valid STL formula")
        result = self.solve(formula)
        for round_ in range(1, self.semantic_rounds + 1):
            shown = "plan" if result.solved else "planner_failure"
            prompt = fill(
                "semantic_check",
                environment=text,
                instruction=self.context.instruction,
                formula=str(to_preorder(formula)),
                outcome=self.outcome_text(formula, result),
            )
            revised = self.read(self.chat.ask(prompt, stage="semantic"))
            if revised is None:
                outcome = "no valid revision; kept"
            elif revised == formula:
                outcome = "unchanged"
            else:
                outcome = "changed"
            self.trace.add("semantic", round=round_, shown=shown, outcome=outcome)
            if outcome != "changed":
                break
            formula = revised
            result = self.solve(formula)
        return self.plan_of(result, f"the planner found no plan ({result.status})")

    def outcome_text(self, formula: Formula, result: PlanResult) -> str:
        """What the check shows: a verified plan's visits, or the planner's failure in words."""
        ctx = self.context
        if result.solved:
            return (
                "Planned trajectory, as [state, entry time, exit time] (seconds):\n"
                + visits_text(result.waypoints, ctx.agents, ctx.regions, ctx.colors)
            )
        return failure_report(
            result,
            timeout=self.planner.timeout,
            time_limit=ctx.time_limit,
            unmet=unmet_parts(formula, result, ctx.regions),
        )

    def first_formula(self, text: str) -> Formula | None:
        return self.read(self.chat.ask(fill("translate", environment=text), stage="translate"))

    def read(self, answer: str, chat: Chat | None = None) -> Formula | None:
        """The formula of an answer, after up to ``syntax_rounds`` corrections."""
        chat = chat or self.chat
        ctx = self.context
        for round_ in range(self.syntax_rounds + 1):
            try:
                formula, source = extract_stl(answer, ctx.regions, n_agents=ctx.n_agents)
            except ResponseParseError as error:
                self.trace.add("check", round=round_, problems=error.problems)
                if round_ == self.syntax_rounds:
                    return None
                prompt = fill(
                    "syntax_fix",
                    problems="\n".join(error.problems),
                    formula=error.source or answer.strip()[-500:],
                )
                answer = chat.ask(prompt, stage="syntax")
                continue
            self.trace.add("stl", formula=to_infix(formula), source=source)
            return formula
        return None


class TranslateSyntax(Translate):
    method = "translate_syntax"
    label = "Syntax"
    syntax_rounds = 5


class AutoTAMP(Translate):
    method = "autotamp"
    label = "Syntax + Semantics (AutoTAMP)"
    syntax_rounds = 5
    semantic_rounds = 3


class NL2TL(AutoTAMP):
    """Lift the propositions, translate the lifted sentence, substitute; then AutoTAMP's checks.

    The paper's second stage is a fine-tuned T5 model; here the same LLM does it
    in a fresh conversation that sees only the lifted sentence, which keeps the
    stage's point: translation without the environment's words.
    """

    method = "nl2tl"
    label = "NL2TL + Syntax + Semantics"

    def first_formula(self, text: str) -> Formula | None:
        answer = self.chat.ask(fill("nl2tl_lift", environment=text), stage="lift")
        try:
            props, lifted = extract_lifting(answer)
        except ResponseParseError as error:
            self.trace.add("check", round=0, problems=error.problems)
            return None
        self.trace.add(
            "lifted", sentence=lifted, propositions={k: to_infix(v) for k, v in props.items()}
        )
        translator = Chat(self.llm, self.trace, max_tokens=self.max_tokens)
        translated = translator.ask(
            fill("nl2tl_translate", lifted=lifted), stage="translate_lifted"
        )
        try:
            skeleton, _ = extract_stl(translated)
            formula = substitute(skeleton, props)
        except (ResponseParseError, KeyError) as error:
            problems = getattr(error, "problems", [str(error)])
            self.trace.add("check", round=0, problems=problems)
            return self.read(
                self.chat.ask(
                    fill("syntax_fix", problems="\n".join(problems), formula=translated.strip()),
                    stage="syntax",
                )
            )
        # The substituted formula goes through the same checks as a direct translation.
        ctx = self.context
        problems = check_syntax(formula, ctx.regions, n_agents=ctx.n_agents)
        answer = f"STL: {to_preorder(formula)}"
        if problems:
            self.trace.add("check", round=0, problems=[p.message for p in problems])
            answer = self.chat.ask(
                fill(
                    "syntax_fix",
                    problems="\n".join(p.message for p in problems),
                    formula=str(to_preorder(formula)),
                ),
                stage="syntax",
            )
        return self.read(answer)
