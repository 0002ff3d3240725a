"""Planning methods of the AutoTAMP paper as agents, and the ``autotamp`` command line.

>>> from agents import make_agent
>>> agent = make_agent("autotamp", llm="scripted:answers.json")  # doctest: +SKIP
>>> agent.reset(context_from_env(env)); plan = agent.act(observation)  # doctest: +SKIP

Note: another popular package (the OpenAI Agents SDK) is also imported as
``agents``; install autotamp in its own environment.
"""

from __future__ import annotations

from typing import Any

from agents.base import Agent
from agents.context import TaskContext, context_from_env
from agents.llm import LLMClient, make_client
from agents.motion import EndToEnd
from agents.oracle import Oracle
from agents.task_planners import SayCan, TaskFeedback, TaskNaive
from agents.translators import NL2TL, AutoTAMP, Translate, TranslateSyntax

#: Every method, in the paper's order (Tables I and II), plus the oracle.
METHODS: dict[str, type[Agent]] = {
    cls.method: cls
    for cls in (
        EndToEnd,
        TaskNaive,
        SayCan,
        TaskFeedback,
        Translate,
        TranslateSyntax,
        AutoTAMP,
        NL2TL,
        Oracle,
    )
}


def make_agent(method: str, llm: LLMClient | str | None = None, **options: Any) -> Agent:
    """The agent of ``method``; ``llm`` is a client or a spec string (``anthropic:MODEL``...).

    ``options`` go to the agent: ``planner``, ``planner_timeout``, ``planner_options``
    (``STLPlanner`` options such as ``max_expansions``), ``seed``, ``max_tokens``.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    cls = METHODS[method]
    client = None
    if llm is not None:
        client = make_client(llm)
    elif cls.needs_llm:
        cls(None)  # raises the method's own message
    return cls(client, **options)


__all__ = ["METHODS", "Agent", "TaskContext", "context_from_env", "make_agent"]
