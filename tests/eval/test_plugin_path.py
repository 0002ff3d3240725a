"""A scenario of one's own with a hard time limit, walked from its module file to a report.

The test writes a plugin module and its instruction file into a temporary
folder and then only uses the command line, from another folder, as a new
user would: ``eval`` says which command builds the missing cases, that
command builds them beside the module, ``eval`` runs the oracle, ``report``
writes the site, and a resumed run refuses once the plugin was edited.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PLUGIN = """
from autotamp_envs import Instance, Region, Scenario, register_scenario


@register_scenario
class MyDepot(Scenario):
    name = "MyDepot"
    n_agents = 1
    hard_time_limit = True
    instruction_dir = "my_depot"              # beside this file, not in the working folder
    dataset_file = "my_depot_cases.json"      # the same
    draws = 2
    constraint = "Hard Time Constraint"
    summary = "one robot fetches from the shelf, then drops at the dock"

    def data(self):
        return {"workspace": [0, 4, 0, 2], "tmax": 30.0}, {"radius": 0.1}

    def build_instances(self, facts, choices):
        regions = (
            Region("shelf", "yellow", "shelf", (0.5, 1.5, 0.5, 1.5)),
            Region("dock", "purple", "dock", (2.5, 3.5, 0.5, 1.5)),
        )
        route = (((1.0, 1.0), (3.0, 1.0)),)
        return [Instance("depot", regions, (), ((0.3, 0.3),), vmax=1.0, source="a test",
                         route=route)]

    def task_formula(self, instance, task):
        return "F (enter(shelf) & F enter(dock))"
"""

INSTRUCTIONS = """Go to the shelf, then to the dock.

Fetch a box from the shelf and bring it to the dock.
"""


def autotamp(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "autotamp", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
        cwd=cwd,
    )


@pytest.fixture
def plugin(tmp_path: Path) -> Path:
    folder = tmp_path / "plugin"
    (folder / "my_depot").mkdir(parents=True)
    (folder / "my_depot" / "task01.txt").write_text(INSTRUCTIONS)
    module = folder / "my_depot.py"
    module.write_text(PLUGIN)
    return module


def test_a_hard_limit_plugin_from_module_to_report(plugin: Path, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"  # the working folder: nothing of the plugin's is here
    elsewhere.mkdir()
    out = tmp_path / "run"
    run = ["eval", "--plugin", str(plugin), "--scenario", "MyDepot", "--method", "oracle",
           "--workers", "1", "--out", str(out)]  # fmt: skip

    # 1. No cases yet: one line naming the exact command that builds them, no traceback.
    missing = autotamp(*run, cwd=elsewhere)
    assert missing.returncode == 2
    assert "Traceback" not in missing.stderr and len(missing.stderr.strip().splitlines()) == 1
    cases_file = plugin.parent / "my_depot_cases.json"
    command = f"autotamp dataset --build --plugin {plugin} --scenario MyDepot --path {cases_file}"
    assert f"`{command}`" in missing.stderr, missing.stderr

    # 2. That command builds them beside the module, whatever the working folder.
    built = autotamp(*shlex.split(command)[1:], cwd=elsewhere)
    assert built.returncode == 0, built.stderr[-2000:]
    assert cases_file.exists() and not (elsewhere / "my_depot_cases.json").exists()
    stored = json.loads(cases_file.read_text())["groups"]["MyDepot"]
    # The first paragraph is the base instruction; the one paraphrase gives 2 draws.
    assert stored["tasks"][0]["base_instruction"] == "Go to the shelf, then to the dock."
    assert len(stored["cases"]) == 2
    assert all(c["limits"]["MyDepot"]["time_limit"] > 0 for c in stored["cases"])

    shown = autotamp("dataset", "--plugin", str(plugin), "--case", "MyDepot/i1/t01/p01/s1",
                     cwd=elsewhere)  # fmt: skip
    assert shown.returncode == 0, shown.stderr
    assert "Fetch a box from the shelf" in shown.stdout and "rounded up to 0.01 s" in shown.stdout

    # 3. The oracle on both cases, and the report site with a page and a picture per pair.
    first = autotamp(*run, cwd=elsewhere)
    assert first.returncode == 0, first.stderr[-2000:]
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert [r["case_id"] for r in rows] == ["MyDepot/i1/t01/p01/s1", "MyDepot/i1/t01/p01/s2"]
    assert all(r["success"] for r in rows), [r["violations"] for r in rows]
    report = autotamp("report", "--plugin", str(plugin), str(out), cwd=elsewhere)
    assert report.returncode == 0, report.stderr[-2000:]
    assert "MyDepot" in (out / "index.html").read_text()
    assert len(list((out / "cases" / "MyDepot").rglob("*.html"))) == 2
    assert len(list((out / "pictures" / "MyDepot").rglob("*.svg"))) == 2
    recorded = json.loads((out / "command.json").read_text())["runs"][-1]
    assert set(recorded["identity"]["scenarios"]) == {"MyDepot"}

    # 4. Resuming unchanged runs nothing again; after editing the plugin it refuses.
    again = autotamp(*run, cwd=elsewhere)
    assert again.returncode == 0 and "2 done already" in again.stdout + again.stderr
    plugin.write_text(PLUGIN.replace("then drops at the dock", "then drops at dock 1"))
    refused = autotamp(*run, cwd=elsewhere)
    assert refused.returncode == 2
    assert "scenario MyDepot changed" in refused.stderr and "--force" in refused.stderr
    forced = autotamp(*run, "--force", cwd=elsewhere)
    assert forced.returncode == 0, forced.stderr[-2000:]


def test_a_resumed_run_refuses_other_code(plugin: Path, tmp_path: Path) -> None:
    """A run folder whose record names another code digest is not resumed without --force."""
    (plugin.parent / "my_depot.py").write_text(
        PLUGIN.replace("hard_time_limit = True", "hard_time_limit = False")
    )
    out = tmp_path / "run"
    run = ["eval", "--plugin", str(plugin), "--scenario", "MyDepot", "--cases", "0",
           "--workers", "1", "--out", str(out), "--no-pictures"]  # fmt: skip
    assert autotamp(*run, cwd=tmp_path).returncode == 0
    record = json.loads((out / "command.json").read_text())
    code = record["runs"][-1]["identity"]["code"]
    assert len(code) == 16
    record["runs"][-1]["identity"]["code"] = "0" * 16  # as if written by other code
    (out / "command.json").write_text(json.dumps(record))
    refused = autotamp(*run, cwd=tmp_path)
    assert refused.returncode == 2
    assert f"the code changed (digest {'0' * 16} -> {code})" in refused.stderr
