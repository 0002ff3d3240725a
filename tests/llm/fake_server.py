"""A loopback HTTP server that answers from a queue, for testing the network clients."""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


class Raw(bytes):
    """A body sent as these bytes, not as JSON."""


class Truncated(bytes):
    """A body whose Content-Length promises more than these bytes: the connection then closes."""


class FakeServer:
    """Serves queued ``(status, body[, delay_s])`` answers on 127.0.0.1, recording requests.

    ``body`` is JSON data, :class:`Raw` or :class:`Truncated` bytes, or a function
    of the recorded request (path, headers, body) returning one of those, or a
    ``(status, body)`` pair.
    With ``default`` set, an empty queue answers with it instead of a 500.
    """

    def __init__(self, default: tuple | None = None, port: int = 0):
        self.answers: list[tuple] = []
        self.default = default
        self.requests: list[dict] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                length = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(length) or b"{}")
                request = {"path": self.path, "headers": dict(self.headers), "body": body}
                server.requests.append(request)
                fallback = server.default or (500, {})
                status, answer, *delay = server.answers.pop(0) if server.answers else fallback
                if delay:
                    time.sleep(delay[0])
                if callable(answer):
                    answer = answer(request)
                    if isinstance(answer, tuple):  # the function chose the status too
                        status, answer = answer
                payload = answer if isinstance(answer, bytes) else json.dumps(answer).encode()
                promised = len(payload) + (1000 if isinstance(answer, Truncated) else 0)
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(promised))
                self.end_headers()
                self.wfile.write(payload)
                if isinstance(answer, Truncated):
                    self.close_connection = True

            def log_message(self, *args):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", port), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self) -> FakeServer:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


def anthropic_message(text: str, model: str = "claude-sonnet-4-5", n_in=11, n_out=7) -> dict:
    return {
        "id": "msg_test",
        "type": "message",
        "role": "assistant",
        "model": model,
        "content": [{"type": "text", "text": text}],
        "stop_reason": "end_turn",
        "stop_sequence": None,
        "usage": {"input_tokens": n_in, "output_tokens": n_out},
    }


def chat_completion(text: str, model: str = "local-model", n_in=5, n_out=3) -> dict:
    return {
        "id": "cmpl-test",
        "object": "chat.completion",
        "model": model,
        "choices": [{"index": 0, "message": {"role": "assistant", "content": text}}],
        "usage": {"prompt_tokens": n_in, "completion_tokens": n_out},
    }


def echo_completion(texts: list[str], chunk: int = 3, model: str = "local-model") -> dict:
    """A legacy completions answer echoing each text in ``chunk``-character tokens.

    Each echoed token's log-probability is ``-0.1 * len(token)`` (the first, as
    real servers do, has none), then one generated token follows.
    """
    choices = []
    for i, text in enumerate(texts):
        tokens = [text[k : k + chunk] for k in range(0, len(text), chunk)] + ["!"]
        offsets = [k for k in range(0, len(text), chunk)] + [len(text)]
        logprobs = [None] + [-0.1 * len(t) for t in tokens[1:-1]] + [-5.0]
        choices.append(
            {
                "index": i,
                "text": text + "!",
                "logprobs": {"tokens": tokens, "token_logprobs": logprobs, "text_offset": offsets},
            }
        )
    n_in = sum(len(t) for t in texts) // chunk
    return {
        "object": "text_completion",
        "model": model,
        "choices": choices,
        "usage": {"prompt_tokens": n_in, "completion_tokens": len(texts)},
    }
