"""LLM clients behind one protocol: ``client.complete(messages, ...) -> Completion``.

>>> from agents.llm import ScriptedClient
>>> client = ScriptedClient(["['finally', 'enter(Kitchen)']"])
>>> client.complete([{"role": "user", "content": "Go to the kitchen."}]).text
"['finally', 'enter(Kitchen)']"

Backends are imported only when built, so no SDK loads unless used.
"""

from agents.llm.cache import CachedClient
from agents.llm.client import (
    MAX_ANSWER_CHARS,
    BadResponseError,
    Completion,
    LLMClient,
    LLMError,
    LogprobScorer,
    MissingAPIKeyError,
    ReplayMissError,
    Request,
    Scores,
    ScoringUnsupportedError,
    ServiceError,
    make_request,
)
from agents.llm.external import AnswerTimeoutError, FilesClient, HumanClient
from agents.llm.pricing import PRICES, cost_usd
from agents.llm.scripted import ScriptedClient
from agents.llm.spec_string import make_client


def __getattr__(name: str):
    # The network clients are imported lazily: the Anthropic SDK takes seconds to load.
    if name == "AnthropicClient":
        from agents.llm.anthropic_client import AnthropicClient

        return AnthropicClient
    if name == "OpenAICompatibleClient":
        from agents.llm.openai_client import OpenAICompatibleClient

        return OpenAICompatibleClient
    raise AttributeError(name)


__all__ = [
    "MAX_ANSWER_CHARS",
    "PRICES",
    "AnswerTimeoutError",
    "AnthropicClient",
    "BadResponseError",
    "CachedClient",
    "Completion",
    "FilesClient",
    "HumanClient",
    "LLMClient",
    "LLMError",
    "LogprobScorer",
    "MissingAPIKeyError",
    "OpenAICompatibleClient",
    "ReplayMissError",
    "Request",
    "Scores",
    "ScoringUnsupportedError",
    "ScriptedClient",
    "ServiceError",
    "cost_usd",
    "make_client",
    "make_request",
]
