"""Any server speaking the OpenAI chat-completions protocol: llama.cpp, vLLM, Ollama, hosted.

Uses only the standard library, so local models need no extra package. Retries
with exponential backoff on 429, 5xx and timeouts. The key (argument or
``OPENAI_API_KEY``; local servers usually need none) goes only into the
request header.

``score`` gives SayCan its token log-likelihoods through the completions
endpoint with ``echo`` and ``logprobs`` (vLLM serves it; many servers and
hosted chat models do not): the first refusal sets ``can_score`` to False and
raises :class:`ScoringUnsupportedError`, so callers fall back once.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request
from collections.abc import Mapping, Sequence
from typing import Any

from agents.llm.base import (
    Completion,
    LLMError,
    Message,
    Scores,
    ScoringUnsupportedError,
    make_request,
    make_score_request,
    scores_text,
)
from agents.llm.pricing import cost_usd

RETRY_STATUS = {408, 409, 429, 500, 502, 503, 504, 529}
#: Answers to a scoring request that mean "this server cannot score", not "try again".
UNSUPPORTED_STATUS = {400, 404, 405, 422, 501}


class _HTTPFailure(LLMError):
    def __init__(self, message: str, status: int | None):
        super().__init__(message)
        self.status = status


class OpenAICompatibleClient:
    def __init__(
        self,
        base_url: str,
        model: str,
        *,
        api_key: str | None = None,
        timeout: float = 120.0,
        max_retries: int = 6,
        backoff_s: float = 1.0,
        prices: Mapping[str, tuple[float, float]] | None = None,
    ):
        if not base_url.startswith(("http://", "https://")):
            raise ValueError(f"base_url must start with http:// or https://, not {base_url!r}")
        if not model:
            raise ValueError("OpenAICompatibleClient needs a model name")
        self.base_url = base_url.rstrip("/")
        self.model = model
        self._key = api_key or os.environ.get("OPENAI_API_KEY")
        self.timeout = timeout
        self.max_retries = max_retries
        self.backoff_s = backoff_s
        self._prices = prices
        self.can_score = True

    def __repr__(self) -> str:  # never shows the key
        return f"OpenAICompatibleClient({self.base_url!r}, model={self.model!r})"

    def complete(
        self,
        messages: Sequence[Message],
        *,
        system: str | None = None,
        max_tokens: int = 1024,
        stop: Sequence[str] | None = None,
    ) -> Completion:
        request = make_request(messages, system, max_tokens, stop)
        chat = request.to_dict()["messages"]
        if request.system is not None:
            chat = [{"role": "system", "content": request.system}, *chat]
        body: dict = {"model": self.model, "messages": chat, "max_tokens": request.max_tokens}
        if request.stop:
            body["stop"] = list(request.stop)
        start = time.perf_counter()
        data = self._post("/chat/completions", body)
        latency = time.perf_counter() - start
        try:
            text = data["choices"][0]["message"]["content"] or ""
        except (KeyError, IndexError, TypeError):
            raise LLMError(f"malformed chat-completions response: {str(data)[:200]}") from None
        return self._reply(Completion, data, text, latency)

    def score(self, prompt: str, continuations: Sequence[str]) -> Scores:
        """Sum of the token log-probabilities of each continuation after ``prompt``."""
        request = make_score_request(prompt, continuations)
        if not self.can_score:
            raise ScoringUnsupportedError(f"{self.base_url} gives no prompt log-probabilities")
        texts = [request.prompt + c for c in request.continuations]
        body = {
            "model": self.model,
            "prompt": texts,
            "max_tokens": 1,
            "echo": True,
            "logprobs": 1,
            "temperature": 0,
        }
        start = time.perf_counter()
        try:
            data = self._post("/completions", body)
            logprobs = _continuation_logprobs(data, len(request.prompt), texts)
        except _HTTPFailure as error:
            if error.status not in UNSUPPORTED_STATUS:
                raise
            self.can_score = False
            raise ScoringUnsupportedError(f"{self.base_url} cannot score: {error}") from None
        except ScoringUnsupportedError:
            self.can_score = False
            raise
        latency = time.perf_counter() - start
        text = scores_text(request.continuations, logprobs)
        return self._reply(Scores, data, text, latency, logprobs=tuple(logprobs))

    def _reply(
        self, kind: type[Completion], data: dict, text: str, latency: float, **extra: Any
    ) -> Completion:
        """The answer with its token counts and cost, from the server's ``usage``."""
        usage = data.get("usage") or {}
        n_in = int(usage.get("prompt_tokens", 0))
        n_out = int(usage.get("completion_tokens", 0))
        return kind(
            text=text,
            input_tokens=n_in,
            output_tokens=n_out,
            model=data.get("model") or self.model,
            latency_s=latency,
            cost_usd=cost_usd(self.model, n_in, n_out, self._prices),
            **extra,
        )

    def _post(self, path: str, body: dict) -> dict:
        headers = {"Content-Type": "application/json"}
        if self._key:
            headers["Authorization"] = f"Bearer {self._key}"
        payload = json.dumps(body).encode()
        last, status = "", None
        for attempt in range(self.max_retries + 1):
            if attempt:
                time.sleep(self.backoff_s * 2 ** (attempt - 1))
            req = urllib.request.Request(self.base_url + path, payload, headers, method="POST")
            try:
                with urllib.request.urlopen(req, timeout=self.timeout) as response:
                    return json.loads(response.read().decode())
            except urllib.error.HTTPError as error:
                last = f"HTTP {error.code}: {error.read()[:200].decode(errors='replace')}"
                status = error.code
                if error.code not in RETRY_STATUS:
                    break
            except (urllib.error.URLError, TimeoutError, ConnectionError) as error:
                last, status = f"{type(error).__name__}: {error}", None
            except json.JSONDecodeError as error:
                raise LLMError(f"{self.base_url}{path} did not answer JSON: {error}") from None
        raise _HTTPFailure(f"request to {self.base_url}{path} failed: {last}", status)


def _continuation_logprobs(data: dict, prefix: int, texts: list[str]) -> list[float]:
    """Per text, the summed log-probabilities of its tokens after the first ``prefix`` characters.

    Reads the legacy completions ``logprobs`` block (``tokens``, ``token_logprobs``,
    ``text_offset``). A token straddling the boundary counts with the continuation;
    the generated token (past the echoed text) does not.
    """
    try:
        choices = sorted(data["choices"], key=lambda c: c.get("index", 0))
        if len(choices) != len(texts):
            raise ValueError(f"{len(choices)} choices for {len(texts)} prompts")
        out = []
        for choice, text in zip(choices, texts, strict=True):
            block = choice["logprobs"]
            total = 0.0
            rows = zip(block["tokens"], block["token_logprobs"], block["text_offset"], strict=True)
            for token, logprob, offset in rows:
                if offset >= len(text) or offset + len(token) <= prefix:
                    continue
                if logprob is None:
                    raise ValueError("a continuation token has no log-probability")
                total += float(logprob)
            out.append(total)
        return out
    except (KeyError, TypeError, ValueError) as error:
        raise ScoringUnsupportedError(
            f"the completions answer has no usable echoed log-probabilities ({error})"
        ) from None
