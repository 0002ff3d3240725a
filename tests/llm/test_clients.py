"""The LLM clients, against scripts and loopback servers (never a real service)."""

from __future__ import annotations

import json
import multiprocessing
import os

import pytest

from agents.llm import (
    CachedClient,
    Completion,
    LLMError,
    MissingAPIKeyError,
    ReplayMissError,
    ScoringUnsupportedError,
    ScriptedClient,
    cost_usd,
    make_client,
    make_request,
)
from tests.llm.fake_server import (
    FakeServer,
    anthropic_message,
    chat_completion,
    echo_completion,
)

USER = [{"role": "user", "content": "Go to the kitchen, then the bedroom."}]
FAKE_KEY = "sk-test-not-a-real-key-0123456789"


# --- requests and the scripted client ------------------------------------------------


@pytest.mark.parametrize(
    "messages, fragment",
    [
        ([], "must not be empty"),
        ("hello", "list of"),
        ([{"role": "user"}], "exactly 'role' and 'content'"),
        ([{"role": "robot", "content": "x"}], "has role 'robot'"),
        ([{"role": "assistant", "content": "x"}], "first message must come from the user"),
        ([{"role": "user", "content": 3}], "content must be a string"),
    ],
)
def test_bad_messages_are_rejected_before_any_call(messages, fragment):
    client = ScriptedClient(["never sent"])
    with pytest.raises(ValueError, match=fragment):
        client.complete(messages)
    assert client.calls == []


def test_bad_options_are_rejected():
    with pytest.raises(ValueError, match="max_tokens"):
        make_request(USER, max_tokens=0)
    with pytest.raises(ValueError, match="stop"):
        make_request(USER, stop="END")


def test_scripted_client_answers_in_order_and_records_requests():
    client = ScriptedClient(["first", "second END ignored"])
    assert client.complete(USER, system="be brief").text == "first"
    reply = client.complete(USER, max_tokens=20, stop=["END"])
    assert reply.text == "second "
    assert reply.cost_usd == 0.0 and reply.model == "scripted"
    assert [c["system"] for c in client.calls] == ["be brief", None]
    assert client.calls[1]["max_tokens"] == 20 and client.calls[1]["stop"] == ["END"]
    with pytest.raises(LLMError, match="no response left for call 3 \\(it was given 2\\)"):
        client.complete(USER)


def test_scripted_client_with_a_function():
    client = ScriptedClient(lambda request: request.messages[-1][1].upper())
    assert client.complete(USER).text == USER[0]["content"].upper()


# --- prices -----------------------------------------------------------------------------


def test_cost_from_the_price_table():
    assert cost_usd("claude-sonnet-4-5-20250929", 1_000_000, 0) == pytest.approx(3.0)
    assert cost_usd("gpt-4", 1000, 1000) == pytest.approx(0.09)
    assert cost_usd("my-local-llama", 10, 10) is None
    assert cost_usd("mine", 2_000_000, 0, prices={"mine": (0.5, 1.0)}) == pytest.approx(1.0)


# --- Anthropic, against a loopback Messages server -------------------------------------------


def test_anthropic_client_round_trip(monkeypatch):
    from agents.llm import AnthropicClient

    monkeypatch.delenv("ANTHROPIC_API_KEY", raising=False)
    with FakeServer() as server:
        server.answers.append((200, anthropic_message("['finally', 'enter(Kitchen)']")))
        client = AnthropicClient("claude-sonnet-4-5", api_key=FAKE_KEY, base_url=server.url)
        reply = client.complete(USER, system="translate", max_tokens=50, stop=["\n\n"])
    assert reply.text == "['finally', 'enter(Kitchen)']"
    assert (reply.input_tokens, reply.output_tokens) == (11, 7)
    assert reply.cost_usd == pytest.approx((11 * 3 + 7 * 15) / 1e6)
    sent = server.requests[0]
    assert sent["path"] == "/v1/messages"
    assert sent["body"]["model"] == "claude-sonnet-4-5"
    assert sent["body"]["system"] == "translate"
    assert sent["body"]["stop_sequences"] == ["\n\n"]
    assert sent["body"]["messages"] == USER
    assert FAKE_KEY not in repr(client)


def test_anthropic_client_retries_overload_then_succeeds():
    from agents.llm import AnthropicClient

    overloaded = {"type": "error", "error": {"type": "overloaded_error", "message": "busy"}}
    with FakeServer() as server:
        server.answers += [(529, overloaded), (429, overloaded), (200, anthropic_message("ok"))]
        client = AnthropicClient("claude-haiku-4-5", api_key=FAKE_KEY, base_url=server.url)
        client._client = client._client.with_options(max_retries=3)
        assert client.complete(USER).text == "ok"
    assert len(server.requests) == 3


def test_anthropic_client_gives_up_with_a_clear_error():
    from agents.llm import AnthropicClient

    overloaded = {"type": "error", "error": {"type": "overloaded_error", "message": "busy"}}
    with FakeServer() as server:
        server.answers += [(529, overloaded)]
        client = AnthropicClient(
            "claude-haiku-4-5", api_key=FAKE_KEY, base_url=server.url, max_retries=0
        )
        with pytest.raises(LLMError, match="Anthropic request failed"):
            client.complete(USER)


def test_anthropic_client_times_out_then_retries():
    from agents.llm import AnthropicClient

    with FakeServer() as server:
        server.answers += [(200, anthropic_message("late"), 2.0), (200, anthropic_message("ok"))]
        client = AnthropicClient(
            "claude-haiku-4-5", api_key=FAKE_KEY, base_url=server.url, timeout=0.5, max_retries=1
        )
        assert client.complete(USER).text == "ok"
        server.answers += [(200, anthropic_message("late"), 2.0)]
        client = AnthropicClient(
            "claude-haiku-4-5", api_key=FAKE_KEY, base_url=server.url, timeout=0.5, max_retries=0
        )
        with pytest.raises(LLMError, match="Timeout"):
            client.complete(USER)


def test_anthropic_client_without_key(monkeypatch):
    from agents.llm import AnthropicClient

    monkeypatch.delenv("ANTHROPIC_API_KEY", raising=False)
    with pytest.raises(MissingAPIKeyError, match="ANTHROPIC_API_KEY"):
        AnthropicClient("claude-sonnet-4-5")
    with pytest.raises(MissingAPIKeyError):
        make_client("anthropic:claude-sonnet-4-5")


@pytest.mark.skipif(not os.environ.get("ANTHROPIC_API_KEY"), reason="needs a real API key")
def test_anthropic_for_real():
    reply = make_client("anthropic:claude-haiku-4-5").complete(
        [{"role": "user", "content": "Answer with the single word: yes"}], max_tokens=5
    )
    assert "yes" in reply.text.lower()


# --- OpenAI-compatible, against a loopback chat-completions server --------------------------


def test_openai_compatible_round_trip_and_retry():
    with FakeServer() as server:
        server.answers += [(503, {}), (200, chat_completion("hello"))]
        client = make_client(f"openai:{server.url}/v1#local-model")
        client.backoff_s = 0.01
        reply = client.complete(USER, system="sys", stop=["END"])
    assert reply.text == "hello" and (reply.input_tokens, reply.output_tokens) == (5, 3)
    assert reply.cost_usd is None  # a local model has no price
    body = server.requests[-1]["body"]
    assert body["messages"][0] == {"role": "system", "content": "sys"}
    assert body["stop"] == ["END"] and server.requests[-1]["path"] == "/v1/chat/completions"


def test_openai_compatible_reports_failure():
    with FakeServer() as server:
        server.answers += [(400, {"error": "bad request"})]
        client = make_client(f"openai:{server.url}/v1#m")
        with pytest.raises(LLMError, match="HTTP 400"):
            client.complete(USER)
    assert len(server.requests) == 1  # a client error is not retried


def test_openai_compatible_scores_continuations_from_echoed_logprobs():
    prompt, continuations = "Next step:", [" enter(Kitchen)", " done"]
    texts = [prompt + c for c in continuations]
    with FakeServer() as server:
        server.answers.append((200, echo_completion(texts)))
        client = make_client(f"openai:{server.url}/v1#local-model")
        scores = client.score(prompt, continuations)
    body = server.requests[-1]["body"]
    assert server.requests[-1]["path"] == "/v1/completions"
    assert body["prompt"] == texts and body["echo"] is True and body["logprobs"] >= 1
    # 3-character tokens from offset 9 (": e" straddles the boundary) to the text's end;
    # the generated token is not counted.
    expected = [sum(-0.1 * len(text[k : k + 3]) for k in range(9, len(text), 3)) for text in texts]
    assert scores.logprobs == pytest.approx(expected)
    assert scores.logprobs[0] < scores.logprobs[1]  # the longer continuation is less likely
    assert "enter(Kitchen): " in scores.text and scores.input_tokens > 0


@pytest.mark.parametrize(
    "answer", [(400, {"error": "echo is not supported"}), (200, chat_completion("no logprobs"))]
)
def test_openai_compatible_without_logprobs_says_so_once(answer):
    with FakeServer() as server:
        server.answers.append(answer)
        client = make_client(f"openai:{server.url}/v1#m")
        assert client.can_score
        with pytest.raises(ScoringUnsupportedError):
            client.score("Next:", [" a", " b"])
        assert not client.can_score
        with pytest.raises(ScoringUnsupportedError):
            client.score("Next:", [" a", " b"])
    assert len(server.requests) == 1  # the second refusal costs no request


def test_scripted_scorer_and_bad_scoring_requests():
    client = ScriptedClient([], scorer=lambda prompt, options: [-len(o) for o in options])
    assert client.can_score and not ScriptedClient([]).can_score
    assert client.score("p", [" ab", " a"]).logprobs == (-3.0, -2.0)
    assert client.calls == [{"score": {"prompt": "p", "continuations": [" ab", " a"]}}]
    with pytest.raises(ValueError, match="non-empty list"):
        client.score("p", [])
    with pytest.raises(ScoringUnsupportedError):
        ScriptedClient([]).score("p", [" a"])
    with pytest.raises(LLMError, match="1 scores for 2"):
        ScriptedClient([], scorer=lambda p, o: [0.0]).score("p", [" a", " b"])


# --- record / replay -------------------------------------------------------------------------


def test_cache_records_then_replays_without_calls(tmp_path):
    live = ScriptedClient(["answer one", "answer two"], model="claude-sonnet-4-5")
    cache = CachedClient(live, tmp_path)
    first = cache.complete(USER)
    again = cache.complete(USER)
    other = cache.complete(USER, system="different")
    assert len(live.calls) == 2
    assert (first.text, again.text, other.text) == ("answer one", "answer one", "answer two")
    assert again.cached and again.cost_usd == 0.0
    replay = make_client(f"replay:{tmp_path}")
    assert replay.model == "claude-sonnet-4-5"
    assert replay.complete(USER, system="different").text == "answer two"
    with pytest.raises(ReplayMissError, match="no recorded answer"):
        replay.complete([{"role": "user", "content": "never asked"}])


def test_cache_records_and_replays_scores(tmp_path):
    live = ScriptedClient([], model="m", scorer=lambda p, o: [-1.0, -2.0])
    cache = CachedClient(live, tmp_path)
    assert cache.can_score
    first = cache.score("p", [" a", " b"])
    again = cache.score("p", [" a", " b"])
    assert len(live.calls) == 1 and again.cached and again.logprobs == first.logprobs
    replay = make_client(f"replay:{tmp_path}")
    assert replay.can_score and replay.score("p", [" a", " b"]).logprobs == (-1.0, -2.0)
    with pytest.raises(ReplayMissError):
        replay.score("p", [" a", " c"])
    plain = tmp_path / "plain"
    CachedClient(ScriptedClient(["x"], model="m"), plain).complete(USER)
    assert not make_client(f"replay:{plain}").can_score  # nothing scored: SayCan rates by prompt


def test_cache_never_stores_the_key(tmp_path):
    from agents.llm import AnthropicClient

    with FakeServer() as server:
        server.answers.append((200, anthropic_message("fine")))
        client = AnthropicClient("claude-sonnet-4-5", api_key=FAKE_KEY, base_url=server.url)
        CachedClient(client, tmp_path).complete(USER)
    stored = "".join(p.read_text() for p in tmp_path.rglob("*") if p.is_file())
    assert "fine" in stored and FAKE_KEY not in stored


def test_replay_directory_errors(tmp_path):
    with pytest.raises(ReplayMissError, match="does not exist"):
        make_client(f"replay:{tmp_path / 'missing'}")
    (tmp_path / "model-a").mkdir()
    (tmp_path / "model-b").mkdir()
    with pytest.raises(ValueError, match="exactly one model"):
        make_client(f"replay:{tmp_path}")
    assert make_client(f"replay:{tmp_path}#model-b").model == "model-b"


def test_corrupt_cache_entry_is_reported(tmp_path):
    cache = CachedClient(ScriptedClient(["x"]), tmp_path)
    cache.complete(USER)
    path = cache.path_for(make_request(USER))
    path.write_text("{not json")
    with pytest.raises(LLMError, match="unreadable cache entry"):
        cache.complete(USER)


def _record(directory: str, index: int) -> str:
    client = CachedClient(ScriptedClient(lambda r: f"worker {index}"), directory)
    return client.complete(USER).text


def test_parallel_workers_share_a_cache(tmp_path):
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        answers = pool.starmap(_record, [(str(tmp_path), i) for i in range(8)])
    files = [p for p in tmp_path.rglob("*.json")]
    assert len(files) == 1  # one request, one entry, no temporary leftovers
    entry = json.loads(files[0].read_text())
    assert entry["completion"]["text"] in answers
    assert not list(tmp_path.rglob(".tmp-*"))


# --- spec strings ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "spec, fragment",
    [
        ("claude", "malformed LLM spec"),
        ("nope:x", "unknown LLM kind 'nope'"),
        ("openai:http://localhost:8080/v1", "expected openai:URL#MODEL"),
        ("openai:localhost#m", "must start with http"),
        ("scripted:/definitely/missing.json", "cannot read"),
    ],
)
def test_bad_specs(spec, fragment):
    with pytest.raises(ValueError, match=fragment):
        make_client(spec)


def test_scripted_spec_and_cache_dir(tmp_path):
    script = tmp_path / "responses.json"
    script.write_text(json.dumps(["one"]))
    client = make_client(f"scripted:{script}", cache_dir=str(tmp_path / "cache"))
    assert isinstance(client, CachedClient)
    assert client.complete(USER).text == "one"
    assert isinstance(client.complete(USER), Completion)  # second answer from the cache
    (tmp_path / "bad.json").write_text('{"a": 1}')
    with pytest.raises(ValueError, match="JSON list of strings"):
        make_client(f"scripted:{tmp_path / 'bad.json'}")
