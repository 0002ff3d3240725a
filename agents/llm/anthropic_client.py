"""Claude through the official ``anthropic`` SDK (the ``llm`` extra).

The SDK is imported only when a client is built (it takes ~2 s). Retries with
backoff on rate limits (429), overload (529), server errors and timeouts are
the SDK's own, set by ``max_retries``. The key is read from the argument or
``ANTHROPIC_API_KEY`` and kept only inside the SDK client: it is never logged,
cached or written into results, and server bodies quoted in error messages
have it (and any Authorization / x-api-key value) cut out. Every failure is
an :class:`LLMError` kind: :class:`ServiceError` when the service refused or
could not be reached, :class:`BadResponseError` when its answer is malformed
or longer than ``MAX_ANSWER_CHARS``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence

from agents.llm.client import (
    BadResponseError,
    Completion,
    Message,
    MissingAPIKeyError,
    ServiceError,
    answer_text,
    make_request,
    redact,
    short,
    token_count,
)
from agents.llm.pricing import cost_usd


class AnthropicClient:
    def __init__(
        self,
        model: str,
        *,
        api_key: str | None = None,
        base_url: str | None = None,
        timeout: float = 120.0,
        max_retries: int = 6,
        prices: Mapping[str, tuple[float, float]] | None = None,
    ):
        if not model:
            raise ValueError("AnthropicClient needs a model name, e.g. 'claude-sonnet-4-5'")
        key = api_key or os.environ.get("ANTHROPIC_API_KEY")
        if not key:
            raise MissingAPIKeyError(
                "no Anthropic API key: set ANTHROPIC_API_KEY or pass api_key=..."
            )
        try:
            import anthropic
        except ImportError:
            raise ImportError(
                "the Anthropic client needs the 'anthropic' package: pip install 'autotamp[llm]'"
            ) from None
        self._anthropic = anthropic
        self._client = anthropic.Anthropic(
            api_key=key, base_url=base_url, timeout=timeout, max_retries=max_retries
        )
        self.model = model
        self._prices = prices

    def __repr__(self) -> str:  # never shows the key
        return f"AnthropicClient(model={self.model!r})"

    def complete(
        self,
        messages: Sequence[Message],
        *,
        system: str | None = None,
        max_tokens: int = 1024,
        stop: Sequence[str] | None = None,
    ) -> Completion:
        request = make_request(messages, system, max_tokens, stop)
        kwargs: dict = {
            "model": self.model,
            "max_tokens": request.max_tokens,
            "messages": request.to_dict()["messages"],
        }
        if request.system is not None:
            kwargs["system"] = request.system
        if request.stop:
            kwargs["stop_sequences"] = list(request.stop)
        start = time.perf_counter()
        response = self._create(self._client, kwargs)
        latency = time.perf_counter() - start
        try:
            parts = [answer_text(b.text) for b in response.content if b.type == "text"]
            n_in = token_count(response.usage.input_tokens, "input_tokens")
            n_out = token_count(response.usage.output_tokens, "output_tokens")
            model = response.model
        except (AttributeError, TypeError) as error:
            detail = short(str(error), 80)
            raise BadResponseError(f"malformed Anthropic answer ({detail})") from None
        return Completion(
            text=answer_text("".join(parts)),
            input_tokens=n_in,
            output_tokens=n_out,
            model=model if isinstance(model, str) and model else self.model,
            latency_s=latency,
            cost_usd=cost_usd(self.model, n_in, n_out, self._prices),
        )

    def ping(self) -> None:
        """One one-token request with one retry: is the service up and the model known?"""
        request = {"role": "user", "content": "ping"}
        self._create(
            self._client.with_options(max_retries=1),
            {"model": self.model, "max_tokens": 1, "messages": [request]},
        )

    def _create(self, client: object, kwargs: dict) -> object:
        """``messages.create`` with every failure turned into a short, key-free LLMError."""
        api = self._anthropic
        key = self._client.api_key
        try:
            return client.messages.create(**kwargs)
        except api.APIStatusError as error:
            detail = short(redact(str(error.message), key))
            name = type(error).__name__
            raise ServiceError(
                f"Anthropic request failed ({name}, HTTP {error.status_code}): {detail}",
                error.status_code,
            ) from None
        except api.APIResponseValidationError as error:
            detail = short(redact(str(error.message), key))
            raise BadResponseError(f"malformed Anthropic answer: {detail}") from None
        except api.APIError as error:  # no answer: refused, reset, timed out, cut short
            detail = short(redact(str(error), key))
            raise ServiceError(
                f"Anthropic request failed ({type(error).__name__}): {detail}"
            ) from None
        except (ValueError, TypeError, UnicodeDecodeError) as error:  # a body the SDK cannot read
            detail = short(redact(str(error), key), 120)
            raise BadResponseError(f"unreadable Anthropic answer: {detail}") from None
