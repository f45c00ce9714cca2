"""The GR(1) game solver.

The winning region of the system in the game of a GR(1) specification is the fixpoint of
Piterman, Pnueli and Sa'ar ("Synthesis of Reactive(1) Designs", VMCAI 2006) and Bloem,
Jobstmann, Piterman, Pnueli and Sa'ar ("Synthesis of Reactive(1) designs", JCSS 78(3),
2012), over n system goals J_j^s and m environment goals J_i^e:

    W = νZ. ⋀_{j<n} μY. ⋁_{i<m} νX. (J_j^s ∧ cpre(Z)) ∨ cpre(Y) ∨ (¬J_i^e ∧ cpre(X))

with the Mealy controllable predecessor ``cpre`` of :mod:`playcall.synthesis.cpre`. Read
inside out: X are the states from which the system can stay in ¬J_i^e forever (so the
environment violates its liveness) unless it reaches the next ring; Y is the attractor
of goal j in rings Y^1 ⊆ Y^2 ⊆ …; Z is the set of states from which every goal is
reachable again and again.

Implementation notes (the fixpoint variables keep the paper's names Z, Y, X only here):

* **Separate form** (default): per Y iteration, ``J_j ∧ cpre(Z)`` (once per goal and
  outer iteration) and ``cpre(Y)`` are computed once; an X iteration is then
  ``X := G ∨ (¬J_i^e ∧ cpre(X))``, one cpre. With liveness formulas that mention next
  values the *combined* form of slugs is used, ``X := cpre((J_j ∧ Z') ∨ Y' ∨ (¬J_i ∧ X'))``
  (the same winning region for state liveness; see :data:`~.options.FixpointForm`).
* **Gauss–Seidel outer iteration**: Z is intersected with Y_j as soon as goal j is done,
  and goal j+1 uses the smaller Z. The outer loop stops after n consecutive goals left Z
  unchanged, so the stored rings were all computed from the final Z = W.
* **Recycling**: the greatest fixpoint X for (goal j, ring r, assumption i) starts from its
  value in the previous computation of goal j instead of ``true``. Z only shrinks, hence
  so do all iterates, and a gfp iteration started from a post-fixpoint above the new gfp
  converges to it (Firman, Maoz, Ringert, Acta Informatica 2020).
* **Early exit** (``realizability_only``): the initial-condition check is monotone in Z,
  so as soon as it fails for the current Z ⊇ W the specification is unrealizable.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

from playcall.spec.model import GR1Spec
from playcall.symbolic.backend import Node
from playcall.symbolic.context import SymbolicContext
from playcall.symbolic.game import SymbolicGame, build_game
from playcall.synthesis.cpre import TransitionRelation
from playcall.synthesis.options import Semantics, SolverOptions

if TYPE_CHECKING:
    from playcall.synthesis.strategy import SymbolicStrategy

Progress = Callable[[str], None]

__all__ = [
    "CuddEngine",
    "GR1Engine",
    "GoalRings",
    "Solution",
    "SolveStats",
    "initial_condition_holds",
    "losing_initial",
    "solve",
    "solve_game",
]


@dataclass(frozen=True, slots=True, eq=False)
class GoalRings:
    """The attractor of system goal ``goal`` computed from the final winning region W.

    ``rings[r]`` is Y^{r+1} (cumulative: ``rings[0] ⊆ rings[1] ⊆ … ⊆ rings[-1] = W``);
    ``layers[r][i]`` is the greatest fixpoint X of environment goal i in that iteration
    (``rings[r]`` is the union of ``layers[r]``). ``has_next``: the goal mentions next
    values (it is reached by a step, not a state).
    """

    goal: int
    rings: tuple[Node, ...]
    layers: tuple[tuple[Node, ...], ...]
    has_next: bool = False


@dataclass(frozen=True, slots=True)
class SolveStats:
    """Measurements of one solve. ``seconds`` per phase: ``encode`` (context and formulas),
    ``transition`` (clusters and schedule), ``reorder`` (sifting before the fixpoint),
    ``fixpoint``, ``initial`` (initial-condition check); ``cpre_seconds`` is the time spent
    inside cpre calls (CUDD work plus a little Python). ``nodes``: BDD sizes (``winning``,
    ``rings``, ``env_transition``, ``sys_clusters``, ``live`` and ``peak`` manager nodes)."""

    seconds: tuple[tuple[str, float], ...]
    outer_iterations: int
    goal_computations: int
    y_iterations: tuple[int, ...]
    x_iterations: int
    cpre_calls: int
    cpre_seconds: float
    nodes: tuple[tuple[str, int], ...]
    clusters: tuple[int, ...]
    reorderings: int
    early_exit: bool
    form: str

    def phase(self, name: str) -> float:
        return dict(self.seconds).get(name, 0.0)

    @property
    def total_seconds(self) -> float:
        return sum(s for _, s in self.seconds)

    def as_dict(self) -> dict[str, object]:
        return {
            "seconds": dict(self.seconds),
            "outer_iterations": self.outer_iterations,
            "goal_computations": self.goal_computations,
            "y_iterations": list(self.y_iterations),
            "x_iterations": self.x_iterations,
            "cpre_calls": self.cpre_calls,
            "cpre_seconds": self.cpre_seconds,
            "nodes": dict(self.nodes),
            "clusters": list(self.clusters),
            "reorderings": self.reorderings,
            "early_exit": self.early_exit,
            "form": self.form,
        }


@dataclass(frozen=True, eq=False)
class Solution:
    """The result of solving a GR(1) game.

    ``winning`` is the system's winning region W (exact unless ``stats.early_exit``);
    ``rings`` the per-goal attractors for strategy extraction (``None`` when solved with
    ``realizability_only``). ``game`` holds the context and the compiled spec;
    ``transition`` the clustered relation used by strategies and counter-strategies.
    """

    spec: GR1Spec
    semantics: Semantics
    realizable: bool
    winning: Node
    rings: tuple[GoalRings, ...] | None
    stats: SolveStats
    game: SymbolicGame
    transition: TransitionRelation
    options: SolverOptions
    _strategy: list[SymbolicStrategy] = field(default_factory=list, repr=False)

    @property
    def context(self) -> SymbolicContext:
        return self.game.context

    def strategy(self) -> SymbolicStrategy:
        """The symbolic strategy (made once, then shared; requires a realizable solution
        with rings)."""
        if not self._strategy:
            from playcall.synthesis.strategy import SymbolicStrategy

            self._strategy.append(SymbolicStrategy(self))
        return self._strategy[0]


class GR1Engine(Protocol):
    """A GR(1) solver backend."""

    @property
    def name(self) -> str: ...

    def solve(
        self,
        spec: GR1Spec,
        *,
        semantics: Semantics = "slugs",
        options: SolverOptions | None = None,
        progress: Progress | None = None,
    ) -> Solution: ...


def initial_condition_holds(game: SymbolicGame, region: Node, semantics: Semantics) -> bool:
    """Whether the initial condition is won from ``region`` (see
    :data:`~playcall.synthesis.options.Semantics`)."""
    return losing_initial(game, region, semantics) == game.context.false


def losing_initial(game: SymbolicGame, region: Node, semantics: Semantics) -> Node:
    """The witnesses of a failed initial condition: for ``"slugs"`` the initial inputs
    (over environment bits) without a winning initial output; for ``"robotics"`` the
    initial states outside ``region``."""
    ctx = game.context
    theta_e = game.env_init_node
    theta_s = game.sys_init_node
    if semantics == "robotics":
        return theta_e & theta_s & ~region
    if semantics != "slugs":
        raise ValueError(f"unknown semantics {semantics!r}")
    sys_bits = ctx.sys_bits
    possible = ctx.exist(sys_bits, theta_e) if sys_bits else theta_e
    good = ctx.and_exists(theta_e & theta_s, region, sys_bits) if sys_bits else (
        theta_e & theta_s & region
    )
    return possible & ~good


class _Fixpoint:
    """One run of the GR(1) fixpoint over a transition relation."""

    def __init__(
        self,
        game: SymbolicGame,
        trans: TransitionRelation,
        options: SolverOptions,
        semantics: Semantics,
        progress: Progress | None = None,
    ) -> None:
        self.game = game
        self.progress = progress
        self.trans = trans
        self.options = options
        self.semantics = semantics
        self.ctx = game.context
        form = options.form
        if form == "auto":
            form = "combined" if game.liveness_has_next else "separate"
        elif form == "separate" and game.liveness_has_next:
            raise ValueError("the separate fixpoint form needs liveness over current values")
        self.form = form
        self.goals = game.sys_goals
        self.goal_has_next = tuple(c.has_next for c in game.sys_liveness)
        self.not_assumptions = tuple(~g for g in game.env_goals)
        self.prev: dict[tuple[int, int, int], Node] = {}
        self.x_iterations = 0
        self.goal_computations = 0
        self.early_exit = False

    def run(self) -> tuple[Node, list[GoalRings | None], list[int]]:
        ctx = self.ctx
        n = len(self.goals)
        Z = ctx.true
        rings: list[GoalRings | None] = [None] * n
        y_counts = [0] * n
        unchanged = 0
        j = 0
        while unchanged < n:
            if self.progress is not None:
                self.progress(
                    f"fixpoint: pass {self.goal_computations // n + 1}, goal {j + 1} of {n}"
                )
            Y, goal_rings, y_count = self._goal(j, Z)
            self.goal_computations += 1
            rings[j] = goal_rings
            y_counts[j] = y_count
            Z_new = Z & Y
            if Z_new == Z:
                unchanged += 1
            else:
                unchanged = 0
                Z = Z_new
                if self.options.realizability_only and not initial_condition_holds(
                    self.game, Z, self.semantics
                ):
                    self.early_exit = True
                    break
            j = (j + 1) % n
        return Z, rings, y_counts

    def _goal(self, j: int, Z: Node) -> tuple[Node, GoalRings, int]:
        ctx = self.ctx
        trans = self.trans
        combined = self.form == "combined"
        J = self.goals[j]
        recycle = self.options.recycle
        keep = not self.options.realizability_only
        adaptive = ctx.options.reordering == "adaptive"
        # J_j ∧ Z' (a step target) in the combined form, J_j ∧ cpre(Z) in the separate one.
        reach_goal = J & (ctx.prime(Z) if combined else trans.cpre(Z))
        Y = ctx.false
        rings: list[Node] = []
        layers: list[tuple[Node, ...]] = []
        r = 0
        while True:
            r += 1
            if combined:
                base = reach_goal | ctx.prime(Y)
                Y_new = ctx.false
            else:
                base = reach_goal | trans.cpre(Y)
                Y_new = base
            layer: list[Node] = []
            for i, not_je in enumerate(self.not_assumptions):
                key = (j, r, i)
                if not_je == ctx.false:
                    X = trans.cpre_next(base) if combined else base
                    self.x_iterations += 1
                else:
                    X = self.prev.get(key, ctx.true) if recycle else ctx.true
                    while True:
                        self.x_iterations += 1
                        if adaptive:
                            ctx.check_adaptive_reordering()
                        if combined:
                            X_new = trans.cpre_next(base | (not_je & ctx.prime(X)))
                        else:
                            X_new = base | (not_je & trans.cpre(X))
                        if X_new == X:
                            break
                        X = X_new
                    if recycle:
                        self.prev[key] = X
                if keep:
                    layer.append(X)
                Y_new = Y_new | X
            if Y_new == Y:
                break
            Y = Y_new
            if keep:
                rings.append(Y)
                layers.append(tuple(layer))
        return Y, GoalRings(j, tuple(rings), tuple(layers), self.goal_has_next[j]), r - 1


def solve_game(
    game: SymbolicGame,
    *,
    semantics: Semantics = "slugs",
    options: SolverOptions | None = None,
    progress: Progress | None = None,
) -> Solution:
    """Solve an already compiled game."""
    options = options if options is not None else SolverOptions()
    if semantics not in ("slugs", "robotics"):
        raise ValueError(f"unknown semantics {semantics!r}; use 'slugs' or 'robotics'")
    ctx = game.context
    seconds: list[tuple[str, float]] = [("encode", game.encode_seconds)]
    start = time.perf_counter()
    trans = TransitionRelation(game, options.cluster_nodes)
    seconds.append(("transition", time.perf_counter() - start))
    before = ctx.reorder_seconds
    ctx.enter_fixpoint_phase()
    seconds.append(("reorder", ctx.reorder_seconds - before))
    start = time.perf_counter()
    fixpoint = _Fixpoint(game, trans, options, semantics, progress)
    Z, rings, y_counts = fixpoint.run()
    seconds.append(("fixpoint", time.perf_counter() - start))
    start = time.perf_counter()
    realizable = initial_condition_holds(game, Z, semantics)
    seconds.append(("initial", time.perf_counter() - start))
    stats_raw = ctx.statistics()
    all_rings: tuple[GoalRings, ...] | None = None
    ring_nodes = 0
    if not options.realizability_only and all(r is not None for r in rings):
        all_rings = tuple(r for r in rings if r is not None)
        ring_nodes = sum(len(y) for g in all_rings for y in g.rings)
    nodes = (
        ("winning", len(Z)),
        ("rings", ring_nodes),
        ("env_transition", len(trans.env_transition)),
        ("sys_clusters", sum(trans.cluster_sizes)),
        ("live", int(stats_raw.get("n_nodes", 0))),
        ("peak", int(stats_raw.get("peak_nodes", 0))),
    )
    stats = SolveStats(
        seconds=tuple(seconds),
        outer_iterations=-(-fixpoint.goal_computations // max(1, len(fixpoint.goals))),
        goal_computations=fixpoint.goal_computations,
        y_iterations=tuple(y_counts),
        x_iterations=fixpoint.x_iterations,
        cpre_calls=trans.cpre_calls,
        cpre_seconds=trans.cpre_seconds,
        nodes=nodes,
        clusters=trans.cluster_sizes,
        reorderings=int(stats_raw.get("n_reorderings", 0)),
        early_exit=fixpoint.early_exit,
        form=fixpoint.form,
    )
    return Solution(
        spec=game.spec,
        semantics=semantics,
        realizable=realizable,
        winning=Z,
        rings=all_rings,
        stats=stats,
        game=game,
        transition=trans,
        options=options,
    )


class CuddEngine:
    """playcall's engine: the fixpoint above over CUDD (``dd.cudd``)."""

    name = "cudd"

    def solve(
        self,
        spec: GR1Spec,
        *,
        semantics: Semantics = "slugs",
        options: SolverOptions | None = None,
        progress: Progress | None = None,
    ) -> Solution:
        options = options if options is not None else SolverOptions()
        game = build_game(spec, options.context)
        return solve_game(game, semantics=semantics, options=options, progress=progress)


def solve(
    spec: GR1Spec,
    *,
    semantics: Semantics = "slugs",
    options: SolverOptions | None = None,
    engine: GR1Engine | None = None,
    progress: Progress | None = None,
) -> Solution:
    """Solve the GR(1) game of ``spec``: realizability under ``semantics``, the winning
    region and (unless ``options.realizability_only``) the rings for strategies.
    ``progress`` is called with a short note at each step of the outer fixpoint."""
    chosen: GR1Engine = engine if engine is not None else CuddEngine()
    return chosen.solve(spec, semantics=semantics, options=options, progress=progress)
