"""The STL language in one page: parse, print, check, and measure robustness.

Run: python examples/stl_basics.py
"""

import numpy as np

from planners.stl import (
    EachAgent,
    Enter,
    F,
    check_syntax,
    parse,
    parse_preorder,
    robustness,
    smooth_error_bound,
    smooth_robustness,
    state_sequence,
    to_infix,
    to_preorder,
)

# Two text forms of one formula: infix, and the paper's pre-order list.
spec = parse("F[0,2] enter(Kitchen) & G !enter(LivingRoom)")
print("infix:    ", to_infix(spec))
print("pre-order:", to_preorder(spec))
assert parse_preorder(to_preorder(spec)) == spec

# The checker lists every problem, in words an LLM can act on.
for problem in check_syntax("['and', 'finally', 'enter(room13)']", regions=["Kitchen", "room1"]):
    print("problem:  ", problem.message)

# Robustness of a sampled trajectory: rows of (x, y, t); positive means satisfied.
regions = {"Kitchen": [0.0, 2.0, 0.0, 2.0], "LivingRoom": [3.0, 5.0, 0.0, 2.0]}
path = np.array([[-1.0, 1.0, 0.0], [0.5, 1.0, 1.0], [1.0, 1.5, 2.0], [2.5, 1.0, 3.0]])
print("robustness:", robustness(spec, path, regions))
k = 20.0
print(
    f"smooth (k={k:g}):",
    round(smooth_robustness(spec, path, regions, sharpness=k), 4),
    "within",
    round(smooth_error_bound(spec, len(path), sharpness=k), 4),
)

# Several robots on one time grid: bare predicates mean "some robot".
robots = [path, path + np.array([4.0, 0.0, 0.0])]
print("some robot reaches LivingRoom: ", robustness(F(Enter("LivingRoom")), robots, regions))
print(
    "every robot reaches LivingRoom:",
    robustness(EachAgent(F(Enter("LivingRoom"))), robots, regions),
)

# The state sequence the semantic check shows the LLM.
print(state_sequence(path, regions, colors={"Kitchen": "red", "LivingRoom": "blue"}))
