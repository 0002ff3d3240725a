"""Claude through the official ``anthropic`` SDK (the ``llm`` extra).

The SDK is imported only when a client is built (it takes ~2 s). Retries with
backoff on rate limits (429), overload (529), server errors and timeouts are
the SDK's own, set by ``max_retries``. The key is read from the argument or
``ANTHROPIC_API_KEY`` and kept only inside the SDK client: it is never logged,
cached or written into results.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence

from agents.llm.base import Completion, LLMError, Message, MissingAPIKeyError, make_request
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
        try:
            response = self._client.messages.create(**kwargs)
        except self._anthropic.APIError as error:
            raise LLMError(f"Anthropic request failed ({type(error).__name__}): {error}") from error
        latency = time.perf_counter() - start
        text = "".join(
            getattr(block, "text", "") for block in response.content if block.type == "text"
        )
        n_in, n_out = response.usage.input_tokens, response.usage.output_tokens
        return Completion(
            text=text,
            input_tokens=n_in,
            output_tokens=n_out,
            model=response.model or self.model,
            latency_s=latency,
            cost_usd=cost_usd(self.model, n_in, n_out, self._prices),
        )
