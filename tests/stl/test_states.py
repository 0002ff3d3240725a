"""The paper's state sequence of a trajectory."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planners.stl.states import state_sequence

REGIONS = {
    "Kitchen": [0.0, 2.0, 0.0, 2.0],
    "Table": [0.5, 1.0, 0.5, 1.0],  # inside the kitchen
    "Bedroom": [3.0, 5.0, 0.0, 2.0],
}
COLORS = {"Kitchen": "red", "Bedroom": "green"}

PATH = np.array(
    [
        [-1.0, 1.0, 0.0],  # road
        [0.2, 1.0, 0.3],  # kitchen
        [0.7, 0.7, 0.6],  # table (smaller than the kitchen around it)
        [1.5, 1.0, 0.9],  # kitchen again
        [1.6, 1.0, 1.2],  # still kitchen: not recorded
        [2.5, 1.0, 1.5],  # road
        [3.0, 1.0, 1.81234],  # bedroom's edge counts as inside; time rounded
        [4.0, 1.0, 2.5],
    ]
)


def test_sequence_records_changes_with_colors_and_smallest_region() -> None:
    assert state_sequence(PATH, REGIONS, COLORS) == [
        ["in(road)", 0.0],
        ["in(red Kitchen)", 0.3],
        ["in(Table)", 0.6],
        ["in(red Kitchen)", 0.9],
        ["in(road)", 1.5],
        ["in(green Bedroom)", 1.812],
    ]


def test_without_colors_and_with_another_outside_label() -> None:
    seq = state_sequence(PATH[:3], REGIONS, outside="hallway")
    assert seq == [["in(hallway)", 0.0], ["in(Kitchen)", 0.3], ["in(Table)", 0.6]]


def test_output_is_plain_json_like_the_paper() -> None:
    text = json.dumps(state_sequence(PATH[:2], REGIONS, COLORS))
    assert text == '[["in(road)", 0.0], ["in(red Kitchen)", 0.3]]'


def test_equal_areas_go_to_the_region_listed_first() -> None:
    twins = {"north": [0.0, 1.0, 0.0, 1.0], "south": [0.0, 1.0, 0.0, 1.0]}
    assert state_sequence([[0.5, 0.5, 0.0]], twins) == [["in(north)", 0.0]]
    flipped = {"south": twins["south"], "north": twins["north"]}
    assert state_sequence([[0.5, 0.5, 0.0]], flipped) == [["in(south)", 0.0]]


def test_several_agents_give_one_sequence_each() -> None:
    other = np.array([[4.0, 1.0, 0.0], [4.5, 1.0, 0.5], [8.0, 1.0, 1.0]])  # its own grid
    seqs = state_sequence([PATH[:2], other], REGIONS, COLORS)
    assert seqs == [
        [["in(road)", 0.0], ["in(red Kitchen)", 0.3]],
        [["in(green Bedroom)", 0.0], ["in(road)", 1.0]],
    ]
    assert state_sequence([PATH[:2]], REGIONS, COLORS) == [seqs[0]]  # a list stays a list


def test_no_regions_means_always_outside() -> None:
    assert state_sequence(PATH, {}) == [["in(road)", 0.0]]


def test_bad_inputs() -> None:
    with pytest.raises(ValueError, match="shape"):
        state_sequence(np.zeros((3, 2)), REGIONS)
    with pytest.raises(ValueError, match="strictly increasing"):
        state_sequence([[0.0, 0.0, 1.0], [0.0, 0.0, 0.5]], REGIONS)
    with pytest.raises(ValueError, match="'Bad'"):
        state_sequence(PATH, {"Bad": [1.0, 0.0, 0.0, 1.0]})
