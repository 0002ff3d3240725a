"""The CasADi smooth robustness equals the numpy one and stays lazy and inf-free."""

from __future__ import annotations

import math

import casadi as ca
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
    Not,
    NotEnter,
    Or,
    Prop,
    U,
)
from planners.stl.robustness import smooth_robustness, smooth_robustness_signal
from planners.stl.symbolic import casadi_robustness
from tests.stl.strategies import BOXES
from tests.stl.strategies import formulas as shared_formulas

REGIONS = BOXES


def formulas(n_agents: int) -> st.SearchStrategy[Formula]:
    """Random formulas over REGIONS with interval bounds on the sample grid."""
    return shared_formulas(
        sorted(REGIONS), n_agents, props=False, dt=0.5, max_width=5, max_leaves=7
    )


def symbolic_value(
    f: Formula, xy: list[np.ndarray], times: np.ndarray, kind: type, k: float, t_index: int
) -> float:
    """Build with symbols, then substitute the numbers through a casadi.Function."""
    syms = [kind.sym(f"p{i}", len(times), 2) for i in range(len(xy))]
    expr = casadi_robustness(f, syms, times, REGIONS, sharpness=k, t_index=t_index)
    assert isinstance(expr, kind) and expr.shape == (1, 1)
    return float(ca.Function("rho", syms, [expr])(*xy))


def trajectories(xy: list[np.ndarray], times: np.ndarray) -> list[np.ndarray]:
    return [np.column_stack([p, times]) for p in xy]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_symbolic_equals_numpy_smooth(data: st.DataObject) -> None:
    n_agents = data.draw(st.integers(1, 2))
    n = data.draw(st.integers(1, 9))
    times = np.cumsum(
        data.draw(st.lists(st.sampled_from([0.25, 0.5, 1.0]), min_size=n, max_size=n))
    )
    coord = st.floats(-1.5, 2.5, allow_nan=False)
    xy = [
        np.array(data.draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)))
        for _ in range(n_agents)
    ]
    f = data.draw(formulas(n_agents))
    k = data.draw(st.sampled_from([0.5, 4.0, 50.0]))
    t_index = data.draw(st.integers(0, n - 1))
    kind = data.draw(st.sampled_from([ca.SX, ca.MX]))
    ref = smooth_robustness_signal(f, trajectories(xy, times), REGIONS, sharpness=k)[t_index]
    got = symbolic_value(f, xy, times, kind, k, t_index)
    if math.isinf(ref):
        assert got == ref
    else:
        assert abs(got - ref) <= 1e-9 * max(1.0, abs(ref))


def test_numeric_positions_give_the_same_number() -> None:
    times = np.arange(6) * 0.5
    xy = np.column_stack([np.linspace(-0.5, 1.5, 6), np.full(6, 0.5)])
    f = F(Enter("A"), 0, 1) & G(NotEnter("C"))
    ref = smooth_robustness(f, np.column_stack([xy, times]), REGIONS, sharpness=8.0)
    got = casadi_robustness(f, [ca.DM(xy)], times, REGIONS, sharpness=8.0)
    assert isinstance(got, ca.DM)
    assert float(got) == pytest.approx(ref, abs=1e-12)
    assert float(casadi_robustness(f, [xy], times, REGIONS, sharpness=8.0)) == pytest.approx(ref)


def dependent_samples(expr: ca.SX, p: ca.SX) -> set[int]:
    """Rows of p (samples) the expression structurally depends on."""
    jac = ca.jacobian(expr, ca.vec(p)).sparsity()
    n = p.shape[0]
    return {c % n for c in jac.get_col()}


def test_only_the_needed_samples_are_built() -> None:
    times = np.arange(100) * 0.5
    p = ca.SX.sym("p", 100, 2)
    expr = casadi_robustness(F(Enter("A"), 1, 2), [p], times, REGIONS, sharpness=5.0)
    assert dependent_samples(expr, p) == {2, 3, 4}
    later = casadi_robustness(
        U(Enter("A"), Enter("B"), 1, 1.5), [p], times, REGIONS, sharpness=5.0, t_index=10
    )
    assert dependent_samples(later, p) == {10, 11, 12, 13}  # phi on 10..12, psi on 12..13


def test_shared_subformulas_keep_the_expression_linear() -> None:
    """G F enter(A) needs F at every sample; the suffix is shared, so size grows ~N."""

    def size(n: int) -> int:
        p = ca.SX.sym("p", n, 2)
        expr = casadi_robustness(G(F(Enter("A"))), [p], np.arange(n) * 1.0, REGIONS, sharpness=5.0)
        return ca.Function("f", [p], [expr]).n_nodes()

    assert size(200) < 2.3 * size(100)


def test_infinities_never_enter_the_expression() -> None:
    times = np.arange(4) * 1.0  # 3 s horizon
    xy = np.column_stack([np.linspace(0, 1.5, 4), np.full(4, 0.5)])
    p = ca.SX.sym("p", 4, 2)
    late_f, late_g = F(Enter("A"), 10, 20), G(Enter("A"), 10, 20)

    assert float(casadi_robustness(late_f, [p], times, REGIONS, sharpness=3.0)) == -math.inf
    assert float(casadi_robustness(late_g, [p], times, REGIONS, sharpness=3.0)) == math.inf
    absorbed = casadi_robustness(late_f & Enter("B"), [p], times, REGIONS, sharpness=3.0)
    assert float(absorbed) == -math.inf

    neutral = casadi_robustness(late_g & Enter("B"), [p], times, REGIONS, sharpness=3.0)
    plain = casadi_robustness(Enter("B"), [p], times, REGIONS, sharpness=3.0)
    fn = ca.Function("f", [p], [neutral, plain, ca.gradient(neutral, ca.vec(p))])
    value, expected, grad = fn(xy)
    assert float(value) == pytest.approx(float(expected), abs=1e-12)
    assert np.all(np.isfinite(np.array(grad)))
    assert "inf" not in str(neutral)


def test_gradient_is_finite_and_matches_finite_differences() -> None:
    times = np.arange(8) * 0.5
    rng = np.random.default_rng(3)
    xy = rng.uniform(-0.5, 2.0, (8, 2))
    f = EachAgent(F(Enter("A"), 0, 2) >> G(NotEnter("C"), 0, 1)) & U(NotEnter("B"), Enter("A"))
    p = ca.SX.sym("p", 8, 2)
    expr = casadi_robustness(f, [p], times, REGIONS, sharpness=6.0)
    fn = ca.Function("f", [p], [expr, ca.gradient(expr, p)])
    value, grad = fn(xy)
    grad = np.array(grad)
    assert np.all(np.isfinite(grad))
    eps = 1e-6
    for row, col in [(0, 0), (3, 1), (7, 0)]:
        bumped = xy.copy()
        bumped[row, col] += eps
        numeric = (float(fn(bumped)[0]) - float(value)) / eps
        assert numeric == pytest.approx(grad[row, col], abs=1e-4)


def test_deep_formulas_build() -> None:
    f: Formula = Enter("A")
    for i in range(200):
        f = Not(f) if i % 2 else F(f, 0, 0.5)
    times = np.arange(5) * 0.5
    p = ca.SX.sym("p", 5, 2)
    xy = np.column_stack([np.linspace(0, 1, 5), np.full(5, 0.5)])
    expr = casadi_robustness(f, [p], times, REGIONS, sharpness=20.0)
    ref = smooth_robustness(f, np.column_stack([xy, times]), REGIONS, sharpness=20.0)
    assert float(ca.Function("f", [p], [expr])(xy)) == pytest.approx(ref, abs=1e-9)


def test_bad_inputs_are_named() -> None:
    times = np.arange(3) * 1.0
    p = ca.SX.sym("p", 3, 2)
    kw = {"sharpness": 2.0}
    with pytest.raises(ValueError, match=r"shape \(2, 2\).*\(3, 2\)"):
        casadi_robustness(Enter("A"), [ca.SX.sym("q", 2, 2)], times, REGIONS, **kw)
    with pytest.raises(TypeError, match="mix"):
        casadi_robustness(Enter("A"), [p, ca.MX.sym("q", 3, 2)], times, REGIONS, **kw)
    with pytest.raises(ValueError, match="t_index=3"):
        casadi_robustness(Enter("A"), [p], times, REGIONS, t_index=3, **kw)
    with pytest.raises(ValueError, match="strictly increasing"):
        casadi_robustness(Enter("A"), [p], [0.0, 1.0, 1.0], REGIONS, **kw)
    with pytest.raises(KeyError, match=r"'Kitchen'.*known: A, B, C"):
        casadi_robustness(Enter("Kitchen"), [p], times, REGIONS, **kw)
    with pytest.raises(ValueError, match="prop_1"):
        casadi_robustness(Prop("prop_1"), [p], times, REGIONS, **kw)
    with pytest.raises(ValueError, match="agent 1"):
        casadi_robustness(Enter("A", 1), [p], times, REGIONS, **kw)
    with pytest.raises(ValueError, match="sharpness"):
        casadi_robustness(Enter("A"), [p], times, REGIONS, sharpness=0.0)
    with pytest.raises(TypeError, match="positions"):
        casadi_robustness(Enter("A"), ["not a matrix"], times, REGIONS, **kw)


def test_mx_and_sx_agree_on_a_multi_agent_spec() -> None:
    times = np.arange(6) * 1.0
    rng = np.random.default_rng(0)
    xy = [rng.uniform(-1, 2, (6, 2)) for _ in range(3)]
    f = And(EachAgent(F(Enter("A"))), Or(G(NotEnter("C")), Equiv(Enter("B", 2), Enter("A"))))
    ref = smooth_robustness(f, trajectories(xy, times), REGIONS, sharpness=7.0)
    for kind in (ca.SX, ca.MX):
        assert symbolic_value(f, xy, times, kind, 7.0, 0) == pytest.approx(ref, abs=1e-9)


def test_times_may_be_a_casadi_column() -> None:
    p = ca.SX.sym("p", 3, 2)
    grid = ca.DM([0.0, 1.0, 2.0])
    a = casadi_robustness(F(Enter("A"), 1, 2), [p], grid, REGIONS, sharpness=2.0)
    b = casadi_robustness(F(Enter("A"), 1, 2), [p], [0.0, 1.0, 2.0], REGIONS, sharpness=2.0)
    xy = np.array([[0.5, 0.5], [0.2, 0.9], [1.5, 0.5]])
    fn = ca.Function("f", [p], [a, b])
    assert float(fn(xy)[0]) == float(fn(xy)[1])


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_sharpness_may_be_a_symbol(kind: type) -> None:
    """Continuation on the smoothing without rebuilding the expression."""
    times = np.arange(7) * 0.5
    xy = np.random.default_rng(5).uniform(-0.5, 2.0, (7, 2))
    f = G(F(Enter("A"), 0, 1) | Enter("B")) & U(NotEnter("C"), Enter("A"))
    p, k = kind.sym("p", 7, 2), kind.sym("k")
    fn = ca.Function("f", [p, k], [casadi_robustness(f, [p], times, REGIONS, sharpness=k)])
    for sharp in (0.5, 5.0, 60.0):
        ref = smooth_robustness(f, np.column_stack([xy, times]), REGIONS, sharpness=sharp)
        assert float(fn(xy, sharp)) == pytest.approx(ref, abs=1e-9)
    with pytest.raises(TypeError, match="scalar"):
        casadi_robustness(f, [p], times, REGIONS, sharpness=kind.sym("k", 2))


@pytest.mark.parametrize(
    "text",
    [
        "G[0,2] (enter(A) -> F[0,1.5] enter(B))",
        "F[0.3,2.7] enter(A) & G[1,3] !enter(B)",
        "G[0,5] (F[0,0.5] enter(A) | G[0,0.7] enter(B))",
        "G[0,2] (!enter(B) U[0,1] enter(A))",
    ],
)
@pytest.mark.parametrize("uneven", [False, True])
def test_long_windows_equal_the_numpy_value(text: str, uneven: bool) -> None:
    boxes = {"A": [0.0, 1.0, 0.0, 1.0], "B": [1.5, 3.0, 0.0, 1.0]}
    rng = np.random.default_rng(7)
    n = 60
    steps = rng.uniform(0.02, 0.2, n - 1) if uneven else np.full(n - 1, 0.1)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    tr = np.column_stack([rng.uniform(-1, 3, n), rng.uniform(-1, 2, n), t])
    p = ca.SX.sym("p", n, 2)
    rho = casadi_robustness(text, [p], t, boxes, sharpness=10.0)
    value = float(ca.Function("rho", [p], [rho])(tr[:, :2]))
    assert value == pytest.approx(smooth_robustness(text, tr, boxes, sharpness=10.0), abs=1e-10)


def test_bounded_windows_grow_linearly_in_nodes() -> None:
    """A window of half the horizon costs O(N) nodes in all, not O(N x window)."""
    boxes = {"A": [0.0, 1.0, 0.0, 1.0]}

    def nodes(n: int) -> int:
        p = ca.SX.sym("p", n, 2)
        text = f"G F[0,{0.05 * n}] enter(A)"
        rho = casadi_robustness(text, [p], np.arange(n) * 0.1, boxes, sharpness=10.0)
        return ca.Function("rho", [p], [rho]).n_nodes()

    assert nodes(400) < 2.6 * nodes(200)
