"""Difficulty curves: success against level per procedural family, in the tables and as a plot."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import autotamp_envs  # noqa: F401 (registers the procedural levels)
from autotamp.eval.curves import curve_svg, curves, curves_markdown
from autotamp.eval.levels import procgen_levels
from autotamp.eval.tables import Report


def _rows(successes: dict[str, tuple[int, int]], method: str = "oracle") -> list[dict]:
    rows = []
    for scenario, (ok, n) in successes.items():
        for i in range(n):
            rows.append(
                {"method": method, "scenario": scenario, "case": i, "case_id": f"{scenario}/{i}",
                 "success": i < ok, "total_time_s": 1.0}
            )  # fmt: skip
    return rows


def test_levels_are_grouped_by_family_in_order() -> None:
    names = ["Maze-L3", "Wall", "Maze-L1", "FloorPlan-L2", "Maze-L10"]
    got = procgen_levels(names)
    # a name not registered here (a run of a plugin's family) counts by its form
    assert got["Maze"] == [(1, "Maze-L1"), (3, "Maze-L3"), (10, "Maze-L10")]
    assert got["FloorPlan"] == [(2, "FloorPlan-L2")]
    assert "Wall" not in str(got)


def test_markdown_has_one_row_per_method_and_a_column_per_level() -> None:
    rows = _rows({"Maze-L1": (10, 10), "Maze-L2": (7, 10), "Maze-L3": (2, 10), "Wall": (3, 4)})
    rows += _rows({"Maze-L1": (5, 10), "Maze-L3": (0, 10)}, method="end2end")
    report = Report(rows)
    text = curves_markdown(report)
    assert "## Difficulty curve: Maze" in text
    header = next(line for line in text.splitlines() if line.startswith("| Model"))
    assert re.findall(r"L\d", header) == ["L1", "L2", "L3"]
    oracle = next(line for line in text.splitlines() if "Oracle" in line)
    assert "100.0% (10/10)" in oracle and "70.0% (7/10)" in oracle and "20.0% (2/10)" in oracle
    assert "[" in oracle  # the Wilson interval
    e2e = next(line for line in text.splitlines() if "50.0% (5/10)" in line)
    assert "| - |" in e2e.replace("  ", " ")  # no L2 cases for that method
    assert "Maze-L" not in report.markdown()  # the paper's tables leave the levels out


def test_plot_has_a_line_and_band_per_method() -> None:
    rows = _rows({"Maze-L1": (9, 10), "Maze-L2": (5, 10)})
    rows += _rows({"Maze-L1": (3, 10), "Maze-L2": (1, 10)}, method="end2end")
    family, by_method = next(iter(curves(Report(rows)).items()))
    svg = curve_svg(family, by_method)
    root = ET.fromstring(svg)
    ns = "{http://www.w3.org/2000/svg}"
    assert len(root.findall(f"{ns}polyline")) == 2
    assert len(root.findall(f"{ns}polygon")) == 2
    ys = [float(c.get("cy")) for c in root.findall(f"{ns}circle")]
    assert ys[0] < ys[1]  # 90% is drawn above 50%


def test_eval_over_levels_prints_the_curve_and_the_site_plots_it(tmp_path) -> None:
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "autotamp.cli", "eval", "--scenario", "Maze-L*", "--cases", "0:1",
         "--method", "oracle", "--workers", "1", "--planner-timeout", "5", "--out", str(out),
         "--no-pictures"],
        capture_output=True, text=True, timeout=600, cwd=root,
        env={**os.environ, "PYTHONPATH": str(root)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "## Difficulty curve: Maze" in proc.stdout
    section = proc.stdout.split("## Difficulty curve: Maze", 1)[1]
    header = next(line for line in section.splitlines() if line.startswith("| Model | Method"))
    assert [c.strip() for c in header.strip("|").split("|")][2:] == [f"L{k}" for k in range(1, 6)]
    site = (out / "index.html").read_text()
    assert "id='curves'" in site and "success by level" in site


def test_the_papers_tables_leave_the_levels_out() -> None:
    from autotamp.eval.tables import tables
    from autotamp_envs import scenario_names

    in_tables = {n for names in tables().values() for n in names}
    assert in_tables == set(scenario_names("fixed"))
    assert set(scenario_names("procgen")) >= {"Maze-L1", "FloorPlan-L5"}
    assert not in_tables & set(scenario_names("procgen"))
