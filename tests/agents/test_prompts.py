"""The prompts' in-context examples follow their own rules and name nothing of the benchmark."""

from __future__ import annotations

import re
from importlib import resources

import numpy as np
import pytest

import autotamp_envs
from agents.parsing import extract_stl, extract_waypoints
from autotamp_envs import dataset
from planners.planning.geometry import segment_box_distance
from planners.stl import check_syntax

PROMPTS = resources.files("agents").joinpath("prompts")
BOX = r"\[(-?[\d.]+), (-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\]"


def text(name: str) -> str:
    return PROMPTS.joinpath(f"{name}.txt").read_text()


def examples(name: str) -> list[tuple[str, str]]:
    """(environment, response) of each in-context example of a prompt."""
    body = text(name).split("===== Your task =====")[0]
    blocks = re.split(r"===== Example \d =====\n", body)[1:]
    assert len(blocks) == 5, f"{name} has {len(blocks)} examples, not 5"
    return [tuple(block.split("\nResponse:\n", 1)) for block in blocks]


def section(environment: str, title: str) -> dict[str, list[float]]:
    part = environment.split(f"{title} (")[1].split("\n\n")[0]
    return {
        m.group(1): [float(v) for v in m.groups()[-4:]]
        for m in re.finditer(rf"^  (\w+): .*?{BOX}$", part, re.M)
    }


@pytest.mark.parametrize("name", ["translate", "semantic_check"])
def test_example_formulas_use_only_the_example_regions(name):
    for environment, response in examples(name):
        regions = list(section(environment, "Regions"))
        n_agents = int(re.search(r"Robots: (\d+)", environment).group(1))
        formula, _ = extract_stl(response, regions, n_agents=n_agents)
        assert not check_syntax(formula, regions, n_agents=n_agents)


def test_end2end_examples_keep_the_stated_rules():
    for environment, response in examples("end2end"):
        agents = re.findall(r"^  (agent_\d+): start", environment, re.M)
        starts = re.findall(r"^  agent_\d+: start \((-?[\d.]+), (-?[\d.]+)\)", environment, re.M)
        vmax = float(re.search(r"vmax = ([\d.]+)", environment).group(1))
        radius = float(re.search(r"radius ([\d.]+) m", environment).group(1))
        walls = np.array(list(section(environment, "Obstacles").values()))
        plans = extract_waypoints(response, agents)
        # The reasoning may hold any numbers: only the lines after "Waypoints:" are the plan.
        reasoning = response.split("Waypoints:")[0]
        assert re.search(r"\d.*\d.*\d", reasoning)
        alone = extract_waypoints(response.split("Waypoints:")[1], agents)
        assert all(np.array_equal(plans[a], alone[a]) for a in agents)
        for agent, start in zip(agents, starts, strict=True):
            w = plans[agent]
            assert tuple(w[0]) == (float(start[0]), float(start[1]), 0.0)
            steps = np.diff(w, axis=0)
            assert (steps[:, 2] > 0).all()
            assert (np.hypot(steps[:, 0], steps[:, 1]) / steps[:, 2] <= vmax).all()
            clearance = segment_box_distance(w[:-1, :2], w[1:, :2], walls)
            assert clearance.min() > radius, f"{agent} touches an obstacle"


def test_reasoning_numbers_before_the_waypoints_line_are_not_read():
    answer = "Reasoning: from (1, 2, 0) to (3, 4, 5).\n7, 8, 9\nWaypoints:\n1, 2, 0\n3, 4, 5\n"
    assert extract_waypoints(answer)["agent_0"].tolist() == [[1, 2, 0], [3, 4, 5]]
    legacy = "1, 2, 0\n3, 4, 5"  # no label: every waypoint line is read, as before
    assert extract_waypoints(legacy)["agent_0"].tolist() == [[1, 2, 0], [3, 4, 5]]


def test_prompts_name_no_benchmark_region_or_instruction():
    names, sentences = set(), set()
    for scenario in dataset.counts():
        env = autotamp_envs.parallel_env(scenario)
        for case in dataset.load(scenario)[::25]:
            env.reset(seed=0, options={"case": case.index})
            names |= {r.name for r in env.instance.regions}
        sentences |= {c.instruction for c in dataset.load(scenario)}
    for path in PROMPTS.iterdir():
        if path.name.endswith(".txt"):
            prompt = path.read_text()
            assert not [n for n in names if re.search(rf"\b{re.escape(n)}\b", prompt)], path.name
            assert not [s for s in sentences if s in prompt], path.name


# The benchmark cases where a model found no rule, and the rule each prompt now gives.
RULES = [
    (
        "HouseWorld2",
        63,
        "exactly X (Office rather than Office2",
    ),  # "the bedroom": Bedroom or MasterBedroom
    ("HouseWorld2", 123, "Inviting wording"),  # "feel free to explore"
    ("HouseWorld2", 183, '"Final destination R"'),  # beside a goal point outside the regions
    ("HouseWorld2", 183, "may have decimals"),  # its time limit is 3.48 s
    ("Overcooked", 0, '"Whichever robot'),  # "whichever robot picks it up must carry it back"
]


@pytest.mark.parametrize("scenario, case, rule", RULES)
def test_the_translation_prompt_a_model_gets_answers_the_cases_ambiguity(scenario, case, rule):
    from agents import make_agent
    from agents.episode import make_env, run_episode
    from agents.llm import ScriptedClient

    llm = ScriptedClient(["STL: ['finally', 'enter(nowhere)']"])
    agent = make_agent("translate", llm=llm, planner_timeout=1)
    run_episode(agent, make_env(scenario, agent), case=case)
    prompt = llm.calls[0]["messages"][0]["content"]
    assert dataset.load(scenario)[case].instruction in prompt
    assert rule in prompt.split("Five examples follow.")[0]


def test_a_window_past_the_plans_end_is_judged_as_the_check_prompt_says():
    from planners.stl import parse, robustness

    t = np.linspace(0.0, 2.0, 21)  # the plan ends at 2 s, inside R
    inside = np.column_stack([np.full_like(t, 0.5), np.full_like(t, 0.5), t])
    regions = {"R": [0, 1, 0, 1]}
    assert robustness(parse("G[1,3] enter(R)"), inside, regions) > 0  # checked up to the end
    assert robustness(parse("F[1.5,4] enter(R)"), inside, regions) > 0
    assert robustness(parse("F[3,4] enter(R)"), inside, regions) < 0  # starts after the end
    assert "A plan is judged only up to its end" in text("semantic_check")
