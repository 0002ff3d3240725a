"""The README's code and the short examples run as written."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from autotamp_envs import dataset
from planners.stl import parse, to_preorder
from tests.conftest import EXTRAS

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


def optional_imports(blocks: list[str]) -> tuple[str, ...]:
    """The optional modules (those of an extra) that ``blocks`` import."""
    found = set()
    for block in blocks:
        for name in re.findall(r"^\s*(?:from|import)\s+([\w.]+)", block, flags=re.M):
            parts = name.split(".")
            for k in range(len(parts), 0, -1):
                if ".".join(parts[:k]) in EXTRAS:
                    found.add(".".join(parts[:k]))
                    break
    return tuple(sorted(found))


def doc_pages() -> list:
    """Every docs page with Python blocks; one that imports an extra's module is marked so."""
    pages = []
    for path in sorted((ROOT / "docs").glob("*.md")):
        blocks = python_blocks(path)
        if blocks:
            needs = optional_imports(blocks)
            marks = [pytest.mark.extras(*needs)] if needs else []
            pages.append(pytest.param(path.name, marks=marks, id=path.name))
    return pages


def test_readme_python_blocks_run(capsys) -> None:
    blocks = python_blocks(ROOT / "README.md")
    assert len(blocks) >= 3
    namespace: dict = {}
    for block in blocks:  # later blocks build on earlier ones, as a reader runs them
        exec(compile(block, "README.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert "unknown region 'room13'" in out  # the syntax checker's message, as promised


def test_optional_imports_are_found() -> None:
    blocks = ["import supersuit as ss\nx = 1", "from ray.rllib.algorithms import ppo", "import os"]
    assert optional_imports(blocks) == ("ray.rllib", "supersuit")
    assert optional_imports(["import numpy as np"]) == ()


@pytest.mark.parametrize("doc", doc_pages())
def test_docs_python_blocks_run(doc: str) -> None:
    if doc == "agents.md" and not os.environ.get("ANTHROPIC_API_KEY"):
        pytest.skip("needs a real API key: the block calls Anthropic's API")
    # In a process of its own: a page may register a scenario, which must not leak into
    # the other tests' registry.
    code = "\n".join(
        f"exec(compile({block!r}, {doc!r}, 'exec'), {{}})"
        for block in python_blocks(ROOT / "docs" / doc)
    )
    proc = run_example("-c", code)
    assert proc.returncode == 0, proc.stderr[-2000:]


def run_example(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SDL_VIDEODRIVER": "dummy"}
    env.pop("ANTHROPIC_API_KEY", None)
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=300, env=env, cwd=ROOT
    )


@pytest.mark.parametrize("script", ["stl_basics.py", "random_velocity_policy.py"])
def test_offline_examples_run(script: str) -> None:
    proc = run_example(f"examples/{script}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip()


def test_autotamp_example_with_scripted_answers(tmp_path: Path) -> None:
    case = dataset.load("HouseWorld2")[0]
    stl = f"STL: {to_preorder(parse(case.reference_stl))}"
    answers = tmp_path / "answers.json"
    answers.write_text(json.dumps([stl, f"Verdict: correct\n{stl}"]))
    proc = run_example("examples/autotamp_agent.py", "--llm", f"scripted:{answers}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "success=True" in proc.stdout and "LLM calls: 2" in proc.stdout


def test_record_replay_rewrites_only_changed_answers(tmp_path: Path) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "record_replay", ROOT / "examples/record_replay.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    def entry(text: str, latency: float) -> str:
        completion = {"text": text, "latency_s": latency, "input_tokens": 1}
        return json.dumps({"request": {"messages": [text]}, "completion": completion})

    fresh, kept = tmp_path / "fresh" / "m", tmp_path / "kept" / "m"
    fresh.mkdir(parents=True)
    kept.mkdir(parents=True)
    (fresh / "same.json").write_text(entry("a", 0.2))
    (fresh / "changed.json").write_text(entry("b2", 0.1))
    (fresh / "new.json").write_text(entry("c", 0.1))
    (kept / "same.json").write_text(entry("a", 0.9))  # only the latency differs
    (kept / "changed.json").write_text(entry("b1", 0.1))
    (kept / "stale.json").write_text(entry("d", 0.1))
    before = (kept / "same.json").stat().st_mtime_ns
    counts = module.sync(fresh.parent, kept.parent)
    assert counts == {"written": 2, "unchanged": 1, "removed": 1}
    assert (kept / "same.json").stat().st_mtime_ns == before
    assert json.loads((kept / "same.json").read_text())["completion"]["latency_s"] == 0.9
    assert json.loads((kept / "changed.json").read_text())["completion"]["text"] == "b2"
    assert (kept / "new.json").exists() and not (kept / "stale.json").exists()
