"""The strategy as BDDs: one relation of allowed moves per system goal.

The controller of a realizable GR(1) game (Bloem, Jobstmann, Piterman, Pnueli and Sa'ar,
"Synthesis of Reactive(1) Designs", JCSS 78(3), 2012, Sect. 5) remembers the index j of
the system goal J_j it pursues. For goal j the solver keeps the rings
Y^1 ⊆ Y^2 ⊆ … ⊆ Y^R = W and, per ring r and environment goal i, the layer X_{r,i}
(Y^r = ⋃_i X_{r,i}). The *rank* of a state s for goal j is the lexicographically least
(r, i) with s ∈ X_{r,i}; P_{r,i} is the set of states of rank (r, i).

The moves the strategy may take in state s ∈ W for next inputs x' are the relation

    M_j(s, x', y') = ρs ∧ adm ∧ W ∧ ( J_j(s) ∧ W'                               [goal reached]
                   ∨ ¬J_j(s) ∧ ( ⋁_{r>1} (Y^r ∖ Y^{r-1})(s) ∧ Y^{r-1}'            [a lower ring]
                               ∨ ⋁_{r,i} P_{r,i}(s) ∧ ¬J_i^e(s) ∧ X_{r,i}' ))   [stay]

(adm = ∃y'. ρe, the admissible inputs). For a goal over next values (a *step* goal) the
first line is the goal step J_j(s, s') ∧ W' and the other two lines hold for every s.
Every move of M_j keeps the state winning, and along moves of M_j the rank never
increases and stays the same only while the environment goal J_i^e is false; so any
choice among M_j's moves reaches J_j unless the environment gives up one of its goals.
That is why the controller is this *permissive* relation: the independent verifier
checks all of its moves, and the executor chooses one of them by documented preferences
(:mod:`playcall.controller.choice`), which never leave the relation.

The goal counter moves by rule 1 of :mod:`playcall.synthesis.strategy`: after a step the
counter passes every goal (over current values) the new state satisfies, at most once
around; a step goal is passed by a step that satisfies it.

Construction cost. The terms are built by :class:`_TermBuilder`, with ρs first or with
the state sets first, whichever keeps the products small. CUDD's dynamic reordering is
paused while the relations are built: the order found by the fixpoint suits them, and
sifting these intermediate relations cost more than building them (measured: AMBA 3,
5.97 s with reordering against 0.49 s without). It stays paused afterwards, for the
controller's steps.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from playcall.errors import UnrealizableError
from playcall.symbolic.backend import Node, union
from playcall.symbolic.context import SymbolicContext

if TYPE_CHECKING:
    from playcall.synthesis.gr1 import Solution

__all__ = ["StrategyRelation", "build_strategy_relation"]

Progress = Callable[[str], None]


@dataclass(frozen=True, slots=True, eq=False)
class StrategyRelation:
    """The strategy of a realizable solution as BDDs (see the module docstring).

    * ``moves[j]``: M_j over current bits, next inputs and next outputs;
    * ``goals[j]``: J_j (over current bits, or current and next bits when
      ``goal_has_next[j]``);
    * ``rings[j]``: the rings Y^1 … Y^R of goal j (over current bits), cumulative;
    * ``winning``: W; ``initial``: the initial states (θe ∧ θs ∧ W; θe ∧ θs under
      ``"robotics"`` semantics, where all of them are winning);
    * ``env_safety``: ρe.
    """

    context: SymbolicContext
    semantics: str
    moves: tuple[Node, ...]
    goals: tuple[Node, ...]
    goal_has_next: tuple[bool, ...]
    rings: tuple[tuple[Node, ...], ...]
    winning: Node
    initial: Node
    env_safety: Node
    seconds: float


PRODUCT_LIMIT = 2
"""A term's state part may grow to this many times ρs ∧ adm ∧ W (in nodes) before it is
conjoined with ρs (see :class:`_TermBuilder`)."""


class _TermBuilder:
    """The terms of one goal's moves, pursue ∧ now(s) ∧ next(s)'.

    Two ways to build them, both giving the same relation. *Relation first*: each term is
    conjoined with ``pursue`` (ρs ∧ adm ∧ ¬J_j) as it is made; this keeps every product
    small when the state sets are complex (AMBA: now ∧ next' alone is tens of thousands
    of nodes). *States first*: the products now ∧ next' are united first and conjoined
    with ``pursue`` once per ``limit`` nodes; on playbooks, whose state sets are a
    region and a few sensors, this is several times faster (grid 10×10 with 32 plays:
    0.19 s against 0.03 s). The builder starts states first and switches to relation first,
    for the rest of the strategy, on the first product larger than ``limit``."""

    def __init__(self, ctx: SymbolicContext, *, limit: int) -> None:
        self.ctx = ctx
        self.limit = limit
        self.states_first = True
        self.pursue = ctx.false
        self.pending = ctx.false
        self.terms: list[Node] = []

    def start(self, pursue: Node) -> None:
        self.pursue = pursue
        self.pending = self.ctx.false
        self.terms = []

    def add(self, now: Node, target: Node) -> None:
        """Add the moves from the states ``now`` into ``target``."""
        ctx = self.ctx
        if not self.states_first:
            self.terms.append(self.pursue & now & ctx.prime(target))
            return
        product = now & ctx.prime(target)
        if len(product) > self.limit:
            self.states_first = False
            self.terms.append(self.pursue & product)
            return
        self.pending = self.pending | product
        if len(self.pending) > self.limit:
            self.terms.append(self.pursue & self.pending)
            self.pending = ctx.false

    def finish(self) -> list[Node]:
        if self.pending != self.ctx.false:
            self.terms.append(self.pursue & self.pending)
            self.pending = self.ctx.false
        return self.terms


def build_strategy_relation(
    solution: Solution, *, progress: Progress | None = None
) -> StrategyRelation:
    """The strategy relation of a realizable solution computed with rings."""
    if not solution.realizable:
        raise UnrealizableError(f"specification {solution.spec.name!r} is unrealizable")
    if solution.rings is None:
        raise ValueError("the solution was computed with realizability_only; no rings")
    start = time.perf_counter()
    game = solution.game
    ctx = game.context
    previous = ctx.set_dynamic_reordering(False)
    try:
        rho_e = solution.transition.env_transition
        rho_s = ctx.conj(c.node for c in solution.transition.clusters)
        ybits = set(ctx.sys_next_bits)
        admissible = ctx.exist(ctx.sys_next_bits, rho_e) if ctx.support(rho_e) & ybits else rho_e
        winning = solution.winning
        winning_next = ctx.prime(winning)
        step = rho_s & admissible
        base = step & winning
        not_assumptions = tuple(~g for g in game.env_goals)
        goals = game.sys_goals
        has_next = tuple(c.has_next for c in game.sys_liveness)
        builder = _TermBuilder(ctx, limit=PRODUCT_LIMIT * len(base))
        moves: list[Node] = []
        for j, goal_rings in enumerate(solution.rings):
            if progress is not None:
                progress(f"strategy: goal {j + 1} of {len(goals)}")
            goal = goals[j]
            # the moves toward the goal: their current states are ranked, so inside W
            pursue = base if has_next[j] else base & ~goal
            builder.start(pursue)
            builder.terms.append(base & goal & winning_next)
            below = ctx.false
            for r, ring in enumerate(goal_rings.rings):
                exact = ring & ~below
                if r > 0:
                    builder.add(exact, below)  # a lower ring
                taken = ctx.false
                for i, layer in enumerate(goal_rings.layers[r]):
                    rank = exact & layer & ~taken
                    taken = taken | layer
                    if rank == ctx.false or not_assumptions[i] == ctx.false:
                        continue
                    builder.add(rank & not_assumptions[i], layer)  # stay
                below = ring
            moves.append(union(ctx.false, builder.finish()))
        theta = game.env_init_node & game.sys_init_node
        initial = theta if solution.semantics == "robotics" else theta & winning
    except BaseException:
        ctx.set_dynamic_reordering(previous)
        raise
    # Left off: the controller steps with many small operations, and a reordering of
    # the whole manager in the middle of a step costs more than the step (the order the
    # fixpoint found stays).
    return StrategyRelation(
        context=ctx,
        semantics=solution.semantics,
        moves=tuple(moves),
        goals=tuple(goals),
        goal_has_next=has_next,
        rings=tuple(g.rings for g in solution.rings),
        winning=winning,
        initial=initial,
        env_safety=rho_e,
        seconds=time.perf_counter() - start,
    )
