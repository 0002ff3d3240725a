"""Procedural families: every registered family and level, generated, checked, read back.

Levels come from the registry (``autotamp_envs.procgen.FAMILIES``), so a new
family is tested without touching this file, except for its digests in
``procgen_digests.json`` (``python -m autotamp bench procgen --digests``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import autotamp_envs
from autotamp_envs import dataset
from autotamp_envs.procgen import CASES_PER_LEVEL, FAMILIES, digest, generate, levels
from autotamp_envs.procgen.family import limit_from_witness
from autotamp_envs.procgen.readback import (
    ReadbackError,
    constructs_of_formula,
    constructs_of_instruction,
)
from autotamp_envs.procgen.witness import check_witness
from autotamp_envs.registry import get_scenario

ROOT = Path(__file__).resolve().parents[2]
DIGESTS = json.loads((Path(__file__).parent / "procgen_digests.json").read_text())
LEVELS = [name for family in FAMILIES for name in levels(family)]
FIRST_AND_LAST = [name for family in FAMILIES for name in (levels(family)[0], levels(family)[-1])]


def test_every_family_has_five_registered_levels() -> None:
    for family in FAMILIES:
        names = levels(family)
        assert len(names) == 5
        for name in names:
            assert name in autotamp_envs.scenario_names()
            assert f"autotamp/{name}-v0" in gym.registry


@pytest.mark.parametrize("name", LEVELS)
def test_dataset_is_byte_stable(name: str) -> None:
    cases = dataset.load(name)
    assert len(cases) >= CASES_PER_LEVEL
    assert digest(name) == DIGESTS[name], f"{name}: the generated dataset changed"


def test_generation_is_the_same_in_a_fresh_process() -> None:
    name = LEVELS[1]
    code = f"from autotamp_envs.procgen import digest; print(digest({name!r}))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert out.stdout.strip() == digest(name)


@pytest.mark.parametrize("name", LEVELS)
def test_instructions_read_back_as_their_formulas(name: str) -> None:
    sc = get_scenario(name)
    for i in range(sc.cases):
        case = sc.case(i)
        said = constructs_of_instruction(case.instruction, case.regions)
        meant = constructs_of_formula(case.formula, case.regions)
        assert said == meant, f"{name} case {i}: {case.instruction!r} vs {case.formula!r}"


@pytest.mark.parametrize("name", LEVELS)
def test_witness_is_accepted_by_the_checker(name: str) -> None:
    sc = get_scenario(name)
    for i in (0, sc.cases - 1):
        outcome = check_witness(sc, i)
        assert outcome.success, (name, i, outcome.violations, outcome.task_failures)
        case = sc.case(i)
        assert dataset.load(name)[i].time_limit == limit_from_witness(case.witness_duration)
        assert case.witness_waypoints <= sc.waypoint_budget


def test_a_wrong_witness_is_refused() -> None:
    """The witness check is a real check: the witness cut short misses the task."""
    sc = get_scenario(LEVELS[0])
    case = sc.case(0)
    env = autotamp_envs.parallel_env(sc.name)
    env.reset(options={"case": 0})
    half = case.witness[0][: max(2, len(case.witness[0]) // 2)]
    _, _, _, _, infos = env.step({"agent_0": half})
    assert not infos["agent_0"]["success"]


def test_readback_tells_cases_apart() -> None:
    """An instruction with a sentence left out reads as less than its formula; nonsense fails."""
    sc = get_scenario(LEVELS[1])
    one = sc.case(0)
    said = constructs_of_instruction(one.instruction, one.regions)
    assert said == constructs_of_formula(one.formula, one.regions)
    dropped = one.instruction.rsplit(". ", 1)[0] + "."  # the last sentence left out
    assert constructs_of_instruction(dropped, one.regions) != said
    with pytest.raises(ReadbackError, match=r"cannot read|names no region"):
        constructs_of_instruction("Go to the moon.", one.regions)


def test_ambiguous_phrases_are_refused() -> None:
    from autotamp_envs.procgen.readback import read_ref
    from autotamp_envs.scenario import Region

    regions = [
        Region("A", "blue", "bedroom", (0, 1, 0, 1)),
        Region("B", "blue", "kitchen", (1, 2, 0, 1)),
        Region("C", "red", "bedroom", (2, 3, 0, 1)),
    ]
    assert read_ref("one of the blue rooms", regions, many_ok=True) == {"A", "B"}
    assert read_ref("any bedroom", regions, many_ok=True) == {"A", "C"}
    assert read_ref("the red room", regions, many_ok=True) == {"C"}
    with pytest.raises(ReadbackError, match="ambiguous"):
        read_ref("the blue room", regions, many_ok=True)
    with pytest.raises(ReadbackError, match="several"):
        read_ref("one of the kitchens", regions, many_ok=True)


def test_raw_knobs_make_cases_too() -> None:
    family = next(iter(FAMILIES.values()))
    knobs = family.knobs(1)
    a = generate(family, knobs, [1, 2, 3])
    b = generate(family, knobs, [1, 2, 3])
    c = generate(family, knobs, [1, 2, 4])
    assert a.formula == b.formula and a.obstacles == b.obstacles
    assert a.obstacles != c.obstacles


@pytest.mark.parametrize("name", FIRST_AND_LAST)
def test_per_reset_layouts_pass_gymnasiums_checks(name: str) -> None:
    env = gym.make(f"autotamp/{name}-v0", layout="per_reset")
    check_env(env.unwrapped, skip_render_check=True)
    obs1, _ = env.reset(seed=5)
    obs2, _ = env.reset(seed=5)
    obs3, _ = env.reset(seed=6)
    assert obs1["text"] == obs2["text"]
    assert not np.array_equal(obs1["obstacles"], obs3["obstacles"])
    data = [c.task.starts for c in dataset.load(name)]
    assert tuple(map(tuple, obs1["positions"].tolist())) not in data
    env.close()


@pytest.mark.parametrize("name", [levels(f)[1] for f in FAMILIES])
def test_per_reset_velocity_control_passes_gymnasiums_checks(name: str) -> None:
    """The RL form: velocity commands, the flat array observation, a layout per reset."""
    env = gym.make(f"autotamp/{name}-v0", control="velocity", observation="array",
                   layout="per_reset")  # fmt: skip
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    env.close()


@pytest.mark.parametrize("name", FIRST_AND_LAST)
def test_per_reset_layouts_pass_pettingzoos_checks(name: str) -> None:
    parallel_api_test(autotamp_envs.parallel_env(name, layout="per_reset"), num_cycles=2)


def test_a_fresh_layouts_witness_is_accepted() -> None:
    """A per-reset layout is a full case: its own witness passes the env's checker."""
    env = autotamp_envs.parallel_env(LEVELS[2], layout="per_reset")
    env.reset(seed=11)
    case = env.scenario.case_of(env.instance)
    _, _, _, _, infos = env.step({"agent_0": case.witness[0]})
    assert infos["agent_0"]["success"], infos["agent_0"]["violations"]


def test_fixed_scenarios_refuse_per_reset() -> None:
    with pytest.raises(ValueError, match="fixed layouts"):
        autotamp_envs.parallel_env("Wall", layout="per_reset")
    with pytest.raises(ValueError, match="layout must be"):
        autotamp_envs.parallel_env(LEVELS[0], layout="sometimes")


def test_waypoint_budget_binds() -> None:
    sc = get_scenario(LEVELS[0])
    env = autotamp_envs.parallel_env(sc.name, max_waypoints=1000)
    assert env.max_waypoints == sc.waypoint_budget
    env.reset(options={"case": 0})
    start = np.array(env.task.starts[0])
    too_many = np.array(
        [[*start, 0.0]] + [[*start, 0.1 * (k + 1)] for k in range(sc.waypoint_budget)]
    )
    with pytest.raises(ValueError, match="more than the maximum"):
        env.step({"agent_0": too_many})


def test_segment_box_distance_matches_dense_sampling() -> None:
    from autotamp_envs.procgen.clearance import segment_box_distance

    rng = np.random.default_rng(0)
    boxes = np.sort(rng.uniform(0, 4, size=(40, 2, 2)), axis=2).reshape(40, 4)
    for _ in range(30):
        a, b = rng.uniform(-1, 5, size=2), rng.uniform(-1, 5, size=2)
        got = segment_box_distance(a, b, boxes)
        s = np.linspace(0, 1, 4001)[:, None]
        pts = a + s * (b - a)
        dx = np.maximum(np.maximum(boxes[:, 0] - pts[:, :1], 0), pts[:, :1] - boxes[:, 1])
        dy = np.maximum(np.maximum(boxes[:, 2] - pts[:, 1:], 0), pts[:, 1:] - boxes[:, 3])
        want = np.hypot(dx, dy).min(axis=0)
        assert np.allclose(got, want, atol=2e-3)


@pytest.mark.parametrize("name", LEVELS)
def test_online_monitor_equals_offline_on_generated_formulas(name: str) -> None:
    """The RL reward's monitor agrees with the checker's robustness on a level's formulas."""
    from planners.stl import OnlineMonitor, parse, robustness

    sc = get_scenario(name)
    rng = np.random.default_rng(0)
    x0, x1, y0, y1 = sc.workspace
    for i in (0, 1, 2):
        case = sc.case(i)
        boxes = {r.name: list(r.box) for r in case.regions}
        f = parse(case.formula, boxes)
        mon = OnlineMonitor(f, boxes, n_agents=sc.n_agents)
        n = 200
        walks = [
            np.column_stack(
                [
                    x0 + np.cumsum(rng.normal(0, 0.3, n)) % (x1 - x0),
                    y0 + np.cumsum(rng.normal(0, 0.3, n)) % (y1 - y0),
                    np.arange(n) * 0.5,
                ]
            )
            for _ in range(sc.n_agents)
        ]  # one random walk per robot
        for k in range(0, n, 25):
            got = mon.update([w[k : k + 25] for w in walks])
            want = robustness(f, [w[: k + 25] for w in walks], boxes)
            assert got == pytest.approx(want, abs=1e-12), (name, i, k)


def test_vector_envs_of_a_level() -> None:
    """The ids' vector entry point: batched on the dataset layouts; one copy per env (so one
    fresh layout per env) with per-reset layouts."""
    name = f"autotamp/{LEVELS[0]}-v0"
    kw = {"vectorization_mode": "vector_entry_point", "control": "velocity", "observation": "array"}
    fresh = gym.make_vec(name, num_envs=2, layout="per_reset", **kw)
    obs, _ = fresh.reset(seed=0)
    assert obs.shape[0] == 2 and not np.array_equal(obs[0], obs[1])
    obs, *_ = fresh.step(fresh.action_space.sample())
    assert fresh.observation_space.contains(obs)
    batched = gym.make_vec(name, num_envs=3, **kw)
    obs, _ = batched.reset(seed=0)
    obs, *_ = batched.step(batched.action_space.sample())
    assert batched.observation_space.contains(obs)
