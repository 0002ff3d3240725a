"""LLMs as motion planners (paper III-A): the LLM writes the timed waypoints itself.

The environment judges each attempt; on a failure its feedback (collisions,
speed, time) comes back in the next observation, and the LLM is re-prompted
with it, up to five times. An answer with no readable waypoints is
re-prompted at once with what was wrong, and counts against the same five.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from agents.base import Agent, feedback_lines, fill
from agents.parsing import ResponseParseError, extract_waypoints

MAX_REPROMPTS = 5


class EndToEnd(Agent):
    method: ClassVar[str] = "end2end"
    family: ClassVar[str] = "LLMs as Motion Planners"
    label: ClassVar[str] = "End-to-end Motion Planning"
    attempts: ClassVar[int] = MAX_REPROMPTS + 1

    def reset(self, context) -> None:
        super().reset(context)
        self.reprompts = 0
        self.asked = False
        self.previous: str | None = None

    def plan(self, text: str) -> dict[str, np.ndarray]:
        if not self.asked:
            self.asked = True
            answer = self.chat.ask(fill("end2end", environment=text), stage="waypoints")
        elif self.reprompts < MAX_REPROMPTS:
            self.reprompts += 1
            feedback = "\n".join(feedback_lines(text))
            prompt = fill("end2end_fix", violations=feedback, previous=self.previous or "(none)")
            answer = self.chat.ask(prompt, stage="waypoints_fix")
        else:
            return self.stay("no re-prompts left")
        while True:
            try:
                plans = extract_waypoints(answer, list(self.context.agents))
            except ResponseParseError as error:
                self.trace.add("check", problems=error.problems)
                if self.reprompts >= MAX_REPROMPTS:
                    return self.stay(f"unreadable waypoints: {error}")
                self.reprompts += 1
                previous = self.previous or "(none)"
                prompt = fill("end2end_fix", violations=str(error), previous=previous)
                answer = self.chat.ask(prompt, stage="waypoints_fix")
                continue
            self.previous = _plan_text(plans)
            self.trace.add("waypoints", plans={a: p.tolist() for a, p in plans.items()})
            return plans


def _plan_text(plans: dict[str, np.ndarray]) -> str:
    blocks = []
    for name, rows in plans.items():
        lines = [f"{x:g}, {y:g}, {t:g}" for x, y, t in rows]
        blocks.append("\n".join([f"{name}:", *lines]) if len(plans) > 1 else "\n".join(lines))
    return "\n".join(blocks)
