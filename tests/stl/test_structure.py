"""Formula structure the evaluators share: chains, conjuncts, shared subtrees, numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.stl import (
    And,
    EachAgent,
    Enter,
    F,
    G,
    conjuncts,
    format_number,
    robustness,
    smooth_error_bound,
    smooth_robustness,
)
from planners.stl.formula import chain_operands

BOX = {"A": [0.0, 1.0, 0.0, 1.0], "B": [2.0, 3.0, 0.0, 1.0]}


def test_chain_operands_count_repeats_and_keep_order() -> None:
    a, b, c = Enter("A"), Enter("B"), F(Enter("A"))
    assert chain_operands(And(And(a, b), c)) == [(a, 1), (b, 1), (c, 1)]
    shared = a & b
    assert chain_operands(shared & (shared & c)) == [(a, 2), (b, 2), (c, 1)]


def test_conjuncts() -> None:
    a, b, c = Enter("A"), Enter("B"), G(Enter("A"))
    assert conjuncts(a) == [a]
    assert conjuncts((a & b) & c) == [a, b, c]
    split = conjuncts(a & EachAgent(b & c), split_each_agent=True)
    assert split == [a, EachAgent(b), EachAgent(c)]
    assert conjuncts(a & EachAgent(b & c)) == [a, EachAgent(b & c)]


def test_a_formula_sharing_its_subtrees_costs_its_distinct_nodes() -> None:
    part = F(Enter("A")) & G(F(Enter("B"), 0, 1), 0, 2)
    f = part
    for _ in range(30):  # 2**31 conjuncts when expanded, 30 more distinct nodes
        f = f & f
    assert sum(1 for _ in f.walk()) == 30 + sum(1 for _ in part.walk())
    assert f.depth() == part.depth() + 30
    t = np.arange(40) * 0.25
    traj = np.column_stack([np.linspace(-1, 3, 40), np.full(40, 0.5), t])
    assert robustness(f, traj, BOX) == robustness(part, traj, BOX)
    # the smooth min counts every copy: each of the two parts occurs 2**30 times
    k = 10.0
    bare = smooth_robustness(part, traj, BOX, sharpness=k)
    assert smooth_robustness(f, traj, BOX, sharpness=k) == pytest.approx(
        bare - math.log(2**30) / k, abs=1e-9
    )
    assert smooth_error_bound(f, 40, sharpness=k) == pytest.approx(
        smooth_error_bound(part, 40, sharpness=k) + math.log(2**30) / k
    )


@pytest.mark.parametrize(
    ("x", "digits", "text"),
    [(2.0, None, "2"), (0.1 + 0.2, None, "0.30000000000000004"), (math.inf, None, "inf")],
)
def test_format_number_exact(x: float, digits: int | None, text: str) -> None:
    assert format_number(x, digits) == text


@pytest.mark.parametrize(("x", "text"), [(1.23456, "1.235"), (-0.0001, "0"), (2.5, "2.5")])
def test_format_number_for_people(x: float, text: str) -> None:
    assert format_number(x, 3) == text
