"""A client that answers from a script: for tests, examples and offline demos."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from agents.llm.client import (
    Completion,
    LLMError,
    Message,
    Request,
    Scores,
    ScoringUnsupportedError,
    make_request,
    make_score_request,
    scores_text,
)

Responder = Callable[[Request], str]
Scorer = Callable[[str, Sequence[str]], Sequence[float]]


class ScriptedClient:
    """Answers with the given responses in order, or with ``responder(request)``.

    Every request received is kept in :attr:`calls` (as its ``to_dict()``), so a
    test can assert exactly what a method sent. Token counts are whitespace word
    counts: a stand-in, marked as such by the model name ``scripted``.

    With ``scorer(prompt, continuations) -> log-probabilities`` it also plays a
    backend with token log-probabilities (SayCan's scoring); scoring requests
    are kept in :attr:`calls` too, as ``{"score": {...}}``.
    """

    def __init__(
        self,
        responses: Sequence[str] | Responder,
        model: str = "scripted",
        *,
        scorer: Scorer | None = None,
    ):
        if callable(responses):
            self._responder: Responder | None = responses
            self._responses: list[str] = []
        else:
            if isinstance(responses, str) or not all(isinstance(r, str) for r in responses):
                raise ValueError("responses must be a list of strings or a function of the request")
            self._responder = None
            self._responses = list(responses)
        self.model = model
        self.calls: list[dict] = []
        self._scorer = scorer
        self.can_score = scorer is not None

    def complete(
        self,
        messages: Sequence[Message],
        *,
        system: str | None = None,
        max_tokens: int = 1024,
        stop: Sequence[str] | None = None,
    ) -> Completion:
        request = make_request(messages, system, max_tokens, stop)
        start = time.perf_counter()
        index = len(self.calls)
        self.calls.append(request.to_dict())
        if self._responder is not None:
            text = self._responder(request)
            if not isinstance(text, str):
                raise LLMError(f"scripted responder returned {type(text).__name__}, not a string")
        elif index < len(self._responses):
            text = self._responses[index]
        else:
            raise LLMError(
                f"scripted client has no response left for call {index + 1} "
                f"(it was given {len(self._responses)})"
            )
        if request.stop:
            cut = [text.find(s) for s in request.stop if s in text]
            if cut:
                text = text[: min(cut)]
        prompt_words = sum(len(c.split()) for _, c in request.messages)
        prompt_words += len((system or "").split())
        return Completion(
            text=text,
            input_tokens=prompt_words,
            output_tokens=len(text.split()),
            model=self.model,
            latency_s=time.perf_counter() - start,
            cost_usd=0.0,
        )

    def score(self, prompt: str, continuations: Sequence[str]) -> Scores:
        request = make_score_request(prompt, continuations)
        if self._scorer is None:
            raise ScoringUnsupportedError("this scripted client was given no scorer")
        start = time.perf_counter()
        self.calls.append(request.to_dict())
        logprobs = [float(v) for v in self._scorer(request.prompt, request.continuations)]
        if len(logprobs) != len(request.continuations):
            raise LLMError(
                f"scripted scorer gave {len(logprobs)} scores for "
                f"{len(request.continuations)} continuations"
            )
        return Scores(
            text=scores_text(request.continuations, logprobs),
            input_tokens=len(request.prompt.split()) * len(logprobs),
            output_tokens=0,
            model=self.model,
            latency_s=time.perf_counter() - start,
            cost_usd=0.0,
            logprobs=tuple(logprobs),
        )
