"""Every method, driven by scripted LLM answers, on real environments."""

from __future__ import annotations

import numpy as np
import pytest

from agents import METHODS, make_agent
from agents.episode import make_env, run_episode
from agents.llm import ScriptedClient
from planners import STLPlanner
from planners.stl import parse, to_preorder
from tests.budget import AGENT, SAFETY_TIMEOUT, WORK

# HouseWorld's default task: MasterBedroom, then RestRoom, then the goal point.
HOUSE_STL = "['finally', 'and', 'enter(MasterBedroom)', 'finally', 'enter(RestRoom)']"
WRONG_STL = "['finally', 'enter(RestRoom)']"  # forgets the bedroom


def episode(method: str, answers, scenario: str = "HouseWorld1", seed: int = 3, **options):
    llm = ScriptedClient(answers)
    agent = make_agent(method, llm=llm, **AGENT, **options)
    outcome = run_episode(agent, make_env(scenario, agent), seed=seed)
    return outcome, llm, agent


def test_registry_and_errors():
    assert list(METHODS) == [
        "end2end",
        "task_naive",
        "saycan",
        "task_feedback",
        "translate",
        "translate_syntax",
        "autotamp",
        "nl2tl",
        "oracle",
    ]
    with pytest.raises(ValueError, match="unknown method 'gpt'"):
        make_agent("gpt")
    with pytest.raises(ValueError, match="needs an LLM"):
        make_agent("autotamp")
    with pytest.raises(ValueError, match="malformed LLM spec"):
        make_agent("autotamp", llm="claude")


@pytest.mark.parametrize(
    "scenario", ["HouseWorld1", "HouseWorld2", "ChipsChallenge", "Overcooked", "Rover", "Wall"]
)
def test_oracle_succeeds_on_every_scenario(scenario):
    outcome = run_episode(make_agent("oracle", **AGENT), scenario, seed=0)
    assert outcome["success"], outcome["violations"]
    assert outcome["llm_calls"] == 0 and outcome["final_stl"]


def test_translate_good_answer():
    outcome, llm, _ = episode("translate", [f"Sure.\nSTL: {HOUSE_STL}"])
    assert outcome["success"] and len(llm.calls) == 1
    assert parse(outcome["final_stl"]) == parse("F (enter(MasterBedroom) & F enter(RestRoom))")
    assert "Instruction:" in llm.calls[0]["messages"][0]["content"]
    assert (
        "enter(MasterBedroom)" not in llm.calls[0]["messages"][0]["content"].split("Your task")[-1]
    )  # the reference formula never reaches the prompt


def test_translate_without_corrections_fails_on_a_syntax_error():
    outcome, llm, agent = episode("translate", ["STL: ['and', 'finally', 'enter(Kitchen)']"])
    assert not outcome["success"] and len(llm.calls) == 1
    assert any(e["kind"] == "no_plan" for e in agent.trace)


def test_syntax_loop_fixes_an_error_in_two_calls():
    bad = "STL: ['and', 'finally', 'enter(MasterBedroom)']"
    outcome, llm, agent = episode("translate_syntax", [bad, f"STL: {HOUSE_STL}"])
    assert outcome["success"] and len(llm.calls) == 2
    fix_prompt = llm.calls[1]["messages"][-1]["content"]
    assert "'and' at token 1 needs 2 operands but has 1" in fix_prompt
    assert [e["kind"] for e in agent.trace].count("check") == 1


def test_syntax_loop_gives_up_after_five_corrections():
    bad = "STL: ['finally']"
    outcome, llm, _ = episode("translate_syntax", [bad] * 6)
    assert not outcome["success"] and len(llm.calls) == 6


def test_autotamp_semantic_round_that_keeps_the_formula_stops():
    outcome, llm, agent = episode(
        "autotamp", [f"STL: {HOUSE_STL}", f"Verdict: correct\nSTL: {HOUSE_STL}"]
    )
    assert outcome["success"] and len(llm.calls) == 2
    semantic_prompt = llm.calls[1]["messages"][-1]["content"]
    assert "in(green MasterBedroom)" in semantic_prompt  # the planned state sequence
    assert [e["outcome"] for e in agent.trace if e["kind"] == "semantic"] == ["unchanged"]


def test_autotamp_semantic_round_that_changes_the_formula_replans():
    answers = [
        f"STL: {WRONG_STL}",
        f"Verdict: incorrect\nSTL: {HOUSE_STL}",
        f"Verdict: correct\nSTL: {HOUSE_STL}",
    ]
    outcome, llm, agent = episode("autotamp", answers)
    assert outcome["success"] and len(llm.calls) == 3
    assert [e["outcome"] for e in agent.trace if e["kind"] == "semantic"] == [
        "changed",
        "unchanged",
    ]
    assert sum(e["kind"] == "planner" for e in agent.trace) == 2


def test_nl2tl_lifts_translates_and_substitutes():
    lift = (
        "prop_1: enter(MasterBedroom)\nprop_2: enter(RestRoom)\n"
        "LIFTED: Go to prop_1 first, then to prop_2."
    )
    translated = "STL: ['finally', 'and', 'prop_1', 'finally', 'prop_2']"
    outcome, llm, _ = episode("nl2tl", [lift, translated, f"STL: {HOUSE_STL}"])
    assert outcome["success"] and len(llm.calls) == 3
    stage_two = llm.calls[1]["messages"]
    assert len(stage_two) == 1  # a fresh conversation that sees only the lifted sentence
    assert "Go to prop_1 first" in stage_two[0]["content"]
    assert "MasterBedroom" not in stage_two[0]["content"]


def waypoint_answer(plan: dict[str, np.ndarray]) -> str:
    lines = []
    for name, rows in plan.items():
        if len(plan) > 1:
            lines.append(f"{name}:")
        lines += [f"{x:.4f}, {y:.4f}, {t:.4f}" for x, y, t in rows]
    return "Waypoints:\n" + "\n".join(lines)


def oracle_plan(
    scenario: str, seed: int, planner: STLPlanner | None = None
) -> dict[str, np.ndarray]:
    agent = make_agent("oracle", planner=planner, **AGENT)
    env = make_env(scenario, agent)
    from agents.context import context_from_env

    obs, _ = env.reset(seed=seed)
    agent.reset(context_from_env(env, with_reference=True))
    return agent.act(obs)


def test_end2end_good_waypoints_succeed():
    good = waypoint_answer(oracle_plan("HouseWorld1", 3))
    outcome, llm, _ = episode("end2end", [good])
    assert outcome["success"] and len(llm.calls) == 1 and outcome["attempts"] == 1


def test_end2end_reprompts_with_the_environments_feedback():
    good = oracle_plan("HouseWorld1", 3)
    start = good["agent_0"][0]
    into_wall = f"{start[0]}, {start[1]}, 0\n{start[0]}, -1.49, 1.0\n"
    outcome, llm, _ = episode("end2end", [into_wall, waypoint_answer(good)])
    assert outcome["success"] and outcome["attempts"] == 2 and len(llm.calls) == 2
    assert "collided with wall" in llm.calls[1]["messages"][-1]["content"]


def test_end2end_multi_agent_blocks():
    good = waypoint_answer(oracle_plan("Wall", 0))
    outcome, _, _ = episode("end2end", [good], scenario="Wall", seed=0)
    assert outcome["success"]


def test_end2end_unreadable_answers_are_reprompted_then_fail():
    outcome, llm, agent = episode("end2end", ["I cannot do that."] * 6)
    assert not outcome["success"] and len(llm.calls) == 6
    assert any(e["kind"] == "no_plan" for e in agent.trace)


def test_task_naive_plans_each_subtask():
    outcome, llm, agent = episode("task_naive", ["PLAN: MasterBedroom, RestRoom"])
    assert outcome["success"] and len(llm.calls) == 1
    assert sum(e["kind"] == "planner" for e in agent.trace) == 2


def test_task_naive_multi_agent_plans_per_robot():
    answer = "\n".join(f"PLAN agent_{i}: goal{i + 1}" for i in range(4))
    outcome, _, agent = episode("task_naive", [answer], scenario="Wall", seed=0)
    assert sum(e["kind"] == "planner" for e in agent.trace) == 4
    assert isinstance(outcome["success"], bool)  # uncoordinated robots may collide


def test_task_feedback_reprompts_on_unknown_and_infeasible_subtasks():
    answers = ["PLAN: Attic", "PLAN: MasterBedroom, RestRoom"]
    outcome, llm, _ = episode("task_feedback", answers)
    assert outcome["success"] and len(llm.calls) == 2
    assert "unknown region(s) Attic" in llm.calls[1]["messages"][-1]["content"]


def test_task_feedback_reports_subtasks_past_the_time_limit():
    # HouseWorld2 has a hard time limit: shuttling between far rooms cannot fit in it.
    shuttle = "PLAN: " + ", ".join(["Kitchen", "MasterBedroom"] * 15)
    answers = [shuttle, "PLAN: MasterBedroom, RestRoom"]
    outcome, llm, _ = episode("task_feedback", answers, scenario="HouseWorld2")
    assert outcome["success"] and len(llm.calls) == 2
    feedback = llm.calls[1]["messages"][-1]["content"]
    assert "enter(Kitchen)" in feedback and "no feasible path in the" in feedback


def saycan_answers(regions: list[str], sequence: list[str]) -> list[str]:
    candidates = [*regions, "done"]
    out = []
    for choice in [*sequence, "done"]:
        out.append(
            "Reasoning: next.\n"
            + "\n".join(
                f"{k}: {0.9 if c == choice else 0.1 / len(candidates):.3f}"
                for k, c in enumerate(candidates, start=1)
            )
        )
    return out


def test_saycan_steps_through_rated_candidates():
    from autotamp_envs import get_scenario

    regions = [r.name for r in get_scenario("HouseWorld1").instances[0].regions]
    outcome, llm, agent = episode("saycan", saycan_answers(regions, ["MasterBedroom", "RestRoom"]))
    assert outcome["success"] and len(llm.calls) == 3
    assert "1. enter(" in llm.calls[0]["messages"][-1]["content"]
    assert sum(e["kind"] == "saycan" for e in agent.trace) == 3


def saycan_scorer(sequence: list[str]):
    """Log-probabilities favouring the next region of ``sequence`` after the prompt's history."""

    def score(prompt: str, continuations) -> list[float]:
        done = prompt.rsplit("Sub-tasks done so far:", 1)[1].splitlines()[0]
        n = done.count("enter(")
        want = f" enter({sequence[n]})" if n < len(sequence) else " done"
        return [-0.2 if c == want else -6.0 for c in continuations]

    return score


def test_saycan_scores_by_logprobs_where_the_backend_has_them():
    llm = ScriptedClient([], scorer=saycan_scorer(["MasterBedroom", "RestRoom"]))
    agent = make_agent("saycan", llm=llm, **AGENT)
    outcome = run_episode(agent, make_env("HouseWorld1", agent), seed=3)
    assert outcome["success"] and outcome["llm_calls"] == 3
    assert [set(c) for c in llm.calls] == [{"score"}] * 3  # no rating prompt was sent
    first = llm.calls[0]["score"]
    assert first["prompt"].endswith("Sub-tasks done so far: none\nNext sub-task:")
    assert " done" in first["continuations"] and " enter(RestRoom)" in first["continuations"]
    assert "enter(MasterBedroom)" in llm.calls[1]["score"]["prompt"].splitlines()[-2]
    scores = [e["scores"] for e in agent.trace if e["kind"] == "saycan"]
    assert max(scores[0], key=scores[0].get) == "enter(MasterBedroom)"


def test_saycan_falls_back_to_rating_when_the_server_has_no_logprobs():
    from autotamp_envs import get_scenario
    from tests.llm.fake_server import FakeServer, chat_completion

    regions = [r.name for r in get_scenario("HouseWorld1").instances[0].regions]
    with FakeServer() as server:
        server.answers.append((404, {"error": "no /completions here"}))
        server.answers += [
            (200, chat_completion(a))
            for a in saycan_answers(regions, ["MasterBedroom", "RestRoom"])
        ]
        agent = make_agent("saycan", llm=f"openai:{server.url}/v1#m", **AGENT)
        outcome = run_episode(agent, make_env("HouseWorld1", agent), seed=3)
    assert outcome["success"]
    paths = [r["path"] for r in server.requests]
    assert paths == ["/v1/completions"] + ["/v1/chat/completions"] * 3
    assert sum(e["kind"] == "scoring" for e in agent.trace) == 1  # the fallback, once


def test_saycan_scoring_option_is_checked():
    with pytest.raises(ValueError, match="needs a client with token log-probabilities"):
        make_agent("saycan", llm=ScriptedClient([]), scoring="logprobs")
    with pytest.raises(ValueError, match="scoring must be one of"):
        make_agent("saycan", llm=ScriptedClient([]), scoring="likelihood")


@pytest.mark.parametrize("method", ["saycan", "task_feedback"])
def test_single_agent_methods_refuse_multi_agent_scenarios(method):
    agent = make_agent(method, llm=ScriptedClient([]))
    with pytest.raises(ValueError, match="single-agent only"):
        run_episode(agent, make_env("Wall", agent), seed=0)


@pytest.mark.parametrize(
    "method",
    [
        "translate",
        "translate_syntax",
        "autotamp",
        "nl2tl",
        "task_naive",
        "task_feedback",
        "end2end",
    ],
)
@pytest.mark.parametrize(
    "answer", ["", "Sorry, I can't help.", "STL: ['and', 'finally'", "PLAN: , ,", "1, 2, banana"]
)
def test_malformed_answers_never_crash(method, answer):
    outcome, _, _ = episode(method, lambda request: answer)
    assert not outcome["success"]
    assert outcome["llm_calls"] >= 1


SCENARIOS = ["HouseWorld1", "HouseWorld2", "ChipsChallenge", "Overcooked", "Rover", "Wall"]


def good_answer(method: str, scenario: str, seed: int, planner: STLPlanner | None = None):
    """A correct answer in the method's format, built from the reference (test-side only)."""
    import autotamp_envs

    env = autotamp_envs.parallel_env(scenario, instance=None)  # as make_env: drawn per reset
    env.reset(seed=seed)
    stl = f"STL: {to_preorder(parse(env.task.formula))}"
    if method in ("translate", "translate_syntax"):
        return [stl]
    if method == "autotamp":
        return [stl, f"Verdict: correct\n{stl}"]
    if method == "nl2tl":
        names = sorted(parse(env.task.formula).regions())
        lift = "\n".join(f"prop_{i}: enter({n})" for i, n in enumerate(names, 1))
        return [f"{lift}\nLIFTED: the task", stl, f"Verdict: correct\n{stl}"]
    if method == "end2end":
        return [waypoint_answer(oracle_plan(scenario, seed, planner))]
    region = next(iter(env.instance.regions)).name
    if method == "saycan":  # the first region, then done (whatever is feasible)
        n = len(env.instance.regions) + 1
        calls = []

        def rate(request):
            calls.append(request)
            pick = 1 if len(calls) == 1 else n
            return "\n".join(f"{k}: {1.0 if k == pick else 0.0}" for k in range(1, n + 1))

        return rate
    if env.scenario.n_agents == 1:
        return [f"PLAN: {region}"] * 6
    return ["\n".join(f"PLAN {a}: {region}" for a in env.possible_agents)]


# The oracle on every scenario is test_oracle_succeeds_on_every_scenario (the same episode).
SUPPORTED = [
    (m, s)
    for m in METHODS
    for s in SCENARIOS
    if m != "oracle"
    and (METHODS[m].multi_agent or s in ("HouseWorld1", "HouseWorld2", "ChipsChallenge"))
]

#: One planner per scenario for the methods below: they all plan the scenario's reference
#: task on the same episode, so after the first one the planner starts from its solution
#: (a warm start, which still verifies the plan against the method's own formula). Planning
#: from cold is test_oracle_succeeds_on_every_scenario's and the planner tests'.
_PLANNERS: dict[str, STLPlanner] = {}


def shared_planner(scenario: str) -> STLPlanner:
    if scenario not in _PLANNERS:
        _PLANNERS[scenario] = STLPlanner(seed=0, timeout=SAFETY_TIMEOUT, **WORK)
    return _PLANNERS[scenario]


@pytest.mark.parametrize("method, scenario", SUPPORTED)
def test_every_method_runs_on_every_scenario_it_supports(method, scenario):
    answer = good_answer(method, scenario, 0, planner=shared_planner(scenario))
    outcome, llm, _ = episode(method, answer, scenario, seed=0, planner=shared_planner(scenario))
    assert len(llm.calls) >= 1
    assert isinstance(outcome["success"], bool) and outcome["attempts"] >= 1
    if method in ("translate", "translate_syntax", "autotamp", "nl2tl", "end2end"):
        assert outcome["success"], outcome["violations"]  # the answer was the right one


def test_the_planner_keeps_to_the_cases_waypoint_budget():
    """A case allowing fewer waypoints than the planner's own limit plans within it."""
    agent = make_agent("oracle", **AGENT)
    env = make_env("HouseWorld1", agent, max_waypoints=6)
    outcome = run_episode(agent, env, seed=3)
    assert agent.case_planner().options.max_waypoints == 6
    assert agent.planner.options.max_waypoints == 64  # the agent's own planner is unchanged
    plans = [e for e in agent.trace if e["kind"] == "planner"]
    assert plans, "the oracle planned"
    assert outcome["success"], outcome
