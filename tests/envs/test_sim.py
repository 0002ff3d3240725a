"""The physics core: exact tracking in free space, no tunnelling, contacts recorded once."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from autotamp_envs.sim import World, execute_plans, reference_position


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(1.0, 9.0), st.floats(1.0, 9.0), st.floats(0.3, 2.0)),
        min_size=1,
        max_size=5,
    )
)
def test_feasible_plan_is_tracked_exactly(rows: list[tuple[float, float, float]]) -> None:
    vmax = 50.0  # every segment feasible
    plan = [(5.0, 5.0, 0.0)]
    for x, y, dt in rows:
        plan.append((x, y, plan[-1][2] + dt))
    plan = np.array(plan)
    world = World((0, 10, 0, 10), [], 0.1, [(5.0, 5.0)], vmax=vmax)
    (traj,) = execute_plans(world, [plan])
    np.testing.assert_allclose(traj[:, :2], reference_position(plan, traj[:, 2]), atol=1e-9)
    assert world.contacts == []


def test_robot_pushed_into_a_thin_wall_does_not_pass() -> None:
    world = World((0, 10, 0, 4), [("thin", (5.0, 5.05, 0.0, 4.0))], 0.05, [(4.0, 2.0)], vmax=5.0)
    for _ in range(300):  # 3 s at full speed against the wall
        world.step(np.array([[5.0, 0.3]]))
    x, _ = world.positions[0]
    assert 4.9 < x < 5.0
    assert [(c.agent, c.other) for c in world.contacts] == [(0, "thin")]  # one contact, begun once


def test_robot_robot_contact_is_recorded_for_both() -> None:
    world = World((0, 10, 0, 4), [], 0.2, [(2.0, 2.0), (4.0, 2.0)], vmax=3.0)
    plans = [np.array([[2, 2, 0], [4, 2, 1.0]]), np.array([[4, 2, 0], [2, 2, 1.0]])]
    execute_plans(world, plans)
    pairs = {(c.agent, c.other) for c in world.contacts}
    assert pairs == {(0, "agent_1"), (1, "agent_0")}
    first = world.contacts[0]
    assert 0.4 <= first.t <= 0.42  # 1.6 m of gap closing at 4 m/s: t = 0.4, within a step


def test_workspace_boundary_holds_robots_in() -> None:
    world = World((0, 1, 0, 1), [], 0.1, [(0.5, 0.5)], vmax=2.0)
    for _ in range(100):
        world.step(np.array([[-2.0, 0.0]]))
    assert world.positions[0][0] > 0.05
    assert world.contacts[0].other == "workspace boundary"
