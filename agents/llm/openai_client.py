"""Any server speaking the OpenAI chat-completions protocol: llama.cpp, vLLM, Ollama, hosted.

Uses only the standard library, so local models need no extra package. Retries
with exponential backoff on 429, 5xx, timeouts and bodies cut short. Every
other misbehaviour of a server (a body that is not UTF-8 JSON, fields of the
wrong type, an answer over ``MAX_ANSWER_CHARS``) is a :class:`BadResponseError`.
The key (argument or ``OPENAI_API_KEY``; local servers usually need none)
goes only into the request header, and is cut out of any error body quoted
in a message.

``score`` gives SayCan its token log-likelihoods through the completions
endpoint with ``echo`` and ``logprobs`` (vLLM serves it; many servers and
hosted chat models do not): the first refusal sets ``can_score`` to False and
raises :class:`ScoringUnsupportedError`, so callers fall back once.
"""

from __future__ import annotations

import http.client
import json
import os
import time
import urllib.error
import urllib.request
from collections.abc import Mapping, Sequence
from typing import Any

from agents.llm.client import (
    MAX_ANSWER_CHARS,
    BadResponseError,
    Completion,
    Message,
    Scores,
    ScoringUnsupportedError,
    ServiceError,
    answer_text,
    make_request,
    make_score_request,
    redact,
    scores_text,
    short,
    token_count,
)
from agents.llm.pricing import cost_usd

RETRY_STATUS = {408, 409, 429, 500, 502, 503, 504, 529}
#: Answers to a scoring request that mean "this server cannot score", not "try again".
UNSUPPORTED_STATUS = {400, 404, 405, 422, 501}
#: Largest body read from a server: the answer cap plus room for JSON escapes and fields.
MAX_BODY_BYTES = 4 * MAX_ANSWER_CHARS + 65536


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
            content = data["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            shown = short(redact(json.dumps(data), self._key))
            raise BadResponseError(f"malformed chat-completions answer: {shown}") from None
        return self._reply(Completion, data, answer_text(content), latency)

    def ping(self) -> None:
        """One one-token request with one retry: is the server up and serving the model?"""
        body = {"model": self.model, "messages": [{"role": "user", "content": "ping"}]}
        self._post("/chat/completions", {**body, "max_tokens": 1}, retries=1)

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
        except ServiceError as error:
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
        if not isinstance(usage, dict):
            raise BadResponseError(f"'usage' is a {type(usage).__name__}, not an object")
        n_in = token_count(usage.get("prompt_tokens"), "prompt_tokens")
        n_out = token_count(usage.get("completion_tokens"), "completion_tokens")
        model = data.get("model")
        return kind(
            text=text,
            input_tokens=n_in,
            output_tokens=n_out,
            model=model if isinstance(model, str) and model else self.model,
            latency_s=latency,
            cost_usd=cost_usd(self.model, n_in, n_out, self._prices),
            **extra,
        )

    def _post(self, path: str, body: dict, retries: int | None = None) -> dict:
        """The server's JSON object for ``body``, retrying what may pass; raises LLMError kinds."""
        headers = {"Content-Type": "application/json"}
        if self._key:
            headers["Authorization"] = f"Bearer {self._key}"
        payload = json.dumps(body).encode()
        where = f"{self.base_url}{path}"
        last, status = "", None
        for attempt in range((self.max_retries if retries is None else retries) + 1):
            if attempt:
                time.sleep(self.backoff_s * 2 ** (attempt - 1))
            req = urllib.request.Request(where, payload, headers, method="POST")
            try:
                with urllib.request.urlopen(req, timeout=self.timeout) as response:
                    raw = _read_capped(response)
            except urllib.error.HTTPError as error:
                detail = error.read(2000).decode(errors="replace")
                last, status = f"HTTP {error.code}: {short(redact(detail, self._key))}", error.code
                if error.code not in RETRY_STATUS:
                    break
                continue
            except (urllib.error.URLError, http.client.HTTPException, OSError) as error:
                # refused, reset, timed out, or a body cut short (IncompleteRead): may pass
                reason = getattr(error, "reason", error)
                last, status = f"{type(error).__name__}: {short(str(reason))}", None
                continue
            return self._decode(raw, where)
        raise ServiceError(f"request to {where} failed: {last}", status)

    def _decode(self, raw: bytes, where: str) -> dict:
        if len(raw) > MAX_BODY_BYTES:
            raise BadResponseError(f"{where} answered more than {MAX_BODY_BYTES:,} bytes")
        try:
            data = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            raise BadResponseError(f"{where} answered a body that is not UTF-8") from None
        except json.JSONDecodeError as error:
            raise BadResponseError(f"{where} did not answer JSON ({error.msg})") from None
        if not isinstance(data, dict):
            raise BadResponseError(f"{where} answered a JSON {type(data).__name__}, not an object")
        return data


def _read_capped(response: http.client.HTTPResponse) -> bytes:
    """The body, at most MAX_BODY_BYTES + 1 of it; IncompleteRead when it was cut short."""
    if response.length is None:  # chunked: read up to the cap
        return response.read(MAX_BODY_BYTES + 1)
    if response.length > MAX_BODY_BYTES:  # refused by its announced size, never read
        raise BadResponseError(f"the server announced a body of {response.length:,} bytes")
    return response.read()  # raises IncompleteRead if the connection closes early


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
