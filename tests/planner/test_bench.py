"""The planner benchmark command runs end to end (small: Wall, one draw per instance)."""

from __future__ import annotations

import json
from pathlib import Path

from agents.bench import planner as bench
from planners.stl import parse


def test_houseworld_task_formulas_parse() -> None:
    import autotamp_envs

    regions = autotamp_envs.get_scenario("HouseWorld1").instances[0].region_boxes()
    for name, text in bench.HOUSEWORLD_TASKS.items():
        assert parse(text, regions), name


def test_bench_runs_and_writes_rows(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rows.json"
    code = bench.main(
        [
            "--scenario",
            "Wall",
            "--cases",
            "1",
            "--source",
            "reference",
            "--json",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0
    data = json.loads(out.read_text())
    (summary,) = data["summary"]
    assert summary["scenario"] == "Wall" and summary["problems"] == len(data["rows"]) == 3
    assert summary["solved"] == summary["verified_in_sim"] == 3
    assert all(r["sim_success"] and r["solved"] for r in data["rows"])
    assert "Wall" in capsys.readouterr().out
