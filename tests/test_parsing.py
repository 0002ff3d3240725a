"""Reading LLM answers: formulas, sub-tasks and waypoints."""

from __future__ import annotations

import numpy as np
import pytest

from agents.parsing import (
    ResponseParseError,
    extract_stl,
    extract_subtasks,
    extract_waypoints,
    syntax_problems,
)
from planners.stl import And, Enter, Finally, Globally, NotEnter

ROOMS = ["room1", "room2", "Kitchen"]


@pytest.mark.parametrize(
    "answer",
    [
        "['and', 'finally', 'enter(room1)', 'globally', 'not_enter(room2)']",
        "Sure! Here is the STL:\n['and', 'finally', 'enter(room1)', 'globally', "
        "'not_enter(room2)']\nIt says reach room1 and never room2.",
        "```\nF enter(room1) & G not_enter(room2)\n```",
        "Reasoning first...\nSTL: F enter(room1) & G not_enter(room2).",
        "A first try ['finally', 'enter(room9)'] is wrong; final: "
        "['and', 'finally', 'enter(room1)', 'globally', 'not_enter(room2)']",
    ],
)
def test_extract_stl(answer):
    formula, source = extract_stl(answer, ROOMS)
    assert formula == And(Finally(Enter("room1")), Globally(NotEnter("room2")))
    assert "room1" in source


def test_extract_stl_reports_checker_problems():
    with pytest.raises(ResponseParseError, match="'and' at token 1 needs 2 operands but has 1"):
        extract_stl("['and', 'finally', 'enter(room1)']", ROOMS)
    with pytest.raises(ResponseParseError, match="unknown region 'room7'"):
        extract_stl("STL: F enter(room7)", ROOMS)
    with pytest.raises(ResponseParseError, match="empty"):
        extract_stl("  ")
    assert syntax_problems("['finally', 'enter(room1)']", ROOMS) == []
    assert syntax_problems("['finally']", ROOMS)


def test_extract_subtasks():
    answer = "Plan: ['enter(Kitchen)', 'not_enter(room2)', 'enter(room1)', 'enter(room2, 1)']"
    assert extract_subtasks(answer, ROOMS) == [("Kitchen", None), ("room1", None), ("room2", 1)]
    with pytest.raises(ResponseParseError, match="unknown region"):
        extract_subtasks("['enter(Attic)']", ROOMS)
    with pytest.raises(ResponseParseError, match="no sub-tasks"):
        extract_subtasks("I would rather not.", ROOMS)


def test_extract_waypoints_single_agent():
    plan = extract_waypoints("Waypoints: [(0, 0, 0), (1.5, -2e-1, 1.0)] then stop")
    np.testing.assert_allclose(plan["agent_0"], [[0, 0, 0], [1.5, -0.2, 1.0]])
    with pytest.raises(ResponseParseError, match=r"\(x, y, t\) triples"):
        extract_waypoints("go north")


def test_extract_waypoints_multi_agent():
    names = ["robot_0", "robot_1"]
    by_line = "robot_0: [(0, 0, 0), (1, 1, 1)]\nrobot_1: [(2, 2, 0), (3, 3, 2)]"
    plans = extract_waypoints(by_line, names)
    np.testing.assert_allclose(plans["robot_1"], [[2, 2, 0], [3, 3, 2]])
    by_dict = "{'robot_0': [[0, 0, 0]], 'robot_1': [[5, 5, 0], [6, 6, 1]]}"
    assert extract_waypoints(by_dict, names)["robot_1"].shape == (2, 3)
    with pytest.raises(ResponseParseError, match="no waypoints found for robot_1"):
        extract_waypoints("robot_0: [(0, 0, 0)]", names)
