"""A scenario of one's own, registered from outside the package, is a full citizen.

It gets a Gymnasium id, a PettingZoo env, dataset cases drawn from its own
instruction file, and an ``autotamp eval`` run, without any other file changing.
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import autotamp_envs
from autotamp_envs import Region, Scenario, dataset, register_scenario, unregister_scenario
from autotamp_envs.dataset.build import build
from autotamp_envs.routes import timed_polyline

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = "tests.envs.toy_scenario"


@pytest.fixture
def toy() -> Iterator[type[Scenario]]:
    module = importlib.import_module(PLUGIN)
    register_scenario(module.ToyRooms)  # again after an earlier test's clean-up
    yield module.ToyRooms
    unregister_scenario("ToyRooms")
    sys.modules.pop(PLUGIN, None)


def _plan(start: tuple[float, float]) -> np.ndarray:
    """A by-hand plan: into A, round the wall's lower end, into B, at 0.5 m/s."""
    return timed_polyline([start, (1.0, 0.8), (2.0, 0.6), (3.0, 0.8)], 0.5)


def test_registered_everywhere(toy: type[Scenario]) -> None:
    assert "ToyRooms" in autotamp_envs.scenario_names()
    assert "ToyRooms" in autotamp_envs.single_agent_names()
    assert dataset.groups()["ToyRooms"] == ("ToyRooms",)


def test_gym_id_runs_a_successful_episode(toy: type[Scenario]) -> None:
    env = gym.make("autotamp/ToyRooms-v0")
    obs, _ = env.reset(seed=3)
    assert "Visit the red room A first" in obs["text"]
    _obs, _r, terminated, _t, info = env.step(_plan(tuple(obs["positions"][0])))
    assert terminated and info["success"], info["violations"]
    env.close()


def test_parallel_env_passes_pettingzoos_checks(toy: type[Scenario]) -> None:
    parallel_api_test(autotamp_envs.parallel_env("ToyRooms"), num_cycles=3)


def test_dataset_cases_come_from_its_instruction_file(toy: type[Scenario]) -> None:
    cases = dataset.load("ToyRooms")
    assert [c.id for c in cases] == [
        f"ToyRooms/i1/t01/p{p:02d}/s{s}" for p in (1, 2) for s in (1, 2)
    ]  # the file's first paragraph is the base, two paraphrases, two draws each
    assert cases[0].instruction.startswith("Go into room A")
    assert cases[0].base_instruction.startswith("Visit the red room A first")
    assert {c.reference_stl for c in cases} == {"F (enter(A) & F enter(B))"}
    assert len({c.starts for c in cases}) == 4  # every case its own draw
    assert dataset.load("ToyRooms")[2].starts == cases[2].starts  # from the seed: stable


def test_registering_a_taken_name_is_refused(toy: type[Scenario]) -> None:
    clash = type("ToyRooms2", (toy,), {})
    with pytest.raises(ValueError, match="taken by"):
        register_scenario(clash)
    with pytest.raises(TypeError, match="Scenario subclass"):
        register_scenario(dict)  # type: ignore[arg-type]


def test_unregistered_is_gone(toy: type[Scenario]) -> None:
    unregister_scenario("ToyRooms")
    try:
        assert "ToyRooms" not in autotamp_envs.scenario_names()
        with pytest.raises(gym.error.NameNotFound):
            gym.make("autotamp/ToyRooms-v0")
        with pytest.raises(ValueError, match="unknown scenario"):
            dataset.load("ToyRooms")
    finally:
        register_scenario(toy)


def test_autotamp_eval_runs_it_through_a_plugin(toy: type[Scenario], tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "autotamp.cli", "eval", "--plugin", PLUGIN, "--scenario",
         "ToyRooms", "--method", "oracle", "--workers", "1", "--out", str(out),
         "--no-pictures"],
        capture_output=True, text=True, timeout=300, env=env, cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 4 and all(r["scenario"] == "ToyRooms" for r in rows)
    assert all(r["success"] for r in rows), [r.get("violations") for r in rows]
    assert "ToyRooms: Toy Constraint" in proc.stdout and "100.0% (4/4)" in proc.stdout


def test_an_unknown_region_colour_is_an_error_naming_the_colours() -> None:
    with pytest.raises(ValueError, match=r"unknown colour 'teal'; the colours are cyan, red"):
        Region("A", "teal", "room", (0.5, 1.5, 0.5, 1.5))


def _fixed_duration(group: str, case: dict, formula: str) -> dict:
    """A stand-in reference duration (the build's ``durations`` hook), so nothing plans."""
    return {"reference_duration": 2.0, "reference": "a test's plan"}


def test_a_limit_of_its_own_rule_is_not_explained_by_the_papers(
    toy: type[Scenario], tmp_path: Path
) -> None:
    class ToyLimit(toy):  # type: ignore[misc, valid-type]
        name = "ToyLimit"
        hard_time_limit = True
        dataset_file = str(tmp_path / "toy_limit.json")

        def time_limit(self, instance: Any, reference_duration: float | None) -> float:
            return 9.0  # not the paper's rule (which gives 2 s here)

    register_scenario(ToyLimit)
    try:
        build(path=ToyLimit.dataset_file, groups=["ToyLimit"], durations=_fixed_duration)
        text = dataset.describe_case(dataset.load("ToyLimit")[0])
        assert "time limit: 9 s" in text and "the larger is kept" not in text
        assert "ToyLimit.time_limit, the scenario's own rule, gives this limit" in text
    finally:
        unregister_scenario("ToyLimit")


def test_a_plugin_with_an_unknown_colour_is_a_one_line_error(tmp_path: Path) -> None:
    module = tmp_path / "teal_rooms.py"
    source = (ROOT / "tests" / "envs" / "toy_scenario.py").read_text()
    source = source.replace('"ToyRooms"', '"TealRooms"').replace('"red"', '"teal"')
    module.write_text(source)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "autotamp", "eval", "--plugin", str(module)],
        capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "unknown colour 'teal'; the colours are" in proc.stderr
