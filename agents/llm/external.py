"""Backends where someone outside the program is the model: a person at a terminal, or files.

``human`` shows each prompt on the terminal and reads the typed answer, ended by
a line holding a single ``.``; ``files:DIR`` writes each request to
``DIR/req-NNN.json`` and waits for the answer in ``DIR/resp-NNN.txt``, so an
agent that cannot be reached over HTTP (or a person with an editor) can drive
any method. Both speak the one client protocol, so a recording cache, the
trace and ``autotamp eval`` treat them like any other backend.

No tokenizer sees these texts: token counts are 0 and the cost is unknown (None).
"""

from __future__ import annotations

import io
import json
import os
import re
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from agents.llm.client import Completion, LLMError, Message, Request, make_request

END_OF_ANSWER = "."


class AnswerTimeoutError(LLMError):
    """No answer arrived within the backend's time limit."""


class ExternalClient:
    """The shared part: validate and number each request, wait for its answer, wrap it."""

    model: str

    def __init__(self, model: str):
        if not isinstance(model, str) or not model.strip():
            raise ValueError("the model name must be a non-empty string")
        self.model = model
        self.requests = 0

    def complete(
        self,
        messages: Sequence[Message],
        *,
        system: str | None = None,
        max_tokens: int = 1024,
        stop: Sequence[str] | None = None,
    ) -> Completion:
        request = make_request(messages, system, max_tokens, stop)
        start = time.perf_counter()
        self.requests += 1
        text = self.answer(request)
        for marker in request.stop or ():
            text = text.split(marker, 1)[0]
        return Completion(
            text=text,
            input_tokens=0,
            output_tokens=0,
            model=self.model,
            latency_s=time.perf_counter() - start,
            cost_usd=None,
        )

    def answer(self, request: Request) -> str:
        raise NotImplementedError


class HumanClient(ExternalClient):
    """A person types the answers: the prompt is shown, the answer ends at a line ``.``.

    ``input``/``output`` default to standard input and standard error; where
    standard input is not readable (a worker process of ``autotamp eval``, whose
    stdin is ``/dev/null``), to the controlling terminal ``/dev/tty``.
    """

    def __init__(
        self, *, input: TextIO | None = None, output: TextIO | None = None, model: str = "human"
    ):
        super().__init__(model)
        self._input, self._output = input, output

    def _streams(self) -> tuple[TextIO, TextIO]:
        if self._input is None:
            stdin = sys.stdin
            if _readable(stdin):
                self._input, self._output = stdin, self._output or sys.stderr
            else:
                try:
                    # Kept open for the session: one answer after another comes from there.
                    reader = open("/dev/tty")  # noqa: SIM115
                    writer = open("/dev/tty", "w")  # noqa: SIM115
                except OSError as error:
                    raise LLMError(
                        "the human backend needs a terminal or answers on standard input, and "
                        f"neither is available here ({error}); run it from a terminal"
                    ) from None
                self._input, self._output = reader, self._output or writer
        return self._input, self._output or sys.stderr

    def answer(self, request: Request) -> str:
        source, sink = self._streams()
        turn = (len(request.messages) + 1) // 2
        sink.write(f"\n===== request {self.requests} to {self.model} (turn {turn}) =====\n")
        if request.system:
            sink.write(f"[system]\n{request.system}\n")
        if len(request.messages) > 1:
            sink.write("(a follow-up in the same conversation: your last answer came before it)\n")
        sink.write(request.messages[-1][1].rstrip("\n") + "\n")
        sink.write(
            f"===== type the answer; end it with a line holding a single '{END_OF_ANSWER}'\n"
        )
        sink.flush()
        lines: list[str] = []
        while True:
            line = source.readline()
            if not line:  # end of input
                if not lines:
                    raise LLMError("the human backend's input ended before an answer was typed")
                break
            if line.rstrip("\r\n") == END_OF_ANSWER:
                break
            lines.append(line.rstrip("\r\n"))
        return "\n".join(lines)


def _readable(stream: TextIO | None) -> bool:
    """A stream someone can type into or pipe answers through (not closed, not ``/dev/null``)."""
    if stream is None or stream.closed:
        return False
    try:
        return not os.path.samestat(os.fstat(stream.fileno()), os.stat(os.devnull))
    except (OSError, ValueError, io.UnsupportedOperation):
        return True  # an in-memory stream


_NUMBERED = re.compile(r"^(?:req|resp)-(\d+)\.(?:json|txt)$")


class FilesClient(ExternalClient):
    """Requests as ``DIR/req-NNN.json``, answers read from ``DIR/resp-NNN.txt``.

    Numbers are claimed atomically (the request is written to a temporary file
    and hard-linked to its name, which fails if the name is taken), so several
    workers may share a directory. A request file holds ``number``, ``model``,
    ``messages``, ``system``, ``max_tokens``, ``stop``, ``prompt`` (the last
    message) and ``answer_file``. Write the answer elsewhere and rename it into
    place; a file that is still growing is read only once two reads agree. No
    answer within ``timeout`` seconds raises :class:`AnswerTimeoutError`.
    """

    def __init__(
        self,
        directory: str | os.PathLike,
        *,
        timeout: float = 1800.0,
        poll: float = 0.2,
        model: str = "files",
    ):
        super().__init__(model)
        if not (isinstance(timeout, (int, float)) and timeout > 0):
            raise ValueError(f"timeout must be a positive number of seconds, not {timeout!r}")
        if not (isinstance(poll, (int, float)) and poll > 0):
            raise ValueError(f"poll must be a positive number of seconds, not {poll!r}")
        self.root = Path(directory)
        self.root.mkdir(parents=True, exist_ok=True)
        self.timeout = float(timeout)
        self.poll = float(poll)

    def answer(self, request: Request) -> str:
        number, answer_path = self._post(request)
        deadline = time.monotonic() + self.timeout
        last: str | None = None
        while True:
            if answer_path.exists():
                try:
                    text = answer_path.read_text()
                except OSError as error:
                    raise LLMError(f"cannot read {str(answer_path)!r}: {error.strerror}") from None
                if text == last:
                    return text
                last = text
            elif time.monotonic() >= deadline:
                raise AnswerTimeoutError(
                    f"no answer to request {number} in {str(answer_path)!r} "
                    f"after {self.timeout:g} s"
                )
            time.sleep(self.poll)

    def _post(self, request: Request) -> tuple[int, Path]:
        fd, tmp = tempfile.mkstemp(dir=self.root, prefix=".req-", suffix=".tmp")
        try:
            number = self._next_number()
            while True:
                name = f"{number:03d}"
                entry = {
                    "number": number,
                    "model": self.model,
                    **request.to_dict(),
                    "prompt": request.messages[-1][1],
                    "answer_file": f"resp-{name}.txt",
                }
                with open(fd, "w", closefd=False) as handle:
                    handle.seek(0)
                    handle.truncate()
                    json.dump(entry, handle, indent=1, ensure_ascii=False)
                answer = self.root / f"resp-{name}.txt"
                if not answer.exists():
                    try:
                        os.link(tmp, self.root / f"req-{name}.json")
                        return number, answer
                    except FileExistsError:
                        pass
                number += 1
        finally:
            os.close(fd)
            Path(tmp).unlink(missing_ok=True)

    def _next_number(self) -> int:
        taken = [int(m.group(1)) for p in self.root.iterdir() if (m := _NUMBERED.match(p.name))]
        return max(taken, default=0) + 1


__all__ = ["END_OF_ANSWER", "AnswerTimeoutError", "ExternalClient", "FilesClient", "HumanClient"]
