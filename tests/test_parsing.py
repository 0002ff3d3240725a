"""Reading LLM answers by the response conventions: STL:, PLAN: and x, y, t lines."""

from __future__ import annotations

import numpy as np
import pytest

from agents.parsing import ResponseParseError, extract_plan, extract_stl, extract_waypoints
from planners.stl import And, Enter, Finally, Globally, NotEnter

ROOMS = ["room1", "room2", "Kitchen"]
EXPECTED = And(Finally(Enter("room1")), Globally(NotEnter("room2")))


@pytest.mark.parametrize(
    "answer",
    [
        "STL: ['and', 'finally', 'enter(room1)', 'globally', 'not_enter(room2)']",
        "Sure! Reasoning first.\nSTL: ['and', 'finally', 'enter(room1)', 'globally', "
        "'not_enter(room2)']\nThat is my answer.",
        "```\nSTL: F enter(room1) & G not_enter(room2)\n```",
        "**STL:** F enter(room1) & G not_enter(room2).",
        "stl:   F enter(room1) & G not_enter(room2)   ",
        "First try:\nSTL: F enter(room9)\nCorrected:\nSTL: F enter(room1) & G not_enter(room2)",
        "STL: ['and',\n  'finally', 'enter(room1)',\n  'globally', 'not_enter(room2)']",
    ],
)
def test_extract_stl(answer):
    formula, source = extract_stl(answer, ROOMS)
    assert formula == EXPECTED
    assert "room1" in source


@pytest.mark.parametrize(
    "answer, fragment",
    [
        ("", "empty"),
        ("F enter(room1)", "no line starts with 'STL:'"),
        ("STL:", "the 'STL:' line is empty"),
        ("STL: ['and', 'finally', 'enter(room1)']", "'and' at token 1 needs 2 operands but has 1"),
        ("STL: F enter(room7)", "unknown region 'room7'"),
        ("STL: ['and', 'finally', 'enter(room1)',", "never closed"),  # truncated output
    ],
)
def test_extract_stl_problems(answer, fragment):
    with pytest.raises(ResponseParseError, match=fragment):
        extract_stl(answer, ROOMS)


def test_extract_plan_single_agent():
    answer = "I will go to the kitchen first.\nPLAN: Kitchen, room1\nPLAN: Kitchen, room2, room1"
    assert extract_plan(answer, ROOMS) == {"agent_0": ["Kitchen", "room2", "room1"]}
    assert extract_plan("PLAN: enter(Kitchen), 'room1'", ROOMS) == {"agent_0": ["Kitchen", "room1"]}
    with pytest.raises(ResponseParseError, match="unknown region"):
        extract_plan("PLAN: Attic", ROOMS)
    with pytest.raises(ResponseParseError, match="no line starts with 'PLAN:'"):
        extract_plan("I would rather not.", ROOMS)
    with pytest.raises(ResponseParseError, match="empty"):
        extract_plan("PLAN:", ROOMS)


def test_extract_plan_multi_agent():
    names = ["robot_0", "robot_1"]
    answer = "PLAN robot_0: room1, Kitchen\nPLAN robot_1: room2"
    assert extract_plan(answer, ROOMS, names) == {
        "robot_0": ["room1", "Kitchen"],
        "robot_1": ["room2"],
    }
    with pytest.raises(ResponseParseError, match="no plan for robot_1"):
        extract_plan("PLAN robot_0: room1", ROOMS, names)


def test_extract_waypoints_single_agent():
    answer = "Here you go:\n0, 0, 0\n(1.5, -2e-1, 1.0)\n[2 3 4]\n-1.25, -0.5, 5\n- 7, 8, 9\nDone."
    plan = extract_waypoints(answer)
    np.testing.assert_allclose(
        plan["agent_0"], [[0, 0, 0], [1.5, -0.2, 1.0], [2, 3, 4], [-1.25, -0.5, 5], [7, 8, 9]]
    )
    inline = extract_waypoints("Waypoints: [(0, 0, 0), (1, 1, 1)]")
    assert inline["agent_0"].shape == (2, 3)
    with pytest.raises(ResponseParseError, match="three numbers"):
        extract_waypoints("go north, then east")


def test_extract_waypoints_multi_agent():
    names = ["robot_0", "robot_1"]
    answer = "robot_0:\n0, 0, 0\n1, 1, 1\n\nrobot_1: (2, 2, 0)\n3, 3, 2\n"
    plans = extract_waypoints(answer, names)
    np.testing.assert_allclose(plans["robot_0"], [[0, 0, 0], [1, 1, 1]])
    np.testing.assert_allclose(plans["robot_1"], [[2, 2, 0], [3, 3, 2]])
    with pytest.raises(ResponseParseError, match="no waypoints found for robot_1"):
        extract_waypoints("robot_0:\n0, 0, 0", names)
