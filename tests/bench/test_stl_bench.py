"""``autotamp bench stl``: its baseline is a correct sliding min and its table prints."""

from __future__ import annotations

import numpy as np
import pytest

from autotamp.bench import robustness_speed as bench
from planners.stl import parse, robustness_signal


@pytest.mark.parametrize("w", [1, 3, 10])
def test_baseline_is_a_sliding_min(w: int) -> None:
    v = np.random.default_rng(w).normal(size=57)
    ref = np.array([v[k : k + w].min() for k in range(len(v))])
    assert np.array_equal(bench.sliding_min(v, w), ref)


def test_baseline_equals_the_monitor_on_the_benchmark_formula() -> None:
    traj = bench.trajectory(500)
    ours = robustness_signal(parse(bench.formula_text("G", 20)), traj, bench.REGIONS)
    base = bench.sliding_min(bench.enter_margin(traj, bench.REGIONS["A"]), 21)
    assert np.allclose(ours, base, rtol=0, atol=1e-12)


def test_table_prints(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["--sizes", "300", "--windows", "10", "--repeats", "1", "--no-rtamt"]
    online = ["--online-samples", "50", "--online-window", "10"]
    assert bench.main([*argv, *online, "--kinds", "F", "U"]) == 0
    out = capsys.readouterr().out
    assert "| F | 300 | 10 |" in out and "| U | 300 | 10 |" in out
    assert "| online | F[0,1] enter(A) | 50 |" in out
