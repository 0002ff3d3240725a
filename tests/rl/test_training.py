"""Training end to end, for the plumbing (a few thousand steps; no success figure here)."""

from __future__ import annotations

import csv
import importlib.util
import json
import os
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
# A private local Ray needs no token; Ray reads this when it is imported.
os.environ.setdefault("RAY_AUTH_MODE", "disabled")


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SCENARIOS = ["HouseWorld1", "HouseWorld2", "ChipsChallenge", "Overcooked", "Rover", "Wall"]


@pytest.mark.slow
@pytest.mark.extras("torch", "stable_baselines3", "matplotlib")
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_ppo_trains_logs_evaluates_and_plots(scenario: str, tmp_path, capsys) -> None:
    """Every scenario's baseline, for the plumbing; HouseWorld1 through SB3's own vector
    env, the others through the native one."""
    train = _load("train_ppo")
    vector = "sb3" if scenario == "HouseWorld1" else "native"
    args = ["--scenario", scenario, "--steps", "2048", "--seeds", "0", "--n-envs", "2"]
    args += ["--n-steps", "256", "--eval-episodes", "2", "--out", str(tmp_path)]
    assert train.main([*args, "--vector", vector]) == 0
    result = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert result["scenario"] == scenario and 0.0 <= result["success_rate"] <= 1.0
    assert result["vector"] == vector
    with (tmp_path / f"{scenario}-seed0.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert rows and int(rows[-1]["steps"]) <= 2048 + 2 * 256
    assert all(r["success"] in ("0", "1") for r in rows)
    again = ["--scenario", scenario, "--out", str(tmp_path), "--evaluate", "--eval-episodes", "2"]
    assert train.main(again) == 0  # the saved model, reloaded
    row = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert row["seed"] == 0 and set(row) >= {"deterministic", "sampled"}
    assert (
        train.main(["--scenario", scenario, "--out", str(tmp_path), "--plot", str(tmp_path)]) == 0
    )
    assert (tmp_path / f"ppo-{scenario}.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
@pytest.mark.extras("ray.rllib", "torch")
def test_rllib_one_iteration_with_two_env_runners(capsys) -> None:
    rllib = _load("train_rllib")
    args = ["--scenario", "Wall", "--iterations", "1", "--env-runners", "2", "--rollout", "100"]
    assert rllib.main(args) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["iteration"] == 1 and line["env_steps"] >= 200
