"""Checking a case's witness plan the way every plan is checked: through the env and its checker."""

from __future__ import annotations

from typing import Any

from autotamp_envs.checker import Outcome


def check_witness(scenario: Any, index: int) -> Outcome:
    """Execute dataset case ``index``'s witness in the level's env (pymunk, then the checker).

    ``scenario``: a :class:`~autotamp_envs.procgen.registration.ProcgenScenario`
    (or its registered name). The outcome's ``success`` is the suite's verdict.
    """
    from autotamp_envs.env import AutoTAMPParallelEnv
    from autotamp_envs.registry import get_scenario

    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    env = AutoTAMPParallelEnv(sc)
    env.reset(options={"case": index})
    case = sc.case(index)
    actions = {a: case.witness[i] for i, a in enumerate(env.possible_agents)}
    env.step(actions)
    outcome = env._outcome
    env.close()
    return outcome
