"""playcall.symbolic: BDD encoding of GR(1) specifications over CUDD (``dd.cudd``).

* :class:`SymbolicContext` — a CUDD manager with the (current, next) bits of the spec's
  variables, renaming, cubes, quantification and valuation conversions.
* :class:`FormulaEncoder` — formula ASTs to BDDs (integer comparisons and arithmetic).
* :func:`build_game` / :class:`SymbolicGame` — a whole spec compiled to BDDs with the
  invariant and domain rules.
"""

from playcall.symbolic.backend import (
    INSTALL_HINT,
    Aggregation,
    Node,
    aggregation_of,
    load_cudd,
    manager_statistics,
    new_manager,
    set_aggregation,
)
from playcall.symbolic.context import (
    ContextOptions,
    Reordering,
    SymbolicContext,
    VarEncoding,
    VariableOrder,
    unsigned_less_than,
)
from playcall.symbolic.encode import FormulaEncoder, FormulaError
from playcall.symbolic.game import Conjunct, ConjunctKind, SymbolicGame, build_game

__all__ = [
    "INSTALL_HINT",
    "Aggregation",
    "Conjunct",
    "ConjunctKind",
    "ContextOptions",
    "FormulaEncoder",
    "FormulaError",
    "Node",
    "Reordering",
    "SymbolicContext",
    "SymbolicGame",
    "VarEncoding",
    "VariableOrder",
    "aggregation_of",
    "build_game",
    "load_cudd",
    "manager_statistics",
    "new_manager",
    "set_aggregation",
    "unsigned_less_than",
]
