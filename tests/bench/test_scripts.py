"""The example scripts and the benchmark run end to end (tiny sizes; not timed)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from autotamp.bench import env_speed as bench

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_render_example_writes_one_png_per_scenario(tmp_path, capsys) -> None:
    assert _load("render_scenarios").main(["--out", str(tmp_path)]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) == 6 and all(p.read_bytes()[:4] == b"\x89PNG" for p in tmp_path.iterdir())
    assert capsys.readouterr().out.count("success=True") == 6


def test_random_velocity_example(capsys) -> None:
    assert (
        _load("random_velocity_policy").main(["--scenario", "Overcooked", "--episodes", "2"]) == 0
    )
    assert capsys.readouterr().out.count("episode ") == 2


def test_bench_env_main(capsys) -> None:
    args = ["--scenario", "Wall", "--repeats", "2", "--velocity-steps", "120"]
    vector = ["--vector-steps", "20", "--vector-envs", "4", "--vector-scenario", "Wall"]
    assert bench.main([*args, *vector, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["waypoints_step"]["agents"] == 4 and out["waypoints_step"]["success_rate"] == 1.0
    wall = out["velocity"]["Wall"]
    assert wall["dict"]["steps"] == 120 and wall["array"]["per_step_s"] > 0
    assert wall["dict"]["episode_steps"] == 50  # the 5 s limit at 0.1 s steps
    assert wall["dict"]["substeps_s"] > 0
    vec = out["vector"]["Wall"]
    assert vec["num_envs"] == 4 and vec["env_steps_per_s"] > 0
    assert vec["floor_env_steps_per_s"] > vec["env_steps_per_s"]  # the floor is only physics
    assert bench.main([*args, "--vector-steps", "0"]) == 0
    text = capsys.readouterr().out
    assert "velocity steps, zero commands" in text and "native vector env" not in text
