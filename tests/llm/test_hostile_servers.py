"""Servers that misbehave: every answer becomes a result or an LLMError kind, never a leak.

Loopback fake servers only. Each misbehaviour seen from real proxies and
local model servers is served to both network clients.
"""

from __future__ import annotations

import json
import socket
import time

import pytest

from agents.llm import (
    MAX_ANSWER_CHARS,
    AnthropicClient,
    BadResponseError,
    CachedClient,
    OpenAICompatibleClient,
    ReplayMissError,
    ScriptedClient,
    ServiceError,
    make_client,
)
from agents.llm.client import redact
from tests.llm.fake_server import FakeServer, Raw, Truncated, anthropic_message, chat_completion

USER = [{"role": "user", "content": "Go to the kitchen."}]
KEY = "sk-test-hostile-0123456789abcdef"


def build(kind: str, url: str, retries: int = 0):
    if kind == "openai":
        return OpenAICompatibleClient(
            url + "/v1", "m", api_key=KEY, max_retries=retries, backoff_s=0.01
        )
    return AnthropicClient("claude-haiku-4-5", api_key=KEY, base_url=url, max_retries=retries)


def answer(kind: str, text) -> dict:
    return chat_completion(text) if kind == "openai" else anthropic_message(text)


def with_usage(kind: str, n_in, n_out) -> dict:
    body = answer(kind, "fine")
    if kind == "openai":
        body["usage"] = {"prompt_tokens": n_in, "completion_tokens": n_out}
    else:
        body["usage"] = {"input_tokens": n_in, "output_tokens": n_out}
    return body


KINDS = ("openai", "anthropic")
MISBEHAVIOUR = {
    "malformed JSON": lambda kind: Raw(b'{"choices": [oops'),
    "not UTF-8": lambda kind: Raw(b'{"text": "\xff\xfe\xfd"}'),
    "a JSON list": lambda kind: [answer(kind, "x")],
    "a JSON string": lambda kind: "hello",
    "integer text": lambda kind: answer(kind, 12345),
    "string token counts": lambda kind: with_usage(kind, "many", "2"),
    "negative token counts": lambda kind: with_usage(kind, -3, 1),
    "an answer over the cap": lambda kind: answer(kind, "x" * (MAX_ANSWER_CHARS + 1)),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("case", list(MISBEHAVIOUR))
def test_misbehaviour_is_a_bad_response_error_with_a_short_message(kind, case):
    with FakeServer() as server:
        server.answers.append((200, MISBEHAVIOUR[case](kind)))
        with pytest.raises(BadResponseError) as caught:
            build(kind, server.url).complete(USER)
    message = str(caught.value)
    assert 10 < len(message) < 300 and "\n" not in message
    error = caught.value  # no chained raw exception drags the body into a traceback
    assert error.__cause__ is None and (error.__context__ is None or error.__suppress_context__)


@pytest.mark.parametrize("kind", KINDS)
def test_truncated_body_is_retried(kind):
    cut = json.dumps(answer(kind, "first")).encode()[:30]
    with FakeServer() as server:
        server.answers += [(200, Truncated(cut)), (200, answer(kind, "second"))]
        assert build(kind, server.url, retries=2).complete(USER).text == "second"
    assert len(server.requests) == 2


@pytest.mark.parametrize("kind", KINDS)
def test_truncated_body_without_retries_is_a_service_error(kind):
    cut = json.dumps(answer(kind, "first")).encode()[:30]
    with FakeServer() as server:
        server.answers += [(200, Truncated(cut))]
        with pytest.raises(ServiceError):
            build(kind, server.url).complete(USER)


@pytest.mark.parametrize("kind", KINDS)
def test_an_answer_at_the_cap_is_accepted(kind):
    with FakeServer() as server:
        server.answers.append((200, answer(kind, "y" * MAX_ANSWER_CHARS)))
        assert len(build(kind, server.url).complete(USER).text) == MAX_ANSWER_CHARS


def echo_headers(request: dict) -> dict:
    """What a misconfigured proxy does: quote the request, headers and all, in its error."""
    headers = request["headers"]
    lines = "\n".join(f"{k}: {v}" for k, v in headers.items())
    return {
        "type": "error",
        "error": {"type": "authentication_error", "message": f"{lines} {json.dumps(headers)}"},
    }


@pytest.mark.parametrize("kind", KINDS)
def test_server_error_bodies_lose_the_key_and_auth_headers(kind):
    with FakeServer() as server:
        server.answers.append((401, echo_headers))
        with pytest.raises(ServiceError) as caught:
            build(kind, server.url).complete(USER)
        sent = server.requests[0]["headers"]
    assert any(KEY in v for v in sent.values())  # the key went out, in a header
    assert KEY not in str(caught.value) and "401" in str(caught.value)


@pytest.mark.parametrize(
    "text",
    [
        f"Authorization: Bearer {KEY}",
        '{"authorization": "Bearer abc.def"}',
        "{'X-Api-Key': 'abc.def'}",
        "x-api-key=abc.def; next",
        "api_key: abc.def",
    ],
)
def test_redact_removes_auth_values(text):
    cleaned = redact(text, KEY)
    assert KEY not in cleaned and "abc.def" not in cleaned and "[redacted]" in cleaned


def test_redact_is_linear_on_hostile_text():
    start = time.perf_counter()
    redact("authorization" * 100_000 + ":" + " " * 100_000, KEY)
    assert time.perf_counter() - start < 5


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.parametrize("kind", KINDS)
def test_ping_of_a_dead_service_fails_fast(kind):
    client = build(kind, f"http://127.0.0.1:{free_port()}", retries=6)
    start = time.monotonic()
    with pytest.raises(ServiceError):
        client.ping()
    assert time.monotonic() - start < 20  # one retry, not six


@pytest.mark.parametrize("kind", KINDS)
def test_ping_of_a_live_service_sends_one_small_request(kind):
    with FakeServer() as server:
        server.answers.append((200, answer(kind, "o")))
        build(kind, server.url).ping()
    assert len(server.requests) == 1 and server.requests[0]["body"]["max_tokens"] == 1


def test_replay_ping_checks_the_directory(tmp_path):
    (tmp_path / "m").mkdir()
    with pytest.raises(ReplayMissError, match="no recorded answers"):
        make_client(f"replay:{tmp_path}").ping()
    CachedClient(ScriptedClient(["x"], model="m"), tmp_path).complete(USER)
    make_client(f"replay:{tmp_path}").ping()


def test_max_retries_from_the_spec():
    client = make_client("openai:http://127.0.0.1:9/v1#m", max_retries=2)
    assert client.max_retries == 2
