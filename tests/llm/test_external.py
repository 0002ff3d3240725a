"""The backends where someone outside the program answers: ``files:DIR`` and ``human``."""

from __future__ import annotations

import io
import json
import os
import pty
import select
import sys
import threading
import time
from pathlib import Path

import pytest

from agents import make_agent
from agents.episode import make_env, run_episode
from agents.llm import AnswerTimeoutError, FilesClient, HumanClient, LLMError, make_client
from autotamp.cli import main
from autotamp.eval.store import ResultStore
from autotamp_envs import dataset
from planners.stl import parse, to_preorder

ROOT = Path(__file__).resolve().parents[2]
HOUSE = dataset.load("HouseWorld1")


def reference_answer(prompt: str) -> str:
    """The translation a perfect model gives: the reference formula of the case in the prompt."""
    task = prompt.split("===== Your task =====")[-1]
    instruction = task.split("Instruction: ")[1].splitlines()[0]
    start = task.split("agent_0: start ")[1].split(";")[0]
    case = next(c for c in HOUSE if c.instruction == instruction and f"{c.starts[0]}" in start)
    return f"Reading the task.\nSTL: {to_preorder(parse(case.reference_stl))}"


class Answerer(threading.Thread):
    """An external agent: answers every request file that appears in a directory."""

    def __init__(self, directory: Path, respond=reference_answer):
        super().__init__(daemon=True)
        self.directory, self.respond = directory, respond
        self.stop = threading.Event()
        self.answered: list[int] = []

    def run(self) -> None:
        while not self.stop.is_set():
            for request in sorted(self.directory.glob("req-*.json")):
                entry = json.loads(request.read_text())
                answer = self.directory / entry["answer_file"]
                if entry["number"] in self.answered or answer.exists():
                    continue
                tmp = answer.with_suffix(".part")
                tmp.write_text(self.respond(entry["prompt"]))
                os.replace(tmp, answer)
                self.answered.append(entry["number"])
            time.sleep(0.02)


def test_files_backend_driven_by_a_thread_runs_a_method(tmp_path):
    bridge = tmp_path / "bridge"
    answerer = Answerer(bridge.parent / "bridge")
    bridge.mkdir()
    answerer.start()
    try:
        agent = make_agent("translate", llm=f"files:{bridge}?timeout=60#bridge-model")
        outcome = run_episode(agent, make_env("HouseWorld1", agent), case=0)
    finally:
        answerer.stop.set()
    assert outcome["success"] and outcome["llm_calls"] == 1
    request = json.loads((bridge / "req-001.json").read_text())
    assert request["number"] == 1 and request["model"] == "bridge-model"
    assert request["answer_file"] == "resp-001.txt"
    assert request["messages"][-1]["content"] == request["prompt"]
    assert HOUSE[0].instruction in request["prompt"]
    assert (bridge / "resp-001.txt").read_text().startswith("Reading the task.")
    llm_event = next(e for e in agent.trace if e["kind"] == "llm")
    assert llm_event["model"] == "bridge-model" and llm_event["cost_usd"] is None


def test_files_backend_times_out_with_the_file_it_waited_for(tmp_path):
    client = make_client(f"files:{tmp_path}?timeout=0.3")
    assert isinstance(client, FilesClient) and client.model == "files" and client.timeout == 0.3
    start = time.monotonic()
    with pytest.raises(AnswerTimeoutError, match=r"no answer to request 1 in .*resp-001\.txt"):
        client.complete([{"role": "user", "content": "hello"}])
    assert time.monotonic() - start < 5
    assert (tmp_path / "req-001.json").exists()


def test_files_backend_numbers_are_unique_across_clients_and_skip_old_answers(tmp_path):
    (tmp_path / "resp-004.txt").write_text("an answer left from another run")
    clients = [FilesClient(tmp_path, timeout=30, poll=0.01) for _ in range(4)]
    answers: dict[int, str] = {}

    def ask(i: int) -> None:
        answers[i] = clients[i].complete([{"role": "user", "content": f"question {i}"}]).text

    answerer = Answerer(tmp_path, respond=lambda prompt: prompt.replace("question", "answer"))
    answerer.start()
    threads = [threading.Thread(target=ask, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    answerer.stop.set()
    assert answers == {i: f"answer {i}" for i in range(4)}
    numbers = sorted(json.loads(p.read_text())["number"] for p in tmp_path.glob("req-*.json"))
    assert len(numbers) == 4 and len(set(numbers)) == 4 and 4 not in numbers and min(numbers) >= 5


@pytest.mark.parametrize(
    "spec, problem",
    [
        ("files:", "malformed LLM spec"),
        ("files:d?timeout=-1", "the one option is timeout=SECONDS"),
        ("files:d?wait=3", "the one option is timeout=SECONDS"),
    ],
)
def test_files_spec_errors_name_the_problem(spec, problem, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=problem):
        make_client(spec)


def test_human_backend_through_stdin_shows_the_prompt_and_reads_until_a_dot():
    typed = io.StringIO(f"{reference_answer(_prompt_of_case(0))}\n.\nnot read\n")
    shown = io.StringIO()
    agent = make_agent("translate", llm=HumanClient(input=typed, output=shown))
    outcome = run_episode(agent, make_env("HouseWorld1", agent), case=0)
    assert outcome["success"]
    assert HOUSE[0].instruction in shown.getvalue()
    assert "end it with a line holding a single '.'" in shown.getvalue()
    assert typed.readline() == "not read\n"  # reading stopped at the '.' line
    assert next(e for e in agent.trace if e["kind"] == "llm")["model"] == "human"


def test_human_backend_reports_input_that_ends_before_an_answer():
    client = HumanClient(input=io.StringIO(""), output=io.StringIO())
    with pytest.raises(LLMError, match="input ended before an answer"):
        client.complete([{"role": "user", "content": "hello"}])
    partial = HumanClient(input=io.StringIO("STL: x\n"), output=io.StringIO())
    assert partial.complete([{"role": "user", "content": "hello"}]).text == "STL: x"


def _prompt_of_case(index: int) -> str:
    from agents.base import fill
    from agents.context import context_from_env

    env = make_env("HouseWorld1", make_agent("oracle"))
    env.reset(seed=0, options={"case": index})
    return fill("translate", environment=context_from_env(env).text)


def test_eval_with_the_files_backend_and_a_cache(tmp_path):
    bridge, cache, out = tmp_path / "bridge", tmp_path / "cache", tmp_path / "out"
    bridge.mkdir()
    answerer = Answerer(bridge)
    answerer.start()
    args = ["eval", "--method", "translate", "--scenario", "HouseWorld1", "--cases", "0,1"]
    args += ["--workers", "2", "--no-pictures", "--cache", str(cache)]
    try:
        code = main([*args, "--llm", f"files:{bridge}#bridge", "--out", str(out)])
    finally:
        answerer.stop.set()
    assert code == 0
    rows = list(ResultStore(out / "results.jsonl").rows())
    assert sorted(r["case"] for r in rows) == [0, 1]
    assert all(r["success"] and r["model"] == "bridge" for r in rows)
    assert len(list((cache / "bridge").glob("*.json"))) == 2  # recorded like any backend
    # The recording replays with no one answering.
    code = main([*args[:-2], "--llm", f"replay:{cache}", "--out", str(tmp_path / "again")])
    assert code == 0
    assert all(r["success"] for r in ResultStore(tmp_path / "again" / "results.jsonl").rows())


def test_eval_refuses_several_workers_for_the_human_backend(tmp_path, capsys):
    args = ["eval", "--method", "translate", "--scenario", "HouseWorld1", "--cases", "0"]
    assert main([*args, "--llm", "human", "--workers", "2", "--out", str(tmp_path)]) == 2
    assert "--workers 1" in capsys.readouterr().err


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")
def test_eval_with_the_human_backend_on_a_pseudo_terminal(tmp_path):
    """A person at a terminal: the eval worker shows the prompt there and reads the answer."""
    out = tmp_path / "out"
    answer = reference_answer(_prompt_of_case(0))
    pid, fd = pty.fork()
    if pid == 0:  # the child: `autotamp eval` with the pty as its terminal
        os.environ["PYTHONPATH"] = str(ROOT)
        os.chdir(ROOT)
        args = ["eval", "--method", "translate", "--scenario", "HouseWorld1", "--cases", "0"]
        args += ["--llm", "human", "--workers", "1", "--no-pictures", "--out", str(out)]
        os.execv(sys.executable, [sys.executable, "-m", "autotamp.cli", *args])
    seen = b""
    deadline = time.monotonic() + 300
    typed = False
    exited = None
    while exited is None and time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.5)
        if ready:
            try:
                chunk = os.read(fd, 65536)
            except OSError:  # the child closed the terminal
                chunk = b""
            if not chunk:
                break
            seen += chunk
        if not typed and b"end it with a line holding a single '.'" in seen:
            os.write(fd, (answer + "\n.\n").encode())
            typed = True
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            exited = status
    if exited is None:
        if time.monotonic() >= deadline:
            os.kill(pid, 9)
        _, exited = os.waitpid(pid, 0)
    os.close(fd)
    status = exited
    assert typed, seen.decode(errors="replace")[-2000:]
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, seen.decode(errors="replace")
    assert HOUSE[0].instruction.encode() in seen
    rows = list(ResultStore(out / "results.jsonl").rows())
    assert [(r.get("success"), r["model"], r.get("error")) for r in rows] == [(True, "human", None)]
