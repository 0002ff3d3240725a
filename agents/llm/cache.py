"""Record and replay LLM answers on disk, so a rerun costs nothing and a run can be published.

Layout: ``DIR/<model>/<sha256 of the request>.json``, one file per request,
holding the request and the completion (never a key); scoring requests
(token log-probabilities, SayCan) go to ``DIR/<model>/scores/``. Files are written to a
temporary name and renamed into place, so parallel workers sharing a
directory never see a half-written entry; two workers racing on the same
request both succeed and one answer wins.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from agents.llm.client import (
    Completion,
    LLMClient,
    LLMError,
    Message,
    ReplayMissError,
    Request,
    ScoreRequest,
    Scores,
    make_request,
    make_score_request,
)

MODES = ("record", "replay")


def request_key(request: Request | ScoreRequest) -> str:
    canonical = json.dumps(request.to_dict(), sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(canonical.encode()).hexdigest()


def slug(text: str) -> str:
    """A name safe as one path component (a model's or a method's)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text) or "_"


class CachedClient:
    """Wraps a client: answers from ``directory`` when it can, else asks and records.

    ``mode="replay"`` never calls anything (``client`` may be None): a request
    that was not recorded raises :class:`ReplayMissError`. With no client, the
    model is read from the directory (it must hold exactly one model, or name
    one with ``model=``).
    """

    def __init__(
        self,
        client: LLMClient | None,
        directory: str | os.PathLike,
        *,
        mode: str = "record",
        model: str | None = None,
    ):
        if mode not in MODES:
            raise ValueError(f"cache mode must be one of {MODES}, not {mode!r}")
        if mode == "record" and client is None:
            raise ValueError("a recording cache needs a client to ask on a miss")
        self.root = Path(directory)
        self.client = client
        self.mode = mode
        self.model = model or (client.model if client is not None else self._recorded_model())
        self.hits = 0
        self.misses = 0

    def _recorded_model(self) -> str:
        if not self.root.is_dir():
            raise ReplayMissError(f"replay directory {str(self.root)!r} does not exist")
        models = sorted(p.name for p in self.root.iterdir() if p.is_dir())
        if len(models) != 1:
            found = ", ".join(models) or "none"
            raise ValueError(
                f"replay directory {str(self.root)!r} must hold exactly one model to replay "
                f"without naming one (found: {found}); use replay:DIR#MODEL"
            )
        return models[0]

    @property
    def can_score(self) -> bool:
        """Recording: whether the wrapped client can; replaying: whether scores were recorded."""
        if self.mode == "replay" or self.client is None:
            return (self.root / slug(self.model) / "scores").is_dir()
        return bool(getattr(self.client, "can_score", False))

    def ping(self) -> None:
        """Replaying: the model's folder holds answers; recording: the wrapped client's ping."""
        if self.mode == "record" and self.client is not None:
            ping = getattr(self.client, "ping", None)
            if ping is not None:
                ping()
            return
        folder = self.root / slug(self.model)
        if not folder.is_dir() or next(folder.glob("*.json"), None) is None:
            raise ReplayMissError(
                f"replay directory {str(self.root)!r} holds no recorded answers of {self.model}"
            )

    def path_for(self, request: Request | ScoreRequest) -> Path:
        folder = self.root / slug(self.model)
        if isinstance(request, ScoreRequest):
            folder = folder / "scores"
        return folder / f"{request_key(request)}.json"

    def complete(
        self,
        messages: Sequence[Message],
        *,
        system: str | None = None,
        max_tokens: int = 1024,
        stop: Sequence[str] | None = None,
    ) -> Completion:
        request = make_request(messages, system, max_tokens, stop)
        return self._answer(
            request,
            request.messages[-1][1],
            lambda client: client.complete(
                list(request.to_dict()["messages"]),
                system=request.system,
                max_tokens=request.max_tokens,
                stop=list(request.stop) if request.stop else None,
            ),
        )

    def score(self, prompt: str, continuations: Sequence[str]) -> Scores:
        request = make_score_request(prompt, continuations)
        return self._answer(
            request,
            request.prompt[-80:],
            lambda client: client.score(request.prompt, list(request.continuations)),
        )

    def _answer(
        self, request: Request | ScoreRequest, last: str, ask: Callable[[LLMClient], Completion]
    ) -> Completion:
        path = self.path_for(request)
        if path.exists():
            self.hits += 1
            return self._read(path, Scores if isinstance(request, ScoreRequest) else Completion)
        self.misses += 1
        if self.mode == "replay" or self.client is None:
            first = last[:80].replace("\n", " ")
            raise ReplayMissError(
                f"no recorded answer for this request to {self.model} in {str(self.root)!r} "
                f"(key {path.stem[:12]}, last message starts {first!r})"
            )
        completion = ask(self.client)
        self._write(path, request, completion)
        return completion

    def _read(self, path: Path, kind: type[Completion]) -> Completion:
        try:
            entry = json.loads(path.read_text())
            recorded = entry["completion"]
            if "logprobs" in recorded:
                recorded = {**recorded, "logprobs": tuple(recorded["logprobs"])}
            return kind(**{**recorded, "cost_usd": 0.0, "cached": True})
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise LLMError(f"unreadable cache entry {str(path)!r}: {error}") from None

    def _write(self, path: Path, request: Request | ScoreRequest, completion: Completion) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        entry = {"request": request.to_dict(), "completion": completion.to_dict()}
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        try:
            with os.fdopen(fd, "w") as handle:
                json.dump(entry, handle, indent=1, ensure_ascii=False)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
