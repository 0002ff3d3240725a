"""The one protocol every LLM client speaks, and the errors they raise.

A client turns a chat request into a :class:`Completion`. Methods see only
this protocol, so any backend (a hosted API, a local server, a script, a cache)
plugs in without the method knowing which.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Protocol, runtime_checkable

Message = dict[str, str]
ROLES = ("user", "assistant")


@dataclass(frozen=True)
class Completion:
    """One response, with what it cost. ``cost_usd`` is None when the model has no known price."""

    text: str
    input_tokens: int
    output_tokens: int
    model: str
    latency_s: float
    cost_usd: float | None
    cached: bool = False

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Scores(Completion):
    """Log-likelihoods of continuations of one prompt (SayCan's scoring); ``text`` lists them."""

    logprobs: tuple[float, ...] = ()


@dataclass(frozen=True)
class Request:
    """Everything that determines a response: what the cache keys on."""

    messages: tuple[tuple[str, str], ...]
    system: str | None
    max_tokens: int
    stop: tuple[str, ...] | None

    def to_dict(self) -> dict[str, Any]:
        return {
            "messages": [{"role": r, "content": c} for r, c in self.messages],
            "system": self.system,
            "max_tokens": self.max_tokens,
            "stop": None if self.stop is None else list(self.stop),
        }


@runtime_checkable
class LLMClient(Protocol):
    """``complete(messages, *, system=None, max_tokens=1024, stop=None) -> Completion``."""

    model: str

    def complete(
        self,
        messages: Sequence[Message],
        *,
        system: str | None = None,
        max_tokens: int = 1024,
        stop: Sequence[str] | None = None,
    ) -> Completion: ...


@dataclass(frozen=True)
class ScoreRequest:
    """How likely is each continuation after ``prompt``: what a scoring cache keys on."""

    prompt: str
    continuations: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"score": {"prompt": self.prompt, "continuations": list(self.continuations)}}


@runtime_checkable
class LogprobScorer(Protocol):
    """A client that can also score continuations by token log-probabilities.

    ``can_score`` is False where the backend turned out to have no
    log-probabilities; methods then fall back to what needs only ``complete``.
    """

    can_score: bool

    def score(self, prompt: str, continuations: Sequence[str]) -> Scores: ...


#: The longest answer a client accepts, in characters (a runaway or hostile server's
#: answer goes no further: not into a parser, a cache entry or a results row).
MAX_ANSWER_CHARS = 1_000_000


class LLMError(RuntimeError):
    """A request that could not be answered; the message says why."""


class ServiceError(LLMError):
    """The service refused the request, or could not be reached through every retry.

    ``status`` is the last HTTP status, or None when no answer came at all.
    """

    def __init__(self, message: str, status: int | None = None):
        super().__init__(message)
        self.status = status


class BadResponseError(LLMError):
    """The service answered, but not with a well-formed answer (or with one too large)."""


class MissingAPIKeyError(LLMError):
    """No key was given and none is in the environment."""


class ReplayMissError(LLMError):
    """A replay-only cache was asked something it never recorded."""


class ScoringUnsupportedError(LLMError):
    """The backend cannot give token log-probabilities of a given text."""


def make_request(
    messages: Sequence[Message],
    system: str | None = None,
    max_tokens: int = 1024,
    stop: Sequence[str] | None = None,
) -> Request:
    """Validated, hashable form of a request; bad input fails here, before any call is paid for."""
    if isinstance(messages, (str, bytes)) or not isinstance(messages, Sequence):
        raise ValueError("messages must be a list of {'role', 'content'} dicts")
    if not messages:
        raise ValueError("messages must not be empty")
    items = []
    for i, message in enumerate(messages):
        if not isinstance(message, dict) or set(message) != {"role", "content"}:
            raise ValueError(f"message {i} must be a dict with exactly 'role' and 'content'")
        role, content = message["role"], message["content"]
        if role not in ROLES:
            raise ValueError(f"message {i} has role {role!r}; expected one of {ROLES}")
        if not isinstance(content, str):
            raise ValueError(f"message {i} content must be a string")
        items.append((role, content))
    if items[0][0] != "user":
        raise ValueError("the first message must come from the user")
    if system is not None and not isinstance(system, str):
        raise ValueError("system must be a string or None")
    if not isinstance(max_tokens, int) or isinstance(max_tokens, bool) or max_tokens < 1:
        raise ValueError(f"max_tokens must be a positive integer, not {max_tokens!r}")
    stops = None
    if stop is not None:
        if isinstance(stop, str) or not all(isinstance(s, str) and s for s in stop):
            raise ValueError("stop must be a list of non-empty strings")
        stops = tuple(stop)
    return Request(tuple(items), system, max_tokens, stops)


def make_score_request(prompt: str, continuations: Sequence[str]) -> ScoreRequest:
    """Validated form of a scoring request."""
    if not isinstance(prompt, str) or not prompt:
        raise ValueError("prompt must be a non-empty string")
    if isinstance(continuations, str) or not isinstance(continuations, Sequence):
        raise ValueError("continuations must be a list of strings")
    if not continuations or not all(isinstance(c, str) and c for c in continuations):
        raise ValueError("continuations must be a non-empty list of non-empty strings")
    return ScoreRequest(prompt, tuple(continuations))


def scores_text(continuations: Sequence[str], logprobs: Sequence[float]) -> str:
    """The readable form of scores kept in traces: one ``continuation: log p`` line each."""
    pairs = zip(continuations, logprobs, strict=True)
    return "\n".join(f"{c.strip()}: {lp:.4f}" for c, lp in pairs)


# A header name, what joins it to its value (": ", "=", '": "'), then the value: the
# quantifiers cannot overlap, so the scan stays linear on hostile bodies.
_SECRET_FIELD = re.compile(
    r"(authorization|x-api-key|api[-_]?key)([\"']?\s{0,3}[:=]\s{0,3}[\"']?)"
    r"((?:bearer\s{1,3})?)[^\s\"',;}]*",
    re.IGNORECASE,
)


def redact(text: str, *secrets: str | None) -> str:
    """``text`` without the given secrets or any Authorization / x-api-key value.

    For server error bodies before they go into an error message: a proxy or a
    misconfigured server may echo the request's headers back.
    """
    for secret in secrets:
        if secret:
            text = text.replace(secret, "[redacted]")
    return _SECRET_FIELD.sub(lambda m: f"{m.group(1)}{m.group(2)}{m.group(3)}[redacted]", text)


def short(text: str, limit: int = 200) -> str:
    """One line of at most ``limit`` characters, for an error message."""
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def token_count(value: Any, field: str) -> int:
    """A usage count from a server's answer, which may be missing, a float or a string."""
    if value is None:
        return 0
    if isinstance(value, bool):
        raise BadResponseError(f"token count {field} is a boolean")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise BadResponseError(f"token count {field} is {short(repr(value), 40)}") from None
    if not math.isfinite(number) or number < 0 or number != int(number):
        raise BadResponseError(f"token count {field} is {short(repr(value), 40)}")
    return int(number)


def answer_text(value: Any) -> str:
    """The answer's text, checked: a string (None counts as empty) within MAX_ANSWER_CHARS."""
    if value is None:
        return ""
    if not isinstance(value, str):
        raise BadResponseError(f"the answer's text is a {type(value).__name__}, not a string")
    if len(value) > MAX_ANSWER_CHARS:
        raise BadResponseError(
            f"the answer has {len(value):,} characters, more than the cap of {MAX_ANSWER_CHARS:,}"
        )
    return value
