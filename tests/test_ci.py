"""CI runs the README's commands as written, the newcomer's path first."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / ".ci" / "run"


def bash_blocks(text: str) -> list[list[str]]:
    """The non-empty lines of each ```bash block."""
    blocks = re.findall(r"```bash\n(.*?)```", text, flags=re.S)
    return [[line.strip() for line in b.splitlines() if line.strip()] for b in blocks]


def ci_lines() -> list[str]:
    return [line.strip() for line in CI.read_text().splitlines()]


def test_bash_blocks_are_found() -> None:
    text = "x\n```bash\npip install a\n\nrun b\n```\n```python\nno\n```\n```bash\nc\n```"
    assert bash_blocks(text) == [["pip install a", "run b"], ["c"]]


def test_every_readme_command_runs_in_ci_as_written() -> None:
    blocks = bash_blocks((ROOT / "README.md").read_text())
    assert len(blocks) >= 4  # set-up, tests, LLM, RL
    lines = ci_lines()
    for block in blocks:
        for command in block:
            assert command in lines, f"README command not run by .ci/run: {command}"


def test_ci_runs_the_newcomers_path_first() -> None:
    """The README's first two blocks (install, main job, tests) in order, before any extra."""
    first, tests = bash_blocks((ROOT / "README.md").read_text())[:2]
    assert first[0] == 'pip install -e ".[dev]"' and tests == ["python -m pytest"]
    lines = ci_lines()
    where = [lines.index(command) for command in [*first, *tests]]
    assert where == sorted(where)
    extras = min(i for i, line in enumerate(lines) if re.match(r"pip install .*\[(rl|llm)\]", line))
    venv = lines.index("python3 -m venv .venv-ci")
    assert venv < where[0] and where[-1] < extras


def test_ci_script_parses_and_stops_on_errors() -> None:
    assert CI.stat().st_mode & 0o111, ".ci/run must be executable"
    assert "set -euo pipefail" in ci_lines()
    subprocess.run(["bash", "-n", str(CI)], check=True)
