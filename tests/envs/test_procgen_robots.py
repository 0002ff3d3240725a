"""Procedural families of several robots: the staggered schedule, the constructs of
several robots and their read-back, robots per level."""

from __future__ import annotations

import numpy as np
import pytest

from autotamp_envs.procgen import FAMILIES
from autotamp_envs.procgen.family import Redraw
from autotamp_envs.procgen.readback import (
    ReadbackError,
    constructs_of_formula,
    constructs_of_instruction,
)
from autotamp_envs.procgen.schedule import DT, SEPARATION, clear_of, earliest, join, positions
from autotamp_envs.procgen.task import (
    Assigned,
    Joint,
    Recharge,
    Ref,
    Respond,
    Seq,
    Some,
    TaskTree,
    Visit,
    formula,
    instruction,
)
from autotamp_envs.registry import get_scenario
from autotamp_envs.routes import timed_polyline
from autotamp_envs.scenario import Region

RADIUS = 0.15


def _closest(a: np.ndarray, b: np.ndarray) -> float:
    end = max(a[-1, 2], b[-1, 2])
    t = np.arange(0.0, end + DT / 4, DT / 4)
    return float(np.min(np.hypot(*(positions(a, t) - positions(b, t)).T)))


def test_a_head_on_robot_waits_until_the_corridor_is_free() -> None:
    east = timed_polyline([(0.0, 0.0), (8.0, 0.0), (8.0, 2.0)], 0.8)  # then parks in a bay
    west = timed_polyline([(10.0, 0.0), (0.0, 0.0)], 0.8)
    assert not clear_of(west, [east], RADIUS, float(east[-1, 2]))

    def build(t: float) -> np.ndarray:
        return west + np.array([0.0, 0.0, t])

    got = join(None, earliest(build, [east], 0.0, RADIUS))
    assert got[0, 2] == 0.0 and got[1, 2] > 0.0  # it waits at its start first
    assert _closest(got, east) >= 2 * RADIUS + SEPARATION - 0.02


def test_a_robot_that_can_never_pass_is_redrawn() -> None:
    parked = np.array([[5.0, 0.0, 0.0]])  # sits on the line for ever
    west = timed_polyline([(10.0, 0.0), (0.0, 0.0)], 0.8)
    with pytest.raises(Redraw):
        earliest(lambda t: west + np.array([0.0, 0.0, t]), [parked], 0.0, RADIUS)


@pytest.mark.parametrize("family", ["Depot", "Gaps"])
def test_witness_robots_keep_apart(family: str) -> None:
    """Beyond the checker's contact test: the witness keeps the scheduler's separation."""
    sc = get_scenario(f"{family}-L5")
    case = sc.case(0)
    assert len(case.witness) == sc.n_agents == 8
    gaps = [
        _closest(case.witness[i], case.witness[j])
        for i in range(len(case.witness))
        for j in range(i)
    ]
    assert min(gaps) >= 2 * sc.family.radius + SEPARATION - 0.05


def test_robots_grow_with_the_level() -> None:
    for family in ("Depot", "Gaps"):
        counts = [get_scenario(f"{family}-L{k}").n_agents for k in range(1, 6)]
        assert counts == [FAMILIES[family].levels[k].robots for k in range(1, 6)]
        assert counts[-1] == 8 and counts == sorted(counts)


REGIONS = [
    Region("pickup1", "red", "pickup", (0, 1, 0, 1)),
    Region("pickup2", "red", "pickup", (1, 2, 0, 1)),
    Region("drop1", "red", "drop-off", (2, 3, 0, 1)),
    Region("pad1", "green", "charging pad", (3, 4, 0, 1)),
    Region("pad2", "green", "charging pad", (4, 5, 0, 1)),
]
ONE = Ref("name", "pickup1", ("pickup1",))
REDS = Ref("color function", "red pickup", ("pickup1", "pickup2"))
DROP = Ref("color function", "red drop-off", ("drop1",))
PADS = Ref("function", "charging pad", ("pad1", "pad2"))
PARTS = (
    Some(ONE),
    Assigned(1, Seq((Visit(ONE), Visit(DROP, within=3.5)))),
    Respond(REDS, DROP, 7.5),
    Respond(REDS, DROP),
    Recharge(PADS, 20.0),
    Joint(((0, ONE), (1, DROP), (2, PADS))),
    Joint(((0, ONE), (1, DROP)), 2.0),
)


@pytest.mark.parametrize("k", [0, 1])
def test_constructs_of_several_robots_read_back(k: int) -> None:
    tree = TaskTree(PARTS, (k,) * len(PARTS))
    said = constructs_of_instruction(instruction(tree), REGIONS)
    assert said == constructs_of_formula(formula(tree), REGIONS)
    assert ("robot", 1, ("seq", (("visit", frozenset({"pickup1"}), None, None),
                                 ("visit", frozenset({"drop1"}), None, 3.5)))) in said  # fmt: skip
    assert ("recharge", frozenset({"pad1", "pad2"}), 20.0) in said


def test_the_robot_and_the_window_are_read_not_assumed() -> None:
    tree = TaskTree(PARTS, (0,) * len(PARTS))
    text = instruction(tree)
    said = constructs_of_instruction(text, REGIONS)
    other_robot = constructs_of_instruction(text.replace("agent_1 must", "agent_2 must"), REGIONS)
    assert other_robot != said
    swapped = text.replace("agent_0 is in pickup1", "agent_1 is in pickup1")
    assert constructs_of_instruction(swapped, REGIONS) != said
    longer = text.replace("within 20 s", "within 25 s")
    assert constructs_of_instruction(longer, REGIONS) != said
    # the per-robot response and "some robot" are different formulas, read apart
    each = constructs_of_formula(formula(TaskTree((Respond(REDS, DROP),), (0,))), REGIONS)
    some = constructs_of_formula("G ((enter(pickup1) | enter(pickup2)) -> F enter(drop1))",
                                 REGIONS)  # fmt: skip
    assert each != some
    with pytest.raises(ReadbackError, match="cannot read the robot"):
        constructs_of_instruction("At one moment robot one is in pickup1, all at the same time.",
                                  REGIONS)  # fmt: skip


@pytest.mark.parametrize(
    ("family", "overrides", "message"),
    [
        ("Depot", {"robots": 9}, "robots must be 2..8"),
        ("Depot", {"dropoffs": 0}, "dropoffs must be"),
        ("Depot", {"corridor": 0.3}, "too narrow"),
        ("Gaps", {"robots": 1}, "robots must be 2..8"),
        ("Gaps", {"walls": 9, "gaps": (1, 2)}, "walls x gaps"),
    ],
)
def test_raw_knobs_out_of_range_are_named(family: str, overrides: dict, message: str) -> None:
    from autotamp_envs.procgen import generate

    fam = FAMILIES[family]
    with pytest.raises(ValueError, match=message):
        generate(fam, fam.knobs(1, **overrides), [1, 2, 3])
