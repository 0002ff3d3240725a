"""Signal Temporal Logic: the language the planner, the checkers and the LLM translators speak.

>>> from planners.stl import parse, to_preorder
>>> f = parse("F[0,10] enter(Kitchen) & G !enter(LivingRoom)")
>>> to_preorder(f)
['and', 'finally [0,10]', 'enter(Kitchen)', 'globally', 'negation', 'enter(LivingRoom)']
"""

from planners.stl.formula import *  # noqa: F403
from planners.stl.formula import __all__ as _formula_all
from planners.stl.parser import *  # noqa: F403
from planners.stl.parser import __all__ as _parser_all
from planners.stl.printer import to_infix, to_preorder
from planners.stl.robustness import (
    DEFAULT_SHARPNESS,
    UnknownRegionError,
    robustness,
    robustness_of_parts,
    robustness_signal,
    smooth_error_bound,
    smooth_robustness,
    smooth_robustness_signal,
)
from planners.stl.states import state_sequence

__all__ = [
    *_formula_all,
    *_parser_all,
    "DEFAULT_SHARPNESS",
    "UnknownRegionError",
    "casadi_robustness",  # noqa: F405 (provided lazily by __getattr__)
    "robustness",
    "robustness_of_parts",
    "robustness_signal",
    "smooth_error_bound",
    "smooth_robustness",
    "smooth_robustness_signal",
    "state_sequence",
    "to_infix",
    "to_preorder",
]


def __getattr__(name: str):
    # CasADi loads in ~0.3 s: only when the symbolic form is asked for.
    if name == "casadi_robustness":
        from planners.stl.symbolic import casadi_robustness

        return casadi_robustness
    raise AttributeError(name)
