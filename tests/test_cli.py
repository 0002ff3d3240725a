"""The ``autotamp`` command line, run as a user runs it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from autotamp.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "autotamp.cli", *args], capture_output=True, text=True, timeout=60
    )


def test_help_lists_the_commands():
    result = run("--help")
    assert result.returncode == 0
    assert "stl" in result.stdout and "bench" in result.stdout


def test_stl_check_prints_both_forms(capsys):
    assert main(["stl", "check", "F[0,10] enter(Kitchen) & G !enter(LivingRoom)"]) == 0
    out = capsys.readouterr().out
    assert "infix:     F[0,10] enter(Kitchen) & G !enter(LivingRoom)" in out
    assert "['and', 'finally [0,10]', 'enter(Kitchen)', 'globally', 'negation'" in out


def test_stl_check_reads_preorder(capsys):
    assert main(["stl", "check", "['and', 'finally', 'enter(a)', 'enter(b)']"]) == 0
    assert "infix:     F enter(a) & enter(b)" in capsys.readouterr().out


def test_stl_check_reports_every_problem(capsys):
    code = main(["stl", "check", "F[5,1] enter(room13) &", "--regions", "room1,room2,room3"])
    assert code == 1
    out = capsys.readouterr().out
    assert "3 problems:" in out
    assert "start after end" in out
    assert "unknown region 'room13'" in out and "known: room1..room3" in out
    assert "expected a formula, found end of text" in out


@pytest.mark.parametrize("args", [[], ["stl"], ["bench"], ["stl", "check"], ["nope"]])
def test_usage_errors_exit_nonzero(args):
    assert run(*args).returncode == 2


def test_dataset_command_shows_counts_and_one_case(capsys):
    assert main(["dataset"]) == 0
    assert "1400" in capsys.readouterr().out
    assert main(["dataset", "--case", "Wall/i1/t01/p01/s1"]) == 0
    assert "reference STL: F (enter(goal1, 0)" in capsys.readouterr().out


def test_eval_help_lists_methods_scenarios_and_defaults():
    from agents import METHODS
    from autotamp_envs import scenario_names

    result = run("eval", "--help")
    assert result.returncode == 0
    for name in [*METHODS, *scenario_names()]:
        assert f"\n  {name} " in result.stdout, name
    assert "saycan" in result.stdout and "single-robot" in result.stdout
    for default in ("default: runs/eval", "default: 5400", "default: oracle", "replay:DIR[#MODEL]"):
        assert default in " ".join(result.stdout.split()), default
    from autotamp.cli import build_parser

    commands = next(a for a in build_parser()._actions if a.dest == "command")
    bare = [a.dest for a in commands.choices["eval"]._actions if not a.help]
    assert not bare, f"options without help: {bare}"


def test_version():
    from importlib.metadata import version

    result = run("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"autotamp {version('autotamp')}"


def test_bench_help_is_plain_text():
    for bench in ("env", "planner"):
        result = run("bench", bench, "--help")
        assert result.returncode == 0 and "``" not in result.stdout, result.stdout


def test_stl_check_of_a_unicode_digit_is_a_problem_not_a_traceback():
    result = run("stl", "check", "['enter(a, \u00b2)']")
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "must be an index" in result.stdout


def test_dataset_ids_into_a_closed_pipe_is_quiet():
    pipe = subprocess.run(
        f"{sys.executable} -m autotamp.cli dataset --ids | head -3",
        shell=True,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert len(pipe.stdout.splitlines()) == 3
    assert "Traceback" not in pipe.stderr and "BrokenPipe" not in pipe.stderr


def test_example_without_a_key_says_so_in_one_line(monkeypatch):
    from pathlib import Path

    monkeypatch.delenv("ANTHROPIC_API_KEY", raising=False)
    example = Path(__file__).resolve().parents[1] / "examples" / "autotamp_agent.py"
    result = subprocess.run(
        [sys.executable, str(example)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        "autotamp_agent.py: no Anthropic API key: set ANTHROPIC_API_KEY or pass api_key=..."
    ]
