"""``autotamp eval`` and ``autotamp report`` end to end, on a few real cases."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from autotamp.cli import main
from autotamp.eval.store import ResultStore
from autotamp.eval.tables import Report
from autotamp_envs import dataset
from planners.stl import parse, to_preorder
from tests.budget import EVAL

ROOT = Path(__file__).resolve().parents[2]


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("ANTHROPIC_API_KEY", None)
    return subprocess.run(
        [sys.executable, "-m", "autotamp.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        cwd=ROOT,
    )


def rows(out: Path) -> list[dict]:
    return list(ResultStore(out / "results.jsonl").rows())


def keyed(out: Path) -> dict:
    """Rows by pair, without the fields that measure time (they differ run to run)."""
    timing = {"total_time_s", "planner_time_s", "llm_time_s"}
    return {
        (r["method"], r["scenario"], r["case"]): {k: v for k, v in r.items() if k not in timing}
        for r in rows(out)
    }


@pytest.fixture(scope="module")
def script(tmp_path_factory) -> Path:
    """Scripted answers: HouseWorld case 0's reference formula, as a translator writes it."""
    case = dataset.load("HouseWorld1")[0]
    answer = f"STL: {to_preorder(parse(case.reference_stl))}"
    path = tmp_path_factory.mktemp("llm") / "answers.json"
    path.write_text(json.dumps([answer, f"Verdict: correct\n{answer}"]))
    return path


def test_small_eval_two_methods(tmp_path, script):
    out = tmp_path / "run"
    code = main(
        [
            "eval",
            "--method",
            "oracle,translate",
            "--scenario",
            "HouseWorld1",
            "--cases",
            "0:2",
            "--llm",
            f"scripted:{script}",
            "--workers",
            "2",
            "--out",
            str(out),
            "--no-pictures",
        ]
    )
    assert code == 0
    got = rows(out)
    assert sorted((r["method"], r["case"]) for r in got) == [
        ("oracle", 0),
        ("oracle", 1),
        ("translate", 0),
        ("translate", 1),
    ]
    by = {(r["method"], r["case"]): r for r in got}
    assert by[("oracle", 0)]["success"] and by[("oracle", 1)]["success"]
    assert by[("translate", 0)]["success"]  # the scripted formula is case 0's reference
    assert by[("translate", 0)]["llm_calls"] == 1 and by[("oracle", 0)]["llm_calls"] == 0
    assert by[("oracle", 0)]["model"] is None and by[("translate", 0)]["model"] == "scripted"
    episode = json.loads((out / by[("translate", 0)]["episode"]).read_text())
    assert episode["trace"][0]["kind"] == "llm" and "STL:" in episode["trace"][0]["response"]
    # The table matches the JSONL.
    table = (out / "table.md").read_text()
    report = Report(got)
    assert table == report.markdown()
    oracle_ok = sum(r["success"] for r in got if r["method"] == "oracle")
    assert f"({oracle_ok}/2)" in table


def test_rerun_skips_finished_pairs(tmp_path):
    out = tmp_path / "run"
    args = ["eval", "--scenario", "Wall", "--cases", "0:2", "--out", str(out), "--no-pictures"]
    assert main(args) == 0
    first = (out / "results.jsonl").read_text()
    assert main(args) == 0
    assert (out / "results.jsonl").read_text() == first


@pytest.mark.slow
def test_resume_after_kill_matches_an_uninterrupted_run(tmp_path):
    # scenarios whose plans come from the search alone: no deadline cuts them short, so
    # equal inputs give equal rows whatever the machine's load (see docs/planner.md)
    crashed, clean = tmp_path / "crashed", tmp_path / "clean"
    args = [
        "eval",
        "--scenario",
        "HouseWorld1,Wall",
        "--cases",
        "0:4",
        "--workers",
        "2",
        "--no-pictures",
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "autotamp.cli", *args, "--out", str(crashed)],
        env=env,
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    results = crashed / "results.jsonl"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if results.exists() and len(results.read_bytes().splitlines()) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert 2 <= len(rows(crashed)) < 8
    assert cli(*args, "--out", str(crashed)).returncode == 0
    assert cli(*args, "--out", str(clean)).returncode == 0
    assert len(results.read_text().splitlines()) == 8
    assert keyed(crashed) == keyed(clean)


def test_replay_directory_reproduces_a_recorded_run(tmp_path, script):
    record, replay, cache = tmp_path / "record", tmp_path / "replay", tmp_path / "cache"
    base = [
        "eval",
        "--method",
        "autotamp",
        "--scenario",
        "HouseWorld1",
        "--cases",
        "0:2",
        "--no-pictures",
        "--workers",
        "1",
        *EVAL,
    ]
    # The script answers the translation, then AutoTAMP's semantic check keeps the formula.
    assert (
        main([*base, "--llm", f"scripted:{script}", "--cache", str(cache), "--out", str(record)])
        == 0
    )
    assert main([*base, "--llm", f"replay:{cache}", "--out", str(replay)]) == 0
    recorded, replayed = keyed(record), keyed(replay)
    assert recorded.keys() == replayed.keys()
    for key in recorded:
        a, b = recorded[key], replayed[key]
        assert a["success"] == b["success"] and a["final_stl"] == b["final_stl"]
        assert a["llm_calls"] == b["llm_calls"] and b["cost_usd"] == 0.0


def test_the_shipped_replay_directory_replays(tmp_path):
    """examples/replay (recorded by examples/record_replay.py) still matches every prompt."""
    out = tmp_path / "replay"
    code = main(
        [
            "eval",
            "--method",
            "translate,autotamp",
            "--scenario",
            "HouseWorld1,Wall",
            "--cases",
            "::150",
            "--llm",
            f"replay:{ROOT / 'examples' / 'replay'}",
            "--out",
            str(out),
            "--workers",
            "1",
            "--no-pictures",
            *EVAL,
        ]
    )
    assert code == 0
    found = rows(out)
    assert len(found) == 8
    for row in found:
        hint = "prompts changed? re-record with: python examples/record_replay.py"
        assert "error" not in row, f"{row['case_id']} {row['method']}: {row['error']} ({hint})"
        case = dataset.get(row["case_id"])
        assert parse(row["final_stl"]) == parse(case.reference_stl)
        assert row["llm_calls"] == (1 if row["method"] == "translate" else 2)
        assert row["cost_usd"] == 0.0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--method", "gpt5"], "unknown method 'gpt5'"),
        (["--scenario", "Moon"], "unknown scenario 'Moon'"),
        (["--cases", "1:x"], "malformed case selection '1:x'"),
        (["--cases", "::0"], "the step must not be 0"),
        (["--method", "autotamp"], "needs an LLM"),
        (["--method", "autotamp", "--llm", "anthropic:claude-sonnet-4-5"], "ANTHROPIC_API_KEY"),
        (["--llm", "nope:x"], "unknown LLM kind 'nope'"),
        (["--workers", "0"], "--workers must be at least 1"),
        (["--cases", ""], "empty case selection"),
        (["--cases", "400:"], "selects no case of Wall"),
        (["--cases", "Wall/i9/t01/p01/s1"], "no case 'Wall/i9/t01/p01/s1' in Wall"),
        (["--method", "saycan", "--llm", "replay:examples/replay"], "saycan is single-robot"),
        (["--progress-every", "0"], "--progress-every must be positive"),
        (["--planner-expansions", "0"], "--planner-expansions must be a positive number"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(args, fragment, tmp_path):
    if "--scenario" not in args:
        args = [*args, "--scenario", "Wall"]
    result = cli("eval", *args, "--out", str(tmp_path / "x"), timeout=120)
    assert result.returncode == 2
    message = result.stderr.strip().splitlines()
    assert len(message) == 1 and fragment in message[0], result.stderr


def test_negative_slices_and_case_ids_select_cases(tmp_path, capsys):
    out = tmp_path / "run"
    last = dataset.load("Wall")[-1]
    args = ["eval", "--scenario", "Wall", "--out", str(out), "--no-pictures", "--workers", "1"]
    assert main([*args, "--cases", "-1:"]) == 0
    assert [r["case_id"] for r in rows(out)] == [last.id]
    err = capsys.readouterr().err
    assert "1 pair, 0 done already, 1 to run" in err
    assert "ran 1 of 1 pairs" in err and "1 succeeded" in err
    # The same pair by its id (another --cases text: --force): nothing to run.
    assert main([*args, "--cases", last.id, "--force"]) == 0
    err = capsys.readouterr().err
    assert "nothing left to run: all 1 pairs were done already" in err
    assert len(rows(out)) == 1


def test_report_command_and_pictures(tmp_path):
    out = tmp_path / "run"
    assert main(["eval", "--scenario", "ChipsChallenge", "--cases", "0:1", "--out", str(out)]) == 0
    assert (out / "index.html").exists()
    pictures = list((out / "pictures").rglob("*.svg"))
    assert pictures and pictures[0].read_text().startswith("<svg")
    assert main(["report", str(out), "--no-pictures"]) == 0
    assert main(["report", str(tmp_path / "empty")]) == 2


@pytest.mark.slow
def test_ray_backend_runs_the_same_pairs(tmp_path):
    os.environ.setdefault("RAY_AUTH_MODE", "disabled")
    out = tmp_path / "ray"
    code = main(
        [
            "eval",
            "--scenario",
            "Wall",
            "--cases",
            "0:3",
            "--backend",
            "ray",
            "--workers",
            "2",
            "--out",
            str(out),
            "--no-pictures",
        ]
    )
    assert code == 0
    got = rows(out)
    assert sorted(r["case"] for r in got) == [0, 1, 2] and all(r["success"] for r in got)
