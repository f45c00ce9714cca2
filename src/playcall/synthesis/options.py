"""Options of the GR(1) engine and the realizability semantics."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, TypeAlias

from playcall.symbolic.context import ContextOptions

__all__ = ["FixpointForm", "Semantics", "SolverOptions"]

Semantics: TypeAlias = Literal["slugs", "robotics"]
"""How initial conditions decide realizability (W is the winning region).

* ``"slugs"`` (slugs' default): for every initial input valuation the environment may
  choose, the system has an initial output valuation making the state initial and winning:
  ``∀x. (∃y. θe(x, y)) → ∃y. θe(x, y) ∧ θs(x, y) ∧ W(x, y)``. When θe mentions only
  environment variables (the usual case, required by slugs, which rejects the other case),
  this is slugs' ``∀x. θe → ∃y. θs ∧ W`` and omega's ``qinit = '\\A \\E'``.
* ``"robotics"`` (slugs' ``--sysInitRoboticsSemantics`` / analyzeInitialPositions): the
  whole initial state is given, e.g. every admissible starting position of every vehicle;
  every state satisfying ``θe ∧ θs`` must be winning: ``∀x, y. θe ∧ θs → W``.
"""

FixpointForm: TypeAlias = Literal["auto", "separate", "combined"]
"""Which (equivalent) form of the GR(1) fixpoint to iterate.

* ``"separate"``: Piterman–Pnueli–Sa'ar's form with one controllable predecessor per term,
  ``(J_j ∧ cpre Z) ∨ cpre Y ∨ (¬J_i^e ∧ cpre X)``; ``J_j ∧ cpre Z`` and ``cpre Y`` are
  computed once per Y iteration, so each X iteration costs one ``cpre``. Needs liveness
  formulas over current values only.
* ``"combined"``: slugs' form with one ``cpre`` of the whole step target,
  ``cpre((J_j ∧ Z') ∨ Y' ∨ (¬J_i^e ∧ X'))``; liveness formulas may mention next values.
* ``"auto"`` (default): ``separate`` unless some liveness formula mentions next values.
"""


@dataclass(frozen=True, slots=True)
class SolverOptions:
    """Options of :func:`playcall.synthesis.solve`.

    * ``realizability_only``: decide realizability only; stops as soon as an initial state
      is lost (the winning region is then an over-approximation) and keeps no rings.
    * ``cluster_nodes``: size bound (BDD nodes) of a cluster of system safety conjuncts;
      ``0`` keeps every conjunct separate.
    * ``recycle``: start each inner greatest fixpoint X from its value in the previous
      outer iteration (valid because the outer fixpoint decreases; Firman, Maoz and Ringert,
      "Performance heuristics for GR(1) synthesis and related algorithms", Acta
      Informatica 2020).
    * ``form``: see :data:`FixpointForm`.
    * ``context``: variable order, grouping and the reordering policy.
    """

    realizability_only: bool = False
    cluster_nodes: int = 2000
    recycle: bool = True
    form: FixpointForm = "auto"
    context: ContextOptions = field(default_factory=ContextOptions)
