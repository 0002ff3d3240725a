"""``autotamp bench procgen``: its figures, its witness check, its digests."""

from __future__ import annotations

import json
import re
from pathlib import Path

from autotamp.bench import procgen_speed

DIGESTS = json.loads(
    (Path(__file__).resolve().parents[1] / "envs" / "procgen_digests.json").read_text()
)


def test_digests_are_the_tests_digests(capsys) -> None:
    assert procgen_speed.main(["--family", "Maze", "--levels", "1,2", "--digests"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == {k: DIGESTS[k] for k in ("Maze-L1", "Maze-L2")}


def test_check_witnesses_checks_every_case(capsys) -> None:
    assert procgen_speed.main(["--check-witnesses", "--family", "FloorPlan", "--levels", "1"]) == 0
    assert re.search(r"FloorPlan-L1\s+50/50 witnesses accepted", capsys.readouterr().out)


def test_figures_per_level(capsys, tmp_path) -> None:
    out = tmp_path / "figures.json"
    argv = ["--family", "Maze", "--levels", "1", "--gen-cases", "3", "--cases", "1",
            "--timeout", "10", "--json", str(out)]  # fmt: skip
    assert procgen_speed.main(argv) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0].split()[:3] == ["level", "gen", "med"]
    row = json.loads(out.read_text())["Maze-L1"]
    assert row["n"] == 1 and 0 <= row["ok"] <= 1
    assert 0 < row["gen_median_s"] <= row["gen_max_s"]
    assert row["limit_s"] >= row["witness_s"] > 0
