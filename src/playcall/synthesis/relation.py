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

Construction cost. The union is taken over the rank cells (:func:`_cells`): the term of
P_{r,i} is P_{r,i}(s) ∧ (Y^{r-1}' ∨ ¬J_i^e(s) ∧ X_{r,i}'). This is the relation above
regrouped by cells. The cells partition W, so the terms are disjoint in s; a term per
ring for the moves to a lower ring and a term per cell for the moves that stay would
overlap on every state of the ring. The disjoint terms are smaller and cheaper to unite
(the same BDDs; `check`'s strategy phase, old and new code in turn, medians of 7 on
a slow day of the shared machine: AMBA 4 1.50 → 1.21 s, AMBA 3 0.94 → 0.65 s; the
controller files of ISR, grid 10×10/32 and AMBA 3 are byte-identical). The goal-reached
moves join the last states-first product (:meth:`_TermBuilder.finish`; grid 10×10/32
0.45 → 0.20 s), or, relation first, ρs ∧ adm ∧ W ∧ W' is built once and cut down to each goal. The
terms are built by :class:`_TermBuilder`, with ρs first or with the state sets first,
whichever keeps the products small. CUDD's dynamic reordering is
paused while the relations are built: the order found by the fixpoint suits them, and
sifting these intermediate relations cost more than building them (measured: AMBA 3,
5.97 s with reordering against 0.49 s without). It stays paused afterwards, for the
controller's steps.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from playcall.errors import UnrealizableError
from playcall.symbolic.backend import Node, union
from playcall.symbolic.context import SymbolicContext

if TYPE_CHECKING:
    from playcall.synthesis.gr1 import GoalRings, Solution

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
    """The terms of one goal's moves, pursue ∧ now(s) ∧ target(s, s').

    Each term is a *cell* of the rank partition with the moves it may take (see
    :func:`_cells`), so the terms are disjoint in their current states. Two ways to
    build them, both giving the same relation. *Relation first*: each term is
    (pursue ∧ now) ∧ target as it is made, where pursue is ρs ∧ adm ∧ W (∧ ¬J_j); this
    keeps every product small when the state sets are complex (AMBA: now ∧ target alone
    is tens of thousands of nodes, pursue ∧ now a few thousand). *States first*: the
    products now ∧ target are united first and conjoined with ``pursue`` once per
    ``limit`` nodes; on playbooks, whose state sets are a region and a few sensors, this
    is several times faster (grid 10×10 with 32 plays: 0.19 s against 0.03 s). The
    builder starts states first and switches to relation first, for the rest of the
    strategy, on the first product larger than ``limit``."""

    def __init__(self, ctx: SymbolicContext, base: Node, *, limit: int) -> None:
        self.ctx = ctx
        self.base = base  # ρs ∧ adm ∧ W
        self.limit = limit
        self.states_first = True
        self.avoid = ctx.true
        self.reached = ctx.false
        self._pursue: Node | None = None
        self.pending = ctx.false
        self.terms: list[Node] = []

    def start(self, avoid: Node, reached: Node) -> None:
        """A goal's terms: ``avoid`` is ¬J_j (``true`` for a step goal), the states whose
        ranked moves pursue the goal; ``reached`` its goal-reached steps J_j ∧ W' (over
        s and s')."""
        self.avoid = avoid
        self.reached = reached
        self._pursue = None
        self.pending = self.ctx.false
        self.terms = []

    @property
    def pursue(self) -> Node:
        """ρs ∧ adm ∧ W ∧ avoid, made when a term needs it."""
        if self._pursue is None:
            self._pursue = self.base & self.avoid
        return self._pursue

    def add(self, now: Node, target: Node) -> None:
        """Add the moves from the states ``now`` allowed by ``target`` (over s and s')."""
        if not self.states_first:
            self.terms.append((self.pursue & now) & target)
            return
        product = now & target
        if len(product) > self.limit:
            self.states_first = False
            self.terms.append(self.pursue & product)
            return
        self.pending = self.pending | product
        if len(self.pending) > self.limit:
            self.terms.append(self.pursue & self.pending)
            self.pending = self.ctx.false

    def finish(self, reached_moves: Callable[[], Node]) -> list[Node]:
        """The terms, with the goal-reached moves: states first, the goal-reached steps
        join the last product, base ∧ (reached ∨ avoid ∧ pending), one conjunction for
        what would be two and a union (grid 10×10/32: the relation in half the time);
        relation first, ``reached_moves()``."""
        if self.states_first or self.pending != self.ctx.false:
            self.terms.append(self.base & (self.reached | (self.avoid & self.pending)))
            self.pending = self.ctx.false
        else:
            self.terms.append(reached_moves())
        return self.terms


def _cells(
    ctx: SymbolicContext, rings: GoalRings, not_assumptions: tuple[Node, ...]
) -> Iterator[tuple[Node, Node]]:
    """The rank cells P_{r,i} of one goal with the moves each may take, (P_{r,i}(s),
    target(s, s')): into a lower ring, Y^{r-1}', and where J_i^e is false also into the
    layer, X_{r,i}' (the relation of the module docstring, regrouped by the cells: they
    partition W, so the terms of the union are disjoint in s, which makes them smaller
    and their union cheaper than one term per ring and one per cell)."""
    below = ctx.false
    below_next = ctx.false
    for r, ring in enumerate(rings.rings):
        exact = ring & ~below
        taken = ctx.false
        for i, layer in enumerate(rings.layers[r]):
            rank = exact & layer & ~taken
            taken = taken | layer
            if rank == ctx.false:
                continue
            stay = not_assumptions[i]
            if stay == ctx.false:
                target = below_next
            elif r == 0:
                target = stay & ctx.prime(layer)
            else:
                target = ctx.ite(stay, ctx.prime(layer | below), below_next)
            if target != ctx.false:
                yield rank, target
        below = ring
        below_next = ctx.prime(ring)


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
        builder = _TermBuilder(ctx, base, limit=PRODUCT_LIMIT * len(base))
        # the goal-reached moves of every goal, relation first: from a goal state, anywhere
        # in W (ρs ∧ adm ∧ W ∧ W', made once, when first needed, and cut down to each goal)
        @functools.cache
        def stay_winning() -> Node:
            return base & winning_next

        def reached_moves(goal: Node) -> Callable[[], Node]:
            return lambda: stay_winning() & goal

        moves: list[Node] = []
        for j, goal_rings in enumerate(solution.rings):
            if progress is not None:
                progress(f"strategy: goal {j + 1} of {len(goals)}")
            goal = goals[j]
            # the moves toward the goal: their current states are ranked, so inside W
            builder.start(ctx.true if has_next[j] else ~goal, goal & winning_next)
            for now, target in _cells(ctx, goal_rings, not_assumptions):
                builder.add(now, target)
            moves.append(union(ctx.false, builder.finish(reached_moves(goal))))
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
