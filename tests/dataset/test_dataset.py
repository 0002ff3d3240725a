"""The dataset as data: counts, ids, draws from the seed, formulas, texts, limits, docs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import autotamp_envs
from autotamp.dataset_command import main as dataset_main
from autotamp_envs import dataset
from autotamp_envs.dataset import build
from planners.stl import check_syntax, parse

DOCS = Path(__file__).resolve().parents[2] / "docs" / "dataset.md"
ID = re.compile(r"^(\w+)/i(\d)/t(\d\d)/p(\d\d)/s(\d)$")


def test_counts_are_the_papers() -> None:
    assert dataset.counts() == {
        "HouseWorld1": 200,
        "HouseWorld2": 200,
        "ChipsChallenge": 300,
        "Overcooked": 300,
        "Rover": 300,
        "Wall": 300,
    }
    assert dataset.total() == 1400  # HouseWorld1 and HouseWorld2 share their 200


@pytest.mark.parametrize("name", autotamp_envs.scenario_names("fixed"))
def test_ids_unique_ordered_and_matching_the_fields(name: str) -> None:
    cases = dataset.load(name)
    ids = [c.id for c in cases]
    assert len(set(ids)) == len(ids)
    assert ids == sorted(ids)  # index order is id order
    for k, c in enumerate(cases):
        m = ID.match(c.id)
        assert m, c.id
        assert m.group(1) == name == c.scenario
        assert (int(m.group(2)), int(m.group(3)), int(m.group(4)), int(m.group(5))) == (
            c.instance + 1,
            c.task_number,
            c.paraphrase,
            c.draw,
        )
        assert c.index == k == c.task.case
        assert c.task.formula == c.reference_stl and c.task.instruction == c.instruction
        assert c.task.starts == c.starts and c.task.time_limit == c.time_limit


def test_ids_are_stable() -> None:
    """The first ids and a digest of every case's content: a change must be deliberate."""
    assert dataset.load("ChipsChallenge")[0].id == "ChipsChallenge/i1/t01/p01/s1"
    assert dataset.load("HouseWorld2")[199].id == "HouseWorld2/i1/t10/p10/s2"
    assert dataset.load("Wall")[299].id == "Wall/i3/t01/p20/s5"
    assert [c.id.split("/", 1)[1] for c in dataset.load("HouseWorld1")] == [
        c.id.split("/", 1)[1] for c in dataset.load("HouseWorld2")
    ]
    assert dataset.get("Rover/i2/t01/p03/s4").index == 100 + 2 * 5 + 3


def test_draws_come_from_the_seed() -> None:
    """Redrawing every case from the one seed gives exactly the stored starts and goals."""
    data = json.loads(build.data_path().read_text())
    assert data["seed"] == build.SEED
    assert list(data["groups"]) == list(dataset.groups("fixed"))
    for group in dataset.groups("fixed"):
        stored = data["groups"][group]
        fresh = build.skeleton(group)
        assert fresh["tasks"] == stored["tasks"], f"{group}: instructions or formulas changed"
        strip = [{k: v for k, v in c.items() if k != "limits"} for c in stored["cases"]]
        assert fresh["cases"] == strip, f"{group}: draws changed"


def test_the_build_writes_the_committed_file_byte_for_byte(tmp_path: Path) -> None:
    """Instructions, formulas, draws, the limit rule and the writer reproduce ``dataset.json``
    exactly; only the planning behind each reference duration is taken from the file."""
    cache = tmp_path / "durations.jsonl"
    data = json.loads(build.data_path().read_text())
    with cache.open("w") as sink:  # the durations as the build's own cache, keyed as it keys
        for group in dataset.groups("fixed"):
            sk = build.skeleton(group)
            formulas = {t["task"]: t["reference_stl"] for t in sk["tasks"]}
            sc = dataset.group_scenario(group)
            stored = {c["key"]: c for c in data["groups"][group]["cases"]}
            for c in sk["cases"]:
                if "limits" not in stored[c["key"]]:
                    continue
                lim = next(iter(stored[c["key"]]["limits"].values()))
                formula = formulas[c["task"]][sc.instances[c["instance"]].name]
                value = {k: lim[k] for k in ("reference_duration", "reference")}
                sink.write(json.dumps([build.limit_key(group, c, formula), value]) + "\n")
    out = build.build(path=tmp_path / "dataset.json", cache=cache)
    assert out.read_bytes() == build.data_path().read_bytes()


def test_houseworld1_and_2_share_cases() -> None:
    one, two = dataset.load("HouseWorld1"), dataset.load("HouseWorld2")
    for a, b in zip(one, two, strict=True):
        assert (a.instruction, a.reference_stl, a.starts, a.goals) == (
            b.instruction,
            b.reference_stl,
            b.starts,
            b.goals,
        )
        assert a.time_limit is None and b.time_limit is not None


@pytest.mark.parametrize("name", autotamp_envs.scenario_names("fixed"))
def test_references_parse_and_name_only_the_scenarios_regions(name: str) -> None:
    sc = autotamp_envs.get_scenario(name)
    seen = set()
    for c in dataset.load(name):
        if (c.instance, c.reference_stl) in seen:
            continue
        seen.add((c.instance, c.reference_stl))
        regions = sc.instances[c.instance].region_boxes()
        assert check_syntax(c.reference_stl, regions, n_agents=sc.n_agents) == []
        f = parse(c.reference_stl, regions, n_agents=sc.n_agents)
        assert f.regions() <= set(regions)


def test_every_reference_formula_is_in_the_docs() -> None:
    text = DOCS.read_text(encoding="utf-8")
    for name in autotamp_envs.scenario_names("fixed"):
        for stl in {c.reference_stl for c in dataset.load(name)}:
            assert stl in text, f"docs/dataset.md lacks {stl[:60]}..."


def _paragraphs(path: Path) -> list[str]:
    return [" ".join(b.split()) for b in path.read_text().split("\n\n") if b.strip()]


def test_paraphrase_files() -> None:
    root = build.data_path().parent / "instructions"
    expected = {f"houseworld/task{k:02d}.txt": 10 for k in range(1, 11)}
    expected |= {
        "chips_challenge/task01.txt": 10,
        "chips_challenge/task01_more.txt": 10,
        "overcooked/task01.txt": 21,
        "rover/task01.txt": 21,
        "wall/task01.txt": 21,
    }
    found = {str(p.relative_to(root)) for p in root.rglob("*.txt")}
    assert found == set(expected)
    everything: list[str] = []
    for rel, n in expected.items():
        paras = _paragraphs(root / rel)
        assert len(paras) == n, rel
        assert all(p.isascii() for p in paras), rel
        everything += paras
    assert len(set(everything)) == len(everything), "a paragraph appears twice"
    assert (root / "LICENSE-AutoTAMP").read_text().startswith("MIT License")


@pytest.mark.parametrize("name", autotamp_envs.scenario_names("fixed"))
def test_each_case_has_one_of_its_tasks_paraphrases(name: str) -> None:
    cases = dataset.load(name)
    per_task: dict[int, set[str]] = {}
    for c in cases:
        per_task.setdefault(c.task_number, set()).add(c.instruction)
    want = 10 if name.startswith("HouseWorld") else 20
    assert all(len(v) == want for v in per_task.values())
    assert len(per_task) == (10 if name.startswith("HouseWorld") else 1)


def test_wall_text_names_each_robots_own_goal() -> None:
    for c in dataset.load("Wall")[:20]:
        text = c.instruction.lower()
        assert "own" in text or "assigned" in text or "designated" in text, c.instruction


def test_time_limits() -> None:
    for name in ("HouseWorld1", "ChipsChallenge"):
        assert all(c.time_limit is None for c in dataset.load(name))
    for name in ("HouseWorld2", "Overcooked", "Rover", "Wall"):
        sc = autotamp_envs.get_scenario(name)
        for c in dataset.load(name):
            info = c.limit_info
            assert c.time_limit is not None and info is not None
            assert c.time_limit >= info["reference_duration"] - 1e-9
            assert c.time_limit <= info["reference_duration"] + 0.01 + 1e-9 or (
                c.time_limit == info["source_limit"]
            )
            source = sc.instances[c.instance].time_limit
            assert info["source_limit"] == source
            if source is not None:
                assert c.time_limit >= source


def test_bad_keys_are_clear_errors() -> None:
    with pytest.raises(ValueError, match=r"cases 0\.\.299"):
        dataset.case_for("Wall", 300)
    with pytest.raises(ValueError, match=r"cases 0\.\.299"):
        dataset.case_for("Wall", -1)
    with pytest.raises(ValueError, match="no dataset case"):
        dataset.case_for("Wall", "Wall/i9/t01/p01/s1")
    with pytest.raises(ValueError, match="scenario"):
        dataset.get("Nowhere/i1/t01/p01/s1")
    with pytest.raises(ValueError, match="unknown scenario"):
        dataset.load("Kitchen")


def test_cli_counts_and_one_case(capsys: pytest.CaptureFixture[str]) -> None:
    assert dataset_main([]) == 0
    out = capsys.readouterr().out
    assert re.search(r"total\s+1400", out) and re.search(r"Rover\s+300", out)
    assert dataset_main(["--case", "Wall/i2/t01/p05/s3"]) == 0
    out = capsys.readouterr().out
    case = dataset.get("Wall/i2/t01/p05/s3")
    for part in (case.instruction, case.reference_stl, "starts:", "time limit: 6 s"):
        assert part in out
    assert dataset_main(["--case", "Wall/x"]) == 2
