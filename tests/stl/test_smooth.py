"""Smooth robustness: hand values, the stated error bound, convergence as it sharpens."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planners.stl.formula import (
    And,
    EachAgent,
    Enter,
    Equiv,
    F,
    Formula,
    G,
    Implies,
    Not,
    NotEnter,
    Prop,
    U,
)
from planners.stl.robustness import (
    DEFAULT_SHARPNESS,
    robustness,
    robustness_signal,
    smooth_error_bound,
    smooth_robustness,
    smooth_robustness_signal,
)
from tests.stl.strategies import BOXES
from tests.stl.strategies import formulas as shared_formulas

REGIONS = BOXES
STRIP = {"P": [0.0, 100.0, -100.0, 100.0]}  # enter(P) ~ x for 0 < x < 50


def lse(values: list[float], k: float) -> float:
    return math.log(sum(math.exp(k * v) for v in values)) / k


def test_predicate_smooths_its_four_half_planes() -> None:
    k = 2.0
    t = np.array([[0.25, 0.5, 0.0]])  # margins 0.25, 0.75, 0.5, 0.5 in A
    expected = -lse([-0.25, -0.75, -0.5, -0.5], k)
    assert smooth_robustness(Enter("A"), t, REGIONS, sharpness=k) == pytest.approx(expected)
    assert smooth_robustness(NotEnter("A"), t, REGIONS, sharpness=k) == pytest.approx(-expected)


def test_temporal_and_boolean_operators_use_log_sum_exp() -> None:
    k = 3.0
    t = np.column_stack([[1.0, 2.0, 1.5], np.zeros(3), [0.0, 1.0, 2.0]])
    p = Enter("P")
    sm = smooth_robustness_signal
    # the three far half-planes of P change these by < exp(-3 * 90)
    assert sm(F(p), t, STRIP, sharpness=k)[0] == pytest.approx(lse([1.0, 2.0, 1.5], k), abs=1e-9)
    assert sm(G(p, 1, 2), t, STRIP, sharpness=k)[0] == pytest.approx(
        -lse([-2.0, -1.5], k), abs=1e-9
    )
    assert sm(p | Not(p), t, STRIP, sharpness=k)[0] == pytest.approx(lse([1.0, -1.0], k), abs=1e-9)
    # until at 0: smax(psi0, smin(psi1, phi0), smin(psi2, phi0, phi1)) with phi = psi = p
    u = lse([1.0, -lse([-2.0, -1.0], k), -lse([-1.5, -1.0, -2.0], k)], k)
    assert sm(U(p, p), t, STRIP, sharpness=k)[0] == pytest.approx(u, abs=1e-9)


def test_and_chains_are_flattened_into_one_log_sum_exp() -> None:
    k = 1.5
    t = np.column_stack([[1.0], [0.0], [0.0]])
    chain = And(And(Enter("P"), Enter("P")), Enter("P"))
    assert smooth_robustness(chain, t, STRIP, sharpness=k) == pytest.approx(
        1.0 - math.log(3) / k, abs=1e-9
    )


def test_bound_is_attained_by_a_constant_signal() -> None:
    """n equal values: log-sum-exp overshoots the max by exactly log(n)/k."""
    n, k = 25, 4.0
    t = np.column_stack([np.ones(n), np.zeros(n), np.arange(n) * 0.5])
    exact = robustness(F(Enter("P")), t, STRIP)
    smooth = smooth_robustness(F(Enter("P")), t, STRIP, sharpness=k)
    bound = smooth_error_bound(F(Enter("P")), n, sharpness=k)
    assert bound == pytest.approx(math.log(n) / k)
    assert smooth - exact == pytest.approx(bound, rel=1e-6)


@pytest.mark.parametrize(
    ("formula", "n", "agents", "expected"),
    [
        (Enter("A"), 10, 1, math.log(4)),
        (Enter("A"), 10, 3, math.log(4)),  # (log 4 below, log 3 above)
        (NotEnter("A"), 10, 5, math.log(5)),  # negation swaps the sides
        (EachAgent(Enter("A")), 10, 3, math.log(4) + math.log(3)),
        (And(And(Enter("A"), Enter("B")), Enter("C")), 10, 1, math.log(4) + math.log(3)),
        (F(Enter("A")), 10, 1, math.log(10)),
        (G(F(Enter("A"))), 10, 1, math.log(4) + math.log(10)),
        (U(Enter("A"), Enter("B")), 10, 1, math.log(4) + math.log(10)),
        (Implies(Enter("A"), Enter("B")), 10, 1, math.log(4) + math.log(2)),
        (Equiv(Enter("A"), Enter("B")), 10, 1, math.log(4) + math.log(2)),
    ],
)
def test_error_bound_per_node(formula: Formula, n: int, agents: int, expected: float) -> None:
    k = 7.0
    assert smooth_error_bound(formula, n, agents, sharpness=k) == pytest.approx(expected / k)


def formulas(n_agents: int) -> st.SearchStrategy[Formula]:
    """Random formulas over REGIONS with interval bounds on the sample grid."""
    return shared_formulas(
        sorted(REGIONS), n_agents, props=False, dt=0.5, max_width=5, max_leaves=8
    )


@st.composite
def cases(draw: st.DrawFn) -> tuple[Formula, list[np.ndarray]]:
    n_agents = draw(st.integers(1, 3))
    n = draw(st.integers(1, 12))
    times = np.arange(n) * 0.5
    coord = st.floats(-1.5, 2.5, allow_nan=False)
    trajs = [
        np.column_stack(
            [np.array(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n))), times]
        )
        for _ in range(n_agents)
    ]
    return draw(formulas(n_agents)), trajs


def check_within_bound(f: Formula, trajs: list[np.ndarray], k: float) -> float:
    """Assert |smooth - exact| <= bound at every sample; return the largest error."""
    exact = robustness_signal(f, trajs, REGIONS)
    smooth = smooth_robustness_signal(f, trajs, REGIONS, sharpness=k)
    inf = np.isinf(exact)
    assert np.array_equal(exact[inf], smooth[inf])  # same infinities, from empty windows
    assert np.all(np.isfinite(smooth[~inf]))
    err = float(np.max(np.abs(smooth[~inf] - exact[~inf]), initial=0.0))
    bound = smooth_error_bound(f, len(trajs[0]), len(trajs), sharpness=k)
    assert err <= bound + 1e-9
    return err


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(cases(), st.floats(0.05, 200.0))
def test_smooth_is_within_the_stated_bound(case: tuple, k: float) -> None:
    check_within_bound(*case, k)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases())
def test_smooth_converges_to_exact_as_it_sharpens(case: tuple) -> None:
    f, trajs = case
    errors = [check_within_bound(f, trajs, k) for k in (1.0, 10.0, 100.0, 1e3, 1e4)]
    bound = smooth_error_bound(f, len(trajs[0]), len(trajs), sharpness=1e4)
    assert bound < 5e-3  # the bound itself is O(1/k)
    assert errors[-1] <= bound + 1e-9


def test_very_sharp_smoothing_does_not_overflow() -> None:
    t = np.column_stack([[100.0, -50.0, 3.0], [1.0, 1.0, 1.0], [0.0, 1.0, 2.0]])
    regions = {"far": [-200.0, 200.0, -200.0, 200.0]}
    f = G(Enter("far")) & F(NotEnter("far"), 0, 1)
    smooth = smooth_robustness(f, t, regions, sharpness=1e6)
    assert math.isfinite(smooth)
    assert smooth == pytest.approx(robustness(f, t, regions), abs=1e-5)


def test_default_sharpness_and_validation() -> None:
    t = np.column_stack([[0.5], [0.5], [0.0]])
    default = smooth_robustness(Enter("A"), t, REGIONS)
    assert default == smooth_robustness(Enter("A"), t, REGIONS, sharpness=DEFAULT_SHARPNESS)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="sharpness"):
            smooth_robustness(Enter("A"), t, REGIONS, sharpness=bad)
        with pytest.raises(ValueError, match="sharpness"):
            smooth_error_bound(Enter("A"), 5, sharpness=bad)
    with pytest.raises(ValueError, match="n_samples"):
        smooth_error_bound(Enter("A"), 0, sharpness=1.0)
    with pytest.raises(ValueError, match="prop_2"):
        smooth_error_bound(Prop("prop_2"), 5, sharpness=1.0)
