"""The report site of a real run, read as a browser would (HTML parser; Chromium when present)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import pytest

from autotamp.cli import main
from autotamp.eval.store import ResultStore
from autotamp.report.compare import compare
from autotamp.report.pictures import episode_svg, series_svg
from autotamp.report.site import reason_kind, write_site
from autotamp.report.webpage import token_diff
from autotamp_envs import dataset
from autotamp_envs.registry import get_scenario

#: Two answers of an end-to-end "LLM" on HouseWorld2 case 0: first too late, then on time
#: but past the goal region it must visit first.
E2E_ANSWERS = [
    "Waypoints:\n1.25, -1.25, 0\n-0.13, 1.22, 0.9\n",
    "Waypoints:\n1.25, -1.25, 0\n0.8, 1.1, 0.5\n-0.13, 1.22, 0.76\n",
] * 3


class Page(HTMLParser):
    """The tags, links and text of one HTML file."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = path
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.text: list[str] = []
        self.feed(path.read_text())

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, {k: v or "" for k, v in attrs}))

    def handle_data(self, data):
        self.text.append(data)

    def all(self, tag: str) -> list[dict[str, str]]:
        return [a for t, a in self.tags if t == tag]

    def local_links(self) -> list[Path]:
        links = [a.get("href", "") for a in self.all("a")] + [i["src"] for i in self.all("img")]
        found = []
        for link in links:
            target = link.split("#")[0]
            if target:
                found.append((self.path.parent / target).resolve())
        return found

    def words(self) -> str:
        return " ".join(" ".join(self.text).split())


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """Two real runs: the oracle (one case of a single- and a four-robot scenario), and an
    end-to-end method whose scripted answers fail on the single-robot case."""
    root = tmp_path_factory.mktemp("site")
    answers = root / "e2e.json"
    answers.write_text(json.dumps(E2E_ANSWERS))
    oracle, e2e = root / "oracle", root / "e2e"
    common = ["--workers", "1", "--cases", "0"]
    assert main(["eval", "--scenario", "HouseWorld2,Wall", *common, "--out", str(oracle)]) == 0
    args = ["--method", "end2end", "--scenario", "HouseWorld2", "--llm", f"scripted:{answers}"]
    assert main(["eval", *args, *common, "--out", str(e2e)]) == 0
    return {"oracle": oracle, "e2e": e2e}


def case_page(run: Path, method: str, scenario: str = "HouseWorld2") -> Path:
    pages = list((run / "cases" / scenario).glob(f"{method}-*/0000.html"))
    assert len(pages) == 1
    return pages[0]


def test_front_page_has_real_tables_and_working_links(runs):
    index = Page(runs["oracle"] / "index.html")
    assert "<pre>|" not in index.path.read_text()  # no Markdown standing in for a table
    tables = index.all("table")
    assert len(tables) >= 4  # Table I, Table II, cost, reasons/grid
    headers = [a for a in index.all("th")]
    assert any("sort" in h.get("class", "") for h in headers)
    words = index.words()
    assert "Table I: single-agent scenarios" in words and "Table II: multi-agent scenarios" in words
    assert "Oracle (reference STL)" in words
    links = index.local_links()
    pages = [p for p in links if p.suffix == ".html" and "cases" in p.parts]
    assert len(pages) == 2 and all(p.exists() for p in links)
    assert all(p.suffix == ".svg" for p in links if "pictures" in p.parts)
    for page in [index, *(Page(p) for p in pages)]:  # offline: nothing fetched from elsewhere
        for tag, attrs in page.tags:
            for key in ("src", "href"):
                assert not attrs.get(key, "").startswith(("http:", "https:", "//")), (tag, attrs)
        assert all(p.exists() for p in page.local_links()), page.path


def test_case_page_says_why_a_failed_case_failed(runs):
    out = runs["e2e"]
    (row,) = ResultStore(out / "results.jsonl").rows()
    assert not row["success"] and row["attempts"] == 6
    episode = json.loads((out / row["episode"]).read_text())
    page = Page(case_page(out, "end2end"))
    words = page.words()
    case = dataset.load("HouseWorld2")[0]
    assert " ".join(case.instruction.split()) in words
    assert case.reference_stl in words
    for failure in row["task_failures"]:
        assert failure in words
    first = episode["steps"][0]["violations"]["agent_0"]
    assert any("exceeded time limit" in v for v in first)
    for violation in first:  # the first attempt's own reasons, in its caption
        assert violation in words
    assert "LLM round 6" in words and "LLM round 7" not in words
    pictures = [i["src"] for i in page.all("img")]
    assert len(set(pictures)) == 6  # one per attempt
    assert "Trace" in words and "The pair failed" in words


def test_pictures_draw_plan_and_execution_apart():
    scenario = get_scenario("Wall")
    case = dataset.load("Wall")[0]
    plans = [[[*s, 0.0], [s[0] + 1, s[1], 2.0]] for s in case.starts]
    executed = [[[*s, 0.0], [s[0] + 0.5, s[1], 1.0], [s[0] + 1, s[1], 2.0]] for s in case.starts]
    svg = episode_svg(scenario, case.task, plans=plans, trajectories=executed, title="t")
    root = ET.fromstring(svg)  # well-formed XML
    lines = root.findall(".//{http://www.w3.org/2000/svg}polyline")
    dashed = [p for p in lines if p.get("stroke-dasharray")]
    solid = [p for p in lines if not p.get("stroke-dasharray")]
    assert len(dashed) == len(solid) == 4
    assert {p.get("stroke") for p in dashed} == {p.get("stroke") for p in solid}
    assert len({p.get("stroke") for p in solid}) == 4  # a colour per robot
    assert all(float(p.get("stroke-opacity")) < 1 for p in solid)
    stamps = [t.text for t in root.iter("{http://www.w3.org/2000/svg}text") if t.text]
    assert "1s" in stamps  # a time stamp along the executed paths
    for region in scenario.instances[case.instance].regions:
        assert region.name in stamps


def test_velocity_episodes_get_reward_and_robustness_plots(tmp_path):
    import numpy as np

    from autotamp.eval.velocity import velocity_episode, write_velocity_run

    def east(obs, env):  # every robot drives east at half speed
        return {a: np.array([0.5 * env.instance.vmax, 0.0]) for a in env.agents}

    episode = velocity_episode("Wall", east, case=0, step_dt=0.1)
    series = episode["series"]
    steps = len(series["t"])
    assert steps > 5 and len(series["reward"]) == len(series["robustness"]) == steps
    assert series["t"][0] == pytest.approx(0.1) and series["t"][1] == pytest.approx(0.2)
    out = write_velocity_run(tmp_path / "rl", "east", "Wall", [(0, episode)])
    rows = list(ResultStore(out / "results.jsonl").rows())
    write_site(out, rows)
    page = next((out / "cases" / "Wall").rglob("0000.html")).read_text()
    assert "Reward and robustness over time" in page
    plot = page[page.index("<svg", page.index("Reward and robustness")) :]
    plot = plot[: plot.index("</svg>") + 6]
    lines = ET.fromstring(plot).findall(".//{http://www.w3.org/2000/svg}polyline")
    assert len(lines) == 2 and all(len(p.get("points").split()) == steps for p in lines)
    assert next((out / "pictures").rglob("0000.svg")).exists()
    with pytest.raises(ValueError, match="has 1 values for"):
        series_svg([0.0, 1.0], {"reward": [1.0]})


def test_formulas_diff_marks_only_what_differs():
    left, right = token_diff("F[0,10] enter(Kitchen) & G !enter(Bath)", "F[0,12] enter(Kitchen)")
    assert "<del>10</del>" in left and "<ins>12</ins>" in right
    assert "Kitchen" in left and "<del>" not in right and "<ins>" not in left
    same_left, same_right = token_diff("F enter(a)", "F enter(a)")
    assert "<del>" not in same_left and "<ins>" not in same_right


@pytest.mark.parametrize(
    "text, kind",
    [
        ("collided with wall3 at t=1.20 (x=1.49, y=0.31)", "collision"),
        ("exceeded time limit 0.77 s: the plan ends at t=0.96 s", "time limit"),
        (
            "not accomplished: eventually, some robot is in obs1 (robustness -0.010)",
            "task not accomplished",
        ),
        ("moved too fast: waypoints 1 to 2", "too fast"),
        ("something new", "other"),
    ],
)
def test_reason_kinds(text, kind):
    assert reason_kind(text) == kind


def test_pictures_are_drawn_once_per_episode(tmp_path, runs):
    out = tmp_path / "copy"
    shutil.copytree(runs["e2e"], out)
    rows = list(ResultStore(out / "results.jsonl").rows())
    picture = next((out / "pictures").rglob("0000.svg"))
    before = picture.stat().st_mtime_ns
    write_site(out, rows)
    assert picture.stat().st_mtime_ns == before  # the episode did not change: kept
    episode = out / rows[0]["episode"]
    later = time.time() + 5
    os.utime(episode, (later, later))
    write_site(out, rows)
    assert picture.stat().st_mtime_ns != before  # a newer episode is drawn again


def test_compare_names_the_cases_one_run_solves(runs, tmp_path):
    comparison = compare([runs["oracle"], runs["e2e"]])
    titles = [c.title() for c in comparison.columns]
    assert titles == ["oracle: Oracle (reference STL)", "e2e: End-to-end Motion Planning, scripted"]
    head = comparison.head_to_head()
    assert head[1][2] == "1" and head[2][1] == "0"  # the oracle solves HouseWorld2 case 0
    (diff,) = comparison.differences()
    assert diff[:2] == ("HouseWorld2", 0)
    out = tmp_path / "cmp"
    assert main(["report", str(runs["oracle"]), str(runs["e2e"]), "--out", str(out)]) == 0
    page = Page(out / "index.html")
    assert "HouseWorld2/i1/t01/p01/s1" in page.words()
    links = page.local_links()
    assert len(links) >= 4 and all(p.exists() for p in links)


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def chromium(tmp_path: Path, url: str, *extra: str) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile-{time.monotonic_ns()}"
    return subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            *extra,
            url,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.browser
@pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
)
def test_pages_render_in_headless_chromium(runs, tmp_path):
    index = (runs["e2e"] / "index.html").resolve()
    dom = chromium(tmp_path, index.as_uri(), "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert dom.stdout.count("<table") >= 4 and 'data-ready="1"' in dom.stdout  # scripts ran
    shot = tmp_path / "front.png"
    result = chromium(tmp_path, index.as_uri(), f"--screenshot={shot}", "--window-size=1200,1600")
    assert result.returncode == 0 and shot.read_bytes()[:4] == b"\x89PNG"
    oracle = (runs["oracle"] / "index.html").resolve().as_uri()
    shown = chromium(tmp_path, oracle, "--dump-dom").stdout
    hidden = chromium(tmp_path, oracle + "?failures=1", "--dump-dom").stdout
    assert shown.count('<tr class="hidden">') == 0
    assert hidden.count('<tr class="hidden">') == 2  # the oracle solved both cases
    page = case_page(runs["e2e"], "end2end").resolve()
    dom = chromium(tmp_path, page.as_uri(), "--dump-dom")
    assert "The pair failed" in dom.stdout and "exceeded time limit" in dom.stdout


def test_bench_report_times_a_grown_run(runs, capsys):
    assert main(["bench", "report", str(runs["oracle"]), "--pairs", "5", "--json"]) == 0
    out = capsys.readouterr().out
    assert "a run of 5 pairs grown from the episodes of" in out
    figures = json.loads(out.splitlines()[-1])
    assert figures["pairs"] == 5 and figures["cold_s"] > 0 and figures["pictures_mb"] > 0
    assert list((runs["oracle"] / "pictures").rglob("*.svg"))  # the run's own pictures stay


def test_a_planner_failure_is_told_in_words():
    from autotamp.report.casepage import planner_note

    solved = {"kind": "planner", "status": "solved", "message": ""}
    late = {"kind": "planner", "status": "timeout", "message": "ran out of time; best plan: ..."}
    assert planner_note([{"kind": "llm"}, solved]) is None
    assert planner_note([solved, late]) == (
        "the planner's last call ended 'timeout': ran out of time; best plan: ..."
    )
    assert planner_note([]) is None


def test_pairs_that_could_not_run_are_counted_not_failed(tmp_path):
    from planners.stl import parse, to_preorder

    case = dataset.load("HouseWorld1")[0]
    answers = tmp_path / "answers.json"
    answers.write_text(json.dumps([f"STL: {to_preorder(parse(case.reference_stl))}"]))
    cache = tmp_path / "cache"
    common = ["eval", "--method", "translate", "--scenario", "HouseWorld1", "--workers", "1"]
    recorded = [*common, "--cases", "0", "--out", str(tmp_path / "a")]
    assert main([*recorded, "--llm", f"scripted:{answers}", "--cache", str(cache)]) == 0
    out = tmp_path / "b"  # case 1's prompt was never recorded: a replay miss
    assert main([*common, "--cases", "0:2", "--llm", f"replay:{cache}", "--out", str(out)]) == 1
    index = Page(out / "index.html")
    words = index.words()
    assert "2 pairs: 1 succeeded , 0 failed , 1 could not run" in words
    assert "1 missing (errors)" in words and "could not run (infrastructure)" in words
    assert [a["class"] for a in index.all("td") if a.get("class") in ("ok", "fail", "err")] == [
        "ok",
        "err",
    ]
    page = Page(case_page(out, "translate", "HouseWorld1").parent / "0001.html").words()
    assert "The pair could not run" in page and "replay_miss" in page
