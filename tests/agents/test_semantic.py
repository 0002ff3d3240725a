"""AutoTAMP's semantic check: what the model is shown after a plan, and after a planner failure."""

from __future__ import annotations

import itertools
import json
import re

import numpy as np
import pytest

from agents import make_agent
from agents.base import load_prompt
from agents.context import context_from_env
from agents.episode import make_env, run_episode
from agents.llm import ScriptedClient
from agents.semantic import failure_report, visits
from autotamp_envs import dataset
from planners import PlanResult
from planners.stl import parse, state_sequence, to_preorder
from tests.budget import AGENT

# A 0.2 m door between two rooms; a 5 m/s robot crosses it in 0.04 s, between two waypoints.
ROOMS = {"west": [0, 1.5, 0, 2], "door": [2.02, 2.22, 0, 2], "east": [3, 5, 0, 2]}
COLORS = {"west": "blue", "door": "red", "east": "green"}
FAST = np.array([[0.5, 1.0, 0.0], [4.5, 1.0, 0.8]])


def test_a_thin_door_crossed_between_waypoints_appears_with_its_times():
    # What a 0.05 s resampling shows: the door falls between two samples (x = 2.0, 2.25).
    times = np.arange(0.0, 0.8 + 1e-9, 0.05)
    sampled = np.column_stack([np.interp(times, [0, 0.8], [0.5, 4.5]), np.ones_like(times), times])
    assert "in(red door)" not in [label for label, _ in state_sequence(sampled, ROOMS, COLORS)]

    shown = visits(FAST, ROOMS, COLORS)
    assert [v[0] for v in shown] == [
        "in(blue west)",
        "in(road)",
        "in(red door)",
        "in(road)",
        "in(green east)",
    ]
    door = shown[2]
    assert door[1] == pytest.approx((2.02 - 0.5) / 5, abs=1e-3)
    assert door[2] == pytest.approx((2.22 - 0.5) / 5, abs=1e-3)
    assert shown[-1][2] == 0.8  # the last stay ends with the plan
    assert all(a[2] == b[1] for a, b in itertools.pairwise(shown))


@pytest.mark.parametrize("seed", range(5))
def test_visits_agree_with_a_very_dense_state_sequence(seed):
    rng = np.random.default_rng(seed)
    regions = {
        f"r{i}": sorted(rng.uniform(0, 10, 2)) + sorted(rng.uniform(0, 10, 2)) for i in range(6)
    }
    regions = {k: [v[0], v[1], v[2], v[3]] for k, v in regions.items()}
    points = rng.uniform(0, 10, (8, 2))
    plan = np.column_stack([points, np.cumsum(np.r_[0.0, rng.uniform(0.5, 2.0, 7)])])
    times = np.linspace(0.0, plan[-1, 2], 400_001)
    dense = np.column_stack(
        [np.interp(times, plan[:, 2], plan[:, 0]), np.interp(times, plan[:, 2], plan[:, 1]), times]
    )
    reference = state_sequence(dense, regions)
    shown = visits(plan, regions)
    assert [v[0] for v in shown] == [label for label, _ in reference]
    for (_, t_in, _), (_, t_ref) in zip(shown, reference, strict=True):
        assert t_in == pytest.approx(t_ref, abs=2e-3)


def test_visits_reject_a_malformed_plan():
    with pytest.raises(ValueError, match=r"\(N, 3\) array"):
        visits(np.zeros((3, 2)), ROOMS)


def test_a_chips_challenge_plan_shows_every_door_it_crosses():
    agent = make_agent("autotamp", llm=ScriptedClient([]), **AGENT)
    env = make_env("ChipsChallenge", agent)
    env.reset(seed=0, options={"case": 0})
    agent.reset(context_from_env(env))
    formula = parse(dataset.load("ChipsChallenge")[0].reference_stl)
    result = agent.solve(formula)
    assert result.solved
    text = agent.outcome_text(formula, result)
    assert text.startswith("Planned trajectory, as [state, entry time, exit time]")
    # The same plan on a 0.1 ms resampling: every door it crosses, in order.
    w = result.waypoints[0]
    times = np.arange(0.0, w[-1, 2], 1e-4)
    dense = np.column_stack(
        [np.interp(times, w[:, 2], w[:, 0]), np.interp(times, w[:, 2], w[:, 1]), times]
    )
    ctx = agent.context
    labels = [label for label, _ in state_sequence(dense, ctx.regions, ctx.colors)]
    shown = json.loads(text.splitlines()[1])
    assert [v[0] for v in shown] == labels
    assert sum("door" in label for label in labels) >= 5


def test_the_check_after_a_planner_timeout_reports_the_failure_not_a_trajectory():
    case = dataset.load("HouseWorld2")[183]  # every room, the living room between, end in one
    stl = f"STL: {to_preorder(parse(case.reference_stl))}"
    llm = ScriptedClient([stl, f"Verdict: correct\n{stl}"])
    agent = make_agent("autotamp", llm=llm, planner_timeout=0.01)
    outcome = run_episode(agent, make_env("HouseWorld2", agent), case=183)
    prompt = llm.calls[1]["messages"][-1]["content"].split("===== Your task =====")[1]
    assert "Planner result: FAILED (timeout): no plan found within 0.01 s" in prompt
    assert "Every plan must end by t = 3.48 s" in prompt
    assert "keep it unchanged" in prompt
    assert "Planned trajectory" not in prompt and "in(road)" not in prompt
    checks = [e for e in agent.trace if e["kind"] == "semantic"]
    assert checks == [
        {"kind": "semantic", "round": 1, "shown": "planner_failure", "outcome": "unchanged"}
    ]
    assert outcome["semantic_rounds"] == 1 and outcome["failure_checks"] == 1


def test_a_failure_check_that_corrects_the_formula_replans_and_then_shows_the_plan():
    wrong = "STL: ['and', 'globally', 'enter(Kitchen)', 'finally', 'enter(RestRoom)']"
    right = "STL: ['finally', 'and', 'enter(MasterBedroom)', 'finally', 'enter(RestRoom)']"
    llm = ScriptedClient([wrong, f"Verdict: incorrect\n{right}", f"Verdict: correct\n{right}"])
    agent = make_agent("autotamp", llm=llm, **AGENT)
    outcome = run_episode(agent, make_env("HouseWorld1", agent), seed=3)
    first = llm.calls[1]["messages"][-1]["content"].split("===== Your task =====")[1]
    second = llm.calls[2]["messages"][-1]["content"].split("===== Your task =====")[1]
    assert "Planner result: FAILED" in first
    assert "G enter(Kitchen)" in first  # the part the best attempt missed
    assert "Planned trajectory" in second and "in(green MasterBedroom)" in second
    assert [e["shown"] for e in agent.trace if e["kind"] == "semantic"] == [
        "planner_failure",
        "plan",
    ]
    assert outcome["success"] and outcome["failure_checks"] == 1


def test_the_prompts_failure_examples_are_what_the_method_writes():
    examples = load_prompt("semantic_check").template.split("===== Your task =====")[0]
    shown = re.findall(r"Planner result: FAILED \((\w+)\).*?wrong\.\n", examples, re.S)
    assert len(shown) == 2
    for block in re.findall(r"(Planner result: FAILED.*?wrong\.)\n", examples, re.S):
        status = re.match(r"Planner result: FAILED \((\w+)\)", block).group(1)
        limit = float(re.search(r"end by t = ([\d.]+) s", block).group(1))
        unmet = re.findall(r"^  (.+)$", block, re.M)
        message = re.search(r"^The planner's own words: (.+)\.$", block, re.M).group(1)
        result = PlanResult(status, [], -1.0, 30.0, 0, message)
        assert failure_report(result, timeout=30, time_limit=limit, unmet=unmet) == block
