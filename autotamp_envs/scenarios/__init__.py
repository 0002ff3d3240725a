"""The built-in scenarios, one small module each, registered here in one place.

The order below is the order of every table (the paper's).
"""

from autotamp_envs.registry import register_scenario
from autotamp_envs.scenarios.chips import ChipsChallenge
from autotamp_envs.scenarios.houseworld import HouseWorld1, HouseWorld2
from autotamp_envs.scenarios.overcooked import Overcooked
from autotamp_envs.scenarios.rover import Rover
from autotamp_envs.scenarios.wall import Wall

BUILT_IN = (HouseWorld1, HouseWorld2, ChipsChallenge, Overcooked, Rover, Wall)
for _cls in BUILT_IN:
    register_scenario(_cls)

# The procedural levels after the paper's six (registration order is table order);
# registering them generates nothing.
import autotamp_envs.procgen  # noqa: E402, F401

__all__ = [
    "BUILT_IN",
    "ChipsChallenge",
    "HouseWorld1",
    "HouseWorld2",
    "Overcooked",
    "Rover",
    "Wall",
]
