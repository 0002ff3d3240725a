"""The runner's parts: case selection, results file, worker pool, resume, report."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from autotamp.eval.pool import run_local
from autotamp.eval.progress_bar import Progress
from autotamp.eval.runner import execute
from autotamp.eval.slices import case_ids, select
from autotamp.eval.store import ResultStore
from autotamp.eval.tables import Report, wilson_interval

ITEMS = list(range(10))


@pytest.mark.parametrize(
    "spec, expected",
    [
        (None, ITEMS),
        ("0:3", [0, 1, 2]),
        ("::4", [0, 4, 8]),
        ("-2:", [8, 9]),
        ("7", [7]),
        ("3, 1,3", [3, 1]),
        ("5:2", []),
    ],
)
def test_select(spec, expected):
    assert select(ITEMS, spec) == expected


@pytest.mark.parametrize(
    "spec, fragment",
    [
        ("a:b", "malformed"),
        ("::0", "step must not be 0"),
        ("12", "case 12 does not exist"),
        ("1;2", "malformed"),
    ],
)
def test_select_errors(spec, fragment):
    with pytest.raises(ValueError, match=fragment):
        select(ITEMS, spec)


def test_select_by_case_id():
    ids = [f"S/i1/t01/p01/s{k}" for k in ITEMS]
    assert select(ITEMS, "S/i1/t01/p01/s3, 1, Other/i1/t01/p01/s1", ids) == [3, 1]
    assert case_ids("S/i1/t01/p01/s3, 1") == ["S/i1/t01/p01/s3"] and case_ids("-5:") == []
    with pytest.raises(ValueError, match="empty case selection"):
        select(ITEMS, "  ")


def test_store_appends_and_repairs_a_torn_line(tmp_path):
    store = ResultStore(tmp_path / "results.jsonl")
    store.append({"method": "m", "scenario": "s", "case": 1, "model": None, "x": np.float64(2)})
    store.append({"method": "m", "scenario": "s", "case": 2, "model": None, "arr": np.ones(2)})
    with open(store.path, "ab") as handle:
        handle.write(b'{"method": "m", "scen')  # a write cut short
    reopened = ResultStore(store.path)
    rows = list(reopened.rows())
    assert [r["case"] for r in rows] == [1, 2] and rows[1]["arr"] == [1.0, 1.0]
    assert reopened.done() == {("m", "s", 1, None), ("m", "s", 2, None)}
    assert store.path.read_bytes().endswith(b"\n")


def jobs(n: int, **extra) -> list[dict]:
    return [{"method": "sq", "scenario": "s", "case": i, "model": None, **extra} for i in range(n)]


@pytest.mark.slow
def test_pool_runs_everything_and_survives_timeouts_crashes_and_errors():
    odd = [
        {"method": "sq", "scenario": "s", "case": 90, "model": None, "sleep": 30},
        {"method": "sq", "scenario": "s", "case": 91, "model": None, "crash": True},
        {"method": "sq", "scenario": "s", "case": 92, "model": None, "fail": True},
    ]
    work = [*jobs(4), *odd]
    results = {}
    start = time.monotonic()
    run_local(
        work,
        "tests.eval.jobs:square",
        lambda j, r: results.__setitem__(j["case"], r),
        workers=2,
        timeout=10.0,  # a busy machine's worker start (imports) fits in it; the 30 s sleep not
    )
    assert time.monotonic() - start < 28  # the sleeping job was stopped
    assert {c: results[c]["value"] for c in range(4)} == {0: 0, 1: 1, 2: 4, 3: 9}
    assert results[90]["error"] == "timeout" and "10 s" in results[90]["reason"]
    assert "worker crashed (exit code 3)" in results[91]["error"]
    assert results[92]["error"] == "RuntimeError: planned failure"


def test_execute_skips_finished_pairs(tmp_path):
    store = ResultStore(tmp_path / "r.jsonl")
    first = execute(jobs(3), "tests.eval.jobs:square", store, workers=1)
    assert len(first) == 3
    again = execute(jobs(5), "tests.eval.jobs:square", store, workers=2)
    assert sorted(r["case"] for r in again) == [3, 4]
    assert sorted(r["case"] for r in store.rows()) == [0, 1, 2, 3, 4]


RUN_SCRIPT = textwrap.dedent(
    """
    import sys
    from autotamp.eval.runner import execute
    from autotamp.eval.store import ResultStore
    jobs = [{"method": "sq", "scenario": "s", "case": i, "model": None, "sleep": 0.2}
            for i in range(12)]
    execute(jobs, "tests.eval.jobs:square", ResultStore(sys.argv[1]), workers=2)
    """
)


@pytest.mark.slow
def test_kill_minus_nine_loses_no_finished_pair(tmp_path):
    crashed, clean = tmp_path / "crashed.jsonl", tmp_path / "clean.jsonl"
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    proc = subprocess.Popen(
        [sys.executable, "-c", RUN_SCRIPT, str(crashed)], env=env, start_new_session=True
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if crashed.exists() and len(crashed.read_bytes().splitlines()) >= 3:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = list(ResultStore(crashed).rows())
    assert 3 <= len(partial) < 12
    subprocess.run(
        [sys.executable, "-c", RUN_SCRIPT, str(crashed)], env=env, check=True, timeout=120
    )
    subprocess.run([sys.executable, "-c", RUN_SCRIPT, str(clean)], env=env, check=True, timeout=120)

    def by_case(path):
        return {r["case"]: r for r in ResultStore(path).rows()}

    resumed, uninterrupted = by_case(crashed), by_case(clean)
    assert len(ResultStore(crashed).path.read_text().splitlines()) == 12  # no duplicates
    assert resumed == uninterrupted


def test_wilson_interval():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson_interval(165, 200)
    assert lo == pytest.approx(0.7664, abs=1e-3) and hi == pytest.approx(0.8708, abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_report_matches_the_rows(tmp_path):
    rows = []
    for scenario, method, outcomes in [
        ("HouseWorld1", "autotamp", [1, 1, 0, 1]),
        ("HouseWorld1", "end2end", [0, 0, 0, 0]),
        ("Rover", "autotamp", [1, 0]),
    ]:
        for i, ok in enumerate(outcomes):
            rows.append(
                {
                    "method": method,
                    "scenario": scenario,
                    "case": i,
                    "model": "m",
                    "success": bool(ok),
                    "cost_usd": 0.5,
                    "total_time_s": 2.0,
                }
            )
    report = Report(rows)
    text = report.markdown()
    assert "Table I" in text and "Table II" in text
    assert "75.0% (3/4)" in text and "0.0% (0/4)" in text and "50.0% (1/2)" in text
    lines = text.splitlines()
    end2end = next(i for i, line in enumerate(lines) if "End-to-end" in line)
    autotamp = next(i for i, line in enumerate(lines) if "AutoTAMP" in line)
    assert end2end < autotamp  # the paper's row order
    paths = report.write(tmp_path)
    csv_rows = paths["csv"].read_text().splitlines()
    assert csv_rows[0].startswith("model,method,scenario,successes,cases")
    assert any(r.startswith("m,autotamp,HouseWorld1,3,4,0.7500") for r in csv_rows)
    assert "| m | autotamp |" not in text  # labels, not ids
    assert json.dumps(rows)  # rows stay plain JSON


def test_progress_opens_and_sums_up_even_with_nothing_to_run():
    stream = io.StringIO()
    progress = Progress(0, stream=stream, every=3600)
    progress.begin(5, 2)
    progress.update(True, None)
    progress.update(False, None)
    assert stream.getvalue() == "5 pairs, 2 done already, 3 to run\n"  # no line yet: < 1 h
    progress.update(True, 0.5)  # the last pair always draws
    progress.close()
    lines = stream.getvalue().splitlines()
    assert lines[1].startswith("[") and "5/5" in lines[1]
    assert lines[2].startswith("ran 3 of 5 pairs in ")
    assert lines[2].endswith("2 succeeded, 1 failed; 2 were done already")
    idle = io.StringIO()
    nothing = Progress(0, stream=idle)
    nothing.begin(4, 4)
    nothing.close()
    assert idle.getvalue().splitlines() == [
        "4 pairs, 4 done already, 0 to run",
        "nothing left to run: all 4 pairs were done already",
    ]


def test_progress_in_logs_every_so_many_seconds():
    stream = io.StringIO()
    progress = Progress(0, stream=stream, every=1.0)
    progress.begin(3, 0)
    progress.update(True, None)  # at once: no line
    time.sleep(1.1)
    progress.update(True, None)  # a second later: a line
    assert len(stream.getvalue().splitlines()) == 2
