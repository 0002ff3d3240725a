"""Runs that outages, full disks and concurrent runs cannot corrupt.

Fake LLM services on 127.0.0.1 only; every wait is bounded.
"""

from __future__ import annotations

import itertools
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from autotamp.eval.errors import is_error
from autotamp.eval.lock import DirectoryBusyError, RunLock
from autotamp.eval.runner import RunStopped, execute
from autotamp.eval.store import ResultStore, settled
from autotamp.eval.tables import Report
from autotamp_envs import dataset
from planners.stl import parse, to_preorder
from tests.eval.test_eval import cli, keyed
from tests.llm.fake_server import FakeServer, anthropic_message, chat_completion

TRANSLATE = ["--method", "translate", "--scenario", "HouseWorld1", "--no-pictures"]


def jobs(n: int) -> list[dict]:
    return [{"method": "m", "scenario": "s", "case": i, "model": None} for i in range(n)]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def reference_answers(request: dict) -> dict:
    """A perfect translator: the reference formula of the case whose instruction is asked."""
    prompt = request["body"]["messages"][-1]["content"]
    for case in dataset.load("HouseWorld1")[:8]:
        if case.instruction in prompt:
            return chat_completion(f"STL: {to_preorder(parse(case.reference_stl))}")
    return chat_completion("STL: F enter(Kitchen)")


def slowing_after(n: int, seconds: float):
    """``reference_answers`` that sleeps ``seconds`` before each answer after the n-th."""
    calls = itertools.count(1)

    def answer(request: dict) -> dict:
        if next(calls) > n:
            time.sleep(seconds)
        return reference_answers(request)

    return answer


def translator_service(port: int) -> FakeServer:
    return FakeServer(default=(200, reference_answers), port=port)


def settled_rows(out: Path) -> list[dict]:
    return settled(ResultStore(out / "results.jsonl").rows())


# --- the runner's parts ------------------------------------------------------------------


def test_error_rows_keep_their_kind_and_are_retried(tmp_path):
    store = ResultStore(tmp_path / "r.jsonl")
    with pytest.raises(RunStopped, match="3 pairs in a row could not run"):
        execute(jobs(6), "tests.eval.jobs:service_down", store, error_streak=3)
    errors = list(store.rows())
    assert len(errors) == 3 and all(r["error_kind"] == "llm" for r in errors)
    assert store.done() == set()  # errors are not done: the next run retries them
    execute(jobs(6), "tests.eval.jobs:square", store, workers=2)
    final = settled(store.rows())
    assert len(final) == 6 and not any(is_error(r) for r in final)


def test_crash_and_disk_errors_are_kinds(tmp_path):
    store = ResultStore(tmp_path / "r.jsonl")
    execute(jobs(1), "tests.eval.jobs:disk_full", store)
    crash = [{"method": "m", "scenario": "s", "case": 5, "model": None, "crash": True}]
    execute(crash, "tests.eval.jobs:square", store)
    assert [r["error_kind"] for r in store.rows()] == ["disk", "worker_crash"]


def test_a_results_file_that_cannot_be_written_stops_the_run(tmp_path):
    class FullDisk(ResultStore):
        def append(self, row):
            raise OSError(28, "No space left on device")

    with pytest.raises(RunStopped, match="No space left"):
        execute(jobs(4), "tests.eval.jobs:square", FullDisk(tmp_path / "r.jsonl"))


def test_report_leaves_errors_out_and_counts_them():
    base = {"method": "translate", "scenario": "HouseWorld1", "model": "m"}
    rows = [
        {**base, "case": 0, "success": True},
        {**base, "case": 1, "success": False},
        {**base, "case": 2, "success": False, "error": "x", "error_kind": "llm"},
        {**base, "case": 3, "success": False, "error": "x", "error_kind": "llm"},
        {**base, "case": 3, "success": True},  # retried: the result counts, not the error
        {**base, "case": 0, "success": True},  # a duplicate of an earlier result counts once
    ]
    report = Report(rows)
    assert "66.7% (2/3)" in report.markdown() and "1 missing (errors)" in report.markdown()
    assert "1 pair could not run" in report.markdown()


def test_lock_names_its_holder(tmp_path):
    with RunLock(tmp_path), pytest.raises(DirectoryBusyError, match=f"pid {os.getpid()}"):
        RunLock(tmp_path).acquire()
    with RunLock(tmp_path):  # released: free again
        pass


# --- the command, end to end -------------------------------------------------------------


def test_dead_service_stops_before_the_first_pair(tmp_path):
    out = tmp_path / "run"
    url = f"openai:http://127.0.0.1:{free_port()}/v1#m"
    start = time.monotonic()
    done = cli("eval", *TRANSLATE, "--cases", "0:2", "--llm", url, "--out", str(out))
    assert time.monotonic() - start < 60
    assert done.returncode == 1
    assert "does not answer, nothing run" in done.stderr and "Traceback" not in done.stderr
    assert not (out / "results.jsonl").exists() or not settled_rows(out)


@pytest.mark.slow
def test_service_killed_mid_run_then_back_gives_the_uninterrupted_result(tmp_path):
    port = free_port()
    spec = f"openai:http://127.0.0.1:{port}/v1#local-model"
    args = [*TRANSLATE, "--cases", "0:6", "--llm", spec, "--llm-retries", "1", "--workers", "1"]
    interrupted, clean = tmp_path / "interrupted", tmp_path / "clean"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    # After its first answers (the pre-flight call and two pairs) the service slows down, so
    # that the run cannot finish before the test takes the service away, however fast the
    # machine is.
    with FakeServer(default=(200, slowing_after(3, 0.5)), port=port):
        proc = subprocess.Popen(
            [sys.executable, "-m", "autotamp.cli", "eval", *args, "--out", str(interrupted)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        results = interrupted / "results.jsonl"
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if results.exists() and len(results.read_bytes().splitlines()) >= 2:
                break
            time.sleep(0.05)
    # the service is gone now: the remaining pairs cannot run
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 1, stderr
    rows = settled_rows(interrupted)
    errors = [r for r in rows if is_error(r)]
    assert errors and all(r["error_kind"] == "llm" for r in errors)
    assert "could not run (llm:" in stderr.splitlines()[-1]
    n_ok = len(rows) - len(errors)
    assert f"/{n_ok})" in stdout and f"{len(errors)} missing (errors)" in stdout
    with translator_service(port):
        resumed = cli("eval", *args, "--out", str(interrupted))
        uninterrupted = cli("eval", *args, "--out", str(clean))
    assert resumed.returncode == 0 and uninterrupted.returncode == 0, resumed.stderr
    assert "missing" not in resumed.stdout
    final = {k: v for k, v in keyed(interrupted).items() if "error_kind" not in v}
    assert len(final) == 6 and final == keyed(clean)
    assert "(6/6)" in resumed.stdout and "(6/6)" in uninterrupted.stdout


def test_replay_miss_is_an_error_not_a_failure(tmp_path):
    replay = tmp_path / "replay" / "m"
    replay.mkdir(parents=True)
    (replay / ("0" * 64 + ".json")).write_text("{}")  # an answer to another request
    out = tmp_path / "run"
    done = cli(
        "eval", *TRANSLATE, "--cases", "0:2", "--llm", f"replay:{replay.parent}", "--out", str(out)
    )
    assert done.returncode == 1 and "replay_miss: 2" in done.stderr
    assert [r["error_kind"] for r in settled_rows(out)] == ["replay_miss", "replay_miss"]


@pytest.mark.slow
def test_full_disk_for_episodes_is_a_disk_error_and_rerun_completes(tmp_path):
    out = tmp_path / "run"
    folder = out / "episodes" / "Wall" / "oracle-none"
    folder.mkdir(parents=True)
    (folder / "0000.tmp").symlink_to("/dev/full")  # every write there: ENOSPC
    args = ["eval", "--scenario", "Wall", "--cases", "0:2", "--no-pictures", "--out", str(out)]
    first = cli(*args)
    assert first.returncode == 1 and "disk: 1" in first.stderr.splitlines()[-1]
    kinds = {r["case"]: r.get("error_kind") for r in settled_rows(out)}
    assert kinds == {0: "disk", 1: None}
    (folder / "0000.tmp").unlink()
    assert cli(*args).returncode == 0
    assert not any(is_error(r) for r in settled_rows(out)) and len(settled_rows(out)) == 2


def test_a_second_concurrent_run_refuses_and_names_the_first(tmp_path):
    out = tmp_path / "run"
    args = ["eval", "--scenario", "Wall", "--cases", "0:6", "--workers", "1", "--no-pictures"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    first = subprocess.Popen(
        [sys.executable, "-m", "autotamp.cli", *args, "--out", str(out)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out / "run.lock").exists():
        time.sleep(0.05)
    while time.monotonic() < deadline and not (out / "run.lock").read_text():
        time.sleep(0.05)
    second = cli(*args, "--out", str(out))
    first.wait(timeout=300)
    assert second.returncode == 2
    assert f"in use by another run (pid {first.pid}" in second.stderr
    assert len(second.stderr.strip().splitlines()) == 1
    lines = (out / "results.jsonl").read_text().splitlines()
    assert first.returncode == 0 and len(lines) == 6  # no pair run twice


@pytest.mark.slow
def test_resume_with_other_arguments_needs_force(tmp_path):
    out = tmp_path / "run"
    base = ["eval", "--scenario", "Wall", "--no-pictures", "--out", str(out)]
    assert cli(*base, "--cases", "0:1").returncode == 0
    refused = cli(*base, "--cases", "0:2")
    assert refused.returncode == 2 and "--cases '0:1' -> '0:2'" in refused.stderr
    assert "--force" in refused.stderr and len(refused.stderr.strip().splitlines()) == 1
    assert cli(*base, "--cases", "0:2", "--force").returncode == 0
    runs = json.loads((out / "command.json").read_text())["runs"]
    assert [r["settings"]["cases"] for r in runs] == ["0:1", "0:2"]
    assert cli(*base, "--cases", "0:2", "--workers", "1").returncode == 0  # same experiment


def test_unwritable_out_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    done = cli("eval", "--scenario", "Wall", "--cases", "0:1", "--out", str(blocker / "run"))
    assert done.returncode == 2 and "cannot write to --out" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    readonly = cli("eval", "--scenario", "Wall", "--cases", "0:1", "--out", "/proc/autotamp-run")
    assert readonly.returncode == 2 and "cannot write to --out" in readonly.stderr


def test_misused_commands_give_one_line_and_status_2(tmp_path):
    for args in (
        ["eval", "--method", "translate", "--llm", "replay:/nonexistent", "--out", str(tmp_path)],
        [
            "eval",
            "--backend",
            "ray",
            "--ray-address",
            f"127.0.0.1:{free_port()}",
            "--scenario",
            "Wall",
            "--cases",
            "0:1",
            "--out",
            str(tmp_path / "ray"),
        ],
    ):
        done = cli(*args, timeout=120)
        assert done.returncode == 2, done.stderr
        assert "Traceback" not in done.stderr
        assert [line for line in done.stderr.splitlines() if "autotamp eval:" in line]


KEY = "sk-test-echoed-key-9f8e7d6c5b4a"


def echo_after_ping(kind: str):
    """Answers the one-token ping, then refuses every request quoting all its headers."""

    def respond(request: dict):
        if request["body"].get("max_tokens") == 1:
            ok = chat_completion("ok") if kind == "openai" else anthropic_message("ok")
            return 200, ok
        # the headers holding the key first, so no cut of a long message hides a leak
        items = sorted(request["headers"].items(), key=lambda kv: KEY not in kv[1])
        headers = json.dumps(dict(items))
        lines = " | ".join(f"{k}: {v}" for k, v in items)
        error = {"type": "authentication_error", "message": f"{lines} {headers}"}
        return 401, {"type": "error", "error": error}

    return respond


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["openai", "anthropic"])
def test_the_key_is_in_no_output_file(tmp_path, kind):
    out, cache = tmp_path / "run", tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    with FakeServer(default=(200, echo_after_ping(kind))) as server:
        if kind == "openai":
            spec, env["OPENAI_API_KEY"] = f"openai:{server.url}/v1#local-model", KEY
        else:
            spec, env["ANTHROPIC_API_KEY"] = "anthropic:claude-haiku-4-5", KEY
            env["ANTHROPIC_BASE_URL"] = server.url
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "autotamp.cli",
                "eval",
                *TRANSLATE,
                "--cases",
                "0:2",
                "--llm",
                spec,
                "--cache",
                str(cache),
                "--out",
                str(out),
                "--llm-retries",
                "0",
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        sent = server.requests
    assert len(sent) >= 3 and any(KEY in value for value in sent[-1]["headers"].values())
    assert done.returncode == 1 and "llm: 2" in done.stderr
    rows = settled_rows(out)
    assert all("HTTP 401" in r["error"] for r in rows)  # the server's refusal is reported
    files = [p for p in [*out.rglob("*"), *tmp_path.rglob("*")] if p.is_file()]
    assert any(p.name == "results.jsonl" for p in files)
    for path in files:
        assert KEY not in path.read_text(errors="replace"), path
    assert KEY not in done.stdout and KEY not in done.stderr
