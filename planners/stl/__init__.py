"""Signal Temporal Logic: the language the planner, the checkers and the LLM translators speak.

>>> from planners.stl import parse, to_preorder
>>> f = parse("F[0,10] enter(Kitchen) & G !enter(LivingRoom)")
>>> to_preorder(f)
['and', 'finally [0,10]', 'enter(Kitchen)', 'globally', 'negation', 'enter(LivingRoom)']

The public API is listed below; the input checks and window helpers the
evaluators share are in :mod:`planners.stl.signals`.
"""

from planners.stl.formula import (
    ALWAYS,
    INF,
    And,
    EachAgent,
    Enter,
    Equiv,
    F,
    Finally,
    Formula,
    G,
    Globally,
    Implies,
    Interval,
    Not,
    NotEnter,
    Or,
    Prop,
    U,
    Until,
    conjuncts,
    format_number,
    substitute,
)
from planners.stl.online import OnlineMonitor, PartsMonitor
from planners.stl.parser import (
    MAX_DEPTH,
    Problem,
    STLSyntaxError,
    as_formula,
    check_syntax,
    parse,
    parse_preorder,
)
from planners.stl.printer import to_infix, to_preorder
from planners.stl.rewrite import normal_form, rebuild, transform, without_agents
from planners.stl.robustness import (
    DEFAULT_SHARPNESS,
    robustness,
    robustness_of_parts,
    robustness_signal,
    smooth_error_bound,
    smooth_robustness,
    smooth_robustness_signal,
)
from planners.stl.signals import TIME_TOL, UnknownRegionError
from planners.stl.states import state_sequence

__all__ = [
    "ALWAYS",
    "DEFAULT_SHARPNESS",
    "INF",
    "MAX_DEPTH",
    "TIME_TOL",
    "And",
    "EachAgent",
    "Enter",
    "Equiv",
    "F",
    "Finally",
    "Formula",
    "G",
    "Globally",
    "Implies",
    "Interval",
    "Not",
    "NotEnter",
    "OnlineMonitor",
    "Or",
    "PartsMonitor",
    "Problem",
    "Prop",
    "STLSyntaxError",
    "U",
    "UnknownRegionError",
    "Until",
    "as_formula",
    "casadi_robustness",  # provided lazily by __getattr__
    "check_syntax",
    "conjuncts",
    "format_number",
    "normal_form",
    "parse",
    "parse_preorder",
    "rebuild",
    "robustness",
    "robustness_of_parts",
    "robustness_signal",
    "smooth_error_bound",
    "smooth_robustness",
    "smooth_robustness_signal",
    "state_sequence",
    "substitute",
    "to_infix",
    "to_preorder",
    "transform",
    "without_agents",
]


def __getattr__(name: str):
    # CasADi loads in ~0.3 s: only when the symbolic form is asked for.
    if name == "casadi_robustness":
        from planners.stl.symbolic import casadi_robustness

        return casadi_robustness
    raise AttributeError(name)
