"""LLM spec strings, parsed in one place for the command line and ``make_agent``.

``anthropic:MODEL``, ``openai:URL#MODEL``, ``replay:DIR`` (or ``replay:DIR#MODEL``),
``scripted:FILE`` (a JSON list of response strings), ``human`` (or ``human#NAME``: a
person types the answers) and ``files:DIR`` (or ``files:DIR?timeout=S#NAME``: requests
as files in DIR, answers read back from files). ``#NAME`` names the model in results
and caches.
"""

from __future__ import annotations

import json
from pathlib import Path

from agents.llm.anthropic_client import AnthropicClient  # the SDK loads on first use only
from agents.llm.cache import CachedClient
from agents.llm.client import LLMClient
from agents.llm.external import FilesClient, HumanClient
from agents.llm.openai_client import OpenAICompatibleClient
from agents.llm.scripted import ScriptedClient

SPEC_FORMS = (
    "anthropic:MODEL, openai:URL#MODEL, replay:DIR[#MODEL], scripted:FILE, "
    "human[#NAME], files:DIR[?timeout=S][#NAME]"
)


def is_interactive(spec: str | LLMClient) -> bool:
    """Whether the spec is answered at one terminal (so only one case may run at a time)."""
    return isinstance(spec, str) and spec.partition("#")[0] == "human"


def make_client(
    spec: str | LLMClient, *, cache_dir: str | None = None, max_retries: int | None = None
) -> LLMClient:
    """The client a spec names; with ``cache_dir``, wrapped in a recording cache.

    ``max_retries`` overrides a network client's retries of transient failures.
    """
    if not isinstance(spec, str):
        if not hasattr(spec, "complete"):
            raise ValueError(f"an LLM must be a client object or a spec string ({SPEC_FORMS})")
        client = spec
    else:
        client = _from_string(spec, {} if max_retries is None else {"max_retries": max_retries})
    if cache_dir is not None and not _is_replay(client):
        client = CachedClient(client, cache_dir)
    return client


def _is_replay(client: object) -> bool:
    return getattr(client, "mode", None) == "replay"


def _from_string(spec: str, network: dict) -> LLMClient:
    if is_interactive(spec):
        name = spec.partition("#")[2]
        return HumanClient(model=name) if name else HumanClient()
    kind, sep, rest = spec.partition(":")
    if not sep or not rest:
        raise ValueError(f"malformed LLM spec {spec!r}; expected one of: {SPEC_FORMS}")
    if kind == "anthropic":
        return AnthropicClient(rest, **network)
    if kind == "openai":
        url, hash_, model = rest.rpartition("#")
        if not hash_ or not url or not model:
            raise ValueError(f"malformed LLM spec {spec!r}; expected openai:URL#MODEL")
        return OpenAICompatibleClient(url, model, **network)
    if kind == "replay":
        directory, _, model = rest.partition("#")
        return CachedClient(None, directory, mode="replay", model=model or None)
    if kind == "scripted":
        path = Path(rest)
        try:
            responses = json.loads(path.read_text())
        except OSError as error:
            raise ValueError(f"scripted spec: cannot read {rest!r}: {error.strerror}") from None
        except json.JSONDecodeError as error:
            raise ValueError(f"scripted spec: {rest!r} is not JSON: {error}") from None
        if not isinstance(responses, list) or not all(isinstance(r, str) for r in responses):
            raise ValueError(f"scripted spec: {rest!r} must hold a JSON list of strings")
        return ScriptedClient(responses)
    if kind == "files":
        return _files_client(spec, rest)
    raise ValueError(f"unknown LLM kind {kind!r} in {spec!r}; expected one of: {SPEC_FORMS}")


def _files_client(spec: str, rest: str) -> LLMClient:
    place, _, name = rest.partition("#")
    directory, query, options = place.partition("?")
    if not directory:
        raise ValueError(f"malformed LLM spec {spec!r}; expected files:DIR[?timeout=S][#NAME]")
    kwargs: dict = {"model": name} if name else {}
    if query:
        key, _, value = options.partition("=")
        try:
            seconds = float(value)
        except ValueError:
            seconds = None
        if key != "timeout" or seconds is None or not seconds > 0:
            raise ValueError(
                f"malformed option {options!r} in {spec!r}; the one option is timeout=SECONDS"
            )
        kwargs["timeout"] = seconds
    return FilesClient(directory, **kwargs)
