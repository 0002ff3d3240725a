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

__all__ = [*_formula_all, *_parser_all, "to_infix", "to_preorder"]
