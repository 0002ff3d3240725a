"""The planner benchmark command runs end to end (small: Wall, one draw per instance)."""

from __future__ import annotations

import json
from pathlib import Path

from autotamp.bench import planner_speed as bench
from planners.stl import parse


def test_houseworld_reference_problems_are_the_datasets_tasks() -> None:
    import autotamp_envs
    from autotamp_envs.scenarios.houseworld import TASK_FORMULAS

    cases = bench.reference_cases("HouseWorld1", 1, seed=0, source="reference")
    regions = autotamp_envs.get_scenario("HouseWorld1").instances[0].region_boxes()
    by_label = {c.label: c.formula for c in cases}
    assert by_label["default"] == cases[0].task.formula
    for number, formula in TASK_FORMULAS.items():
        if formula != cases[0].task.formula:
            assert by_label[f"task{number:02d}"] == formula
    assert all(parse(c.formula, regions) for c in cases)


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


def test_recurrence_and_depot_sources_run_and_write_rows(tmp_path: Path, capsys) -> None:
    for source, group in (("recurrences", "shape"), ("depot", "robots")):
        out = tmp_path / f"{source}.json"
        args = ["--source", source, "--cases", "2", "--timeout", "20", "--json", str(out)]
        assert bench.main([*args, "--quiet"]) == 0
        data = json.loads(out.read_text())
        assert len(data["rows"]) == 2
        assert all(r["solved"] for r in data["rows"]), [r["message"] for r in data["rows"]]
        assert group in data["tables"] and data["tables"]["all"][0]["problems"] == 2
    depot_rows = json.loads((tmp_path / "depot.json").read_text())["rows"]
    assert all(sum(r["split"]) == r["pickups"] for r in depot_rows)
    assert "balanced share" in capsys.readouterr().out
