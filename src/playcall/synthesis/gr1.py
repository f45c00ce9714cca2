"""The GR(1) game solver: the fixpoint of Bloem, Jobstmann, Piterman, Pnueli and Sa'ar.

Reference: R. Bloem, B. Jobstmann, N. Piterman, A. Pnueli, Y. Sa'ar, "Synthesis of
Reactive(1) designs", Journal of Computer and System Sciences 78(3):911–938, 2012
(after Piterman, Pnueli and Sa'ar, VMCAI 2006).

The math
--------
A GR(1) specification (θe ∧ □ρe ∧ ⋀_{i<m} □◇J_i^e) → (θs ∧ □ρs ∧ ⋀_{j<n} □◇J_j^s) is
played in Mealy steps: the environment picks the next inputs x', then the system, knowing
them, the next outputs y'. The system's winning region is

    W = νZ. ⋀_{j<n} μY. ⋁_{i<m} νX. (J_j^s ∧ cpre(Z)) ∨ cpre(Y) ∨ (¬J_i^e ∧ cpre(X))

with the controllable predecessor cpre(T) = ∀x'. ∃y'. ρe → ρs ∧ T' of
:mod:`playcall.synthesis.cpre`. Read inside out: νX is the set of states from which the
system can force the play into the goal step or the previous ring, or else keep J_i^e
false forever (the environment then breaks its liveness, and the system wins); μY is the
attractor of goal j, computed in rings Y^1 ⊆ Y^2 ⊆ …; νZ is the set of states from which
every goal can be reached again and again. The specification is realizable when the
initial condition is won from W (:data:`~playcall.synthesis.options.Semantics`).

**Goals over steps.** A liveness formula may mention next values (slugs allows it; slugs
files use it). Such a goal is a predicate on the *transition* (s, x', y'): □◇J holds on
a run when infinitely many of its steps satisfy J. A system goal over a step is reached
by a step, and an environment goal over a step is kept or broken by the step, whose y'
the system chooses: an environment goal that mentions next outputs can be broken by the
system alone. The fixpoint then uses one controllable predecessor of a step target, as
slugs does (its ``computeWinningPositions``):

    W = νZ. ⋀_j μY. ⋁_i νX. cpre_step((J_j^s ∧ Z') ∨ Y' ∨ (¬J_i^e ∧ X'))

with cpre_step(S) = ∀x'. ∃y'. ρe → ρs ∧ S for a step predicate S; ¬J_i^e ∧ X' is a step
that breaks J_i^e and lands in X, so νX is the set of states from which the system can
force, step after step, either progress or a step that breaks J_i^e. For goals over
current values both forms compute the same W (cpre distributes over the disjunction);
the first, *separate* form costs one cpre per X iteration because J_j ∧ cpre(Z) and
cpre(Y) are computed once per Y iteration. The form is chosen once, before the fixpoint
(:data:`~playcall.synthesis.options.FixpointForm`): separate unless a liveness formula
mentions next values.

Implementation
--------------
One function per fixpoint: :func:`_nu_z`, :func:`_mu_y`, :func:`_nu_x`; the form is an
object with the three terms of the fixpoint body (:class:`_Separate`, :class:`_Combined`).
The paper's names Z, Y, X are used only in these functions.

* **Gauss–Seidel outer iteration**: Z is intersected with goal j's attractor as soon as
  it is computed, and goal j+1 uses the smaller Z. νZ stops after n consecutive goals left
  Z unchanged, so the stored rings were all computed from the final Z = W.
* **Recycling**: νX for (goal j, ring r, environment goal i) starts from its value in the
  previous computation of goal j instead of ``true``. Z only shrinks, hence so do all
  iterates, and a greatest fixpoint iteration started from a post-fixpoint above the new
  one converges to it (Firman, Maoz and Ringert, Acta Informatica 2020).
* **Early exit** (``realizability_only``): the initial-condition check is monotone in Z,
  so as soon as it fails for the current Z ⊇ W the specification is unrealizable.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from playcall.spec.model import GR1Spec
from playcall.symbolic.backend import Node
from playcall.symbolic.context import SymbolicContext
from playcall.symbolic.game import SymbolicGame, build_game
from playcall.synthesis.cpre import TransitionRelation
from playcall.synthesis.options import FixpointForm, Semantics, SolverOptions

Progress = Callable[[str], None]

__all__ = [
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
    ``transition`` the clustered relation used by strategies and counter-strategies
    (:class:`~playcall.synthesis.strategy.SymbolicStrategy`,
    :func:`~playcall.synthesis.relation.build_strategy_relation`,
    :func:`~playcall.synthesis.counter.counterstrategy` take a solution).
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

    @property
    def context(self) -> SymbolicContext:
        return self.game.context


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


# --- the two forms of the fixpoint body --------------------------------------------------


class _Separate:
    """The body (J_j ∧ cpre Z) ∨ cpre Y ∨ (¬J_i^e ∧ cpre X), over states: ``goal`` and
    ``ring`` are sets of states, so a ring's target is computed once per Y iteration and
    an X iteration costs one cpre. Liveness formulas over current values only."""

    name = "separate"

    def __init__(self, trans: TransitionRelation) -> None:
        self.trans = trans

    def goal(self, goal: Node, Z: Node) -> Node:
        """J_j ∧ cpre(Z)."""
        return goal & self.trans.cpre(Z)

    def ring(self, goal_term: Node, Y: Node) -> Node:
        """(J_j ∧ cpre Z) ∨ cpre(Y): the states that progress."""
        return goal_term | self.trans.cpre(Y)

    def hold(self, progress: Node, not_assumption: Node, X: Node) -> Node:
        """progress ∨ (¬J_i^e ∧ cpre(X))."""
        return progress | (not_assumption & self.trans.cpre(X))

    def progress_only(self, progress: Node) -> Node:
        """νX when ¬J_i^e is false: the states that progress."""
        return progress


class _Combined:
    """The body cpre_step((J_j ∧ Z') ∨ Y' ∨ (¬J_i^e ∧ X')), one cpre of a step target
    (slugs' form): ``goal`` and ``ring`` are predicates on steps, so liveness formulas may
    mention next values."""

    name = "combined"

    def __init__(self, trans: TransitionRelation) -> None:
        self.trans = trans
        self.ctx = trans.ctx

    def goal(self, goal: Node, Z: Node) -> Node:
        """J_j ∧ Z' (a step)."""
        return goal & self.ctx.prime(Z)

    def ring(self, goal_term: Node, Y: Node) -> Node:
        """(J_j ∧ Z') ∨ Y': the steps that progress."""
        return goal_term | self.ctx.prime(Y)

    def hold(self, progress: Node, not_assumption: Node, X: Node) -> Node:
        """cpre_step(progress ∨ (¬J_i^e ∧ X'))."""
        return self.trans.cpre_next(progress | (not_assumption & self.ctx.prime(X)))

    def progress_only(self, progress: Node) -> Node:
        """νX when ¬J_i^e is false: cpre_step(progress)."""
        return self.trans.cpre_next(progress)


_Form = _Separate | _Combined


def _form(game: SymbolicGame, trans: TransitionRelation, wanted: FixpointForm) -> _Form:
    """The form of the fixpoint body, chosen once (see the module docstring)."""
    if wanted == "auto":
        wanted = "combined" if game.liveness_has_next else "separate"
    if wanted == "separate":
        if game.liveness_has_next:
            raise ValueError("the separate fixpoint form needs liveness over current values")
        return _Separate(trans)
    if wanted == "combined":
        return _Combined(trans)
    raise ValueError(f"unknown fixpoint form {wanted!r}; use 'auto', 'separate' or 'combined'")


# --- the fixpoint ----------------------------------------------------------------------


class _Run:
    """What one solve shares between the three fixpoints: the game, the chosen form, the
    options, the recycled greatest fixpoints and the counters for :class:`SolveStats`."""

    def __init__(
        self,
        game: SymbolicGame,
        form: _Form,
        options: SolverOptions,
        semantics: Semantics,
        progress: Progress | None,
    ) -> None:
        self.game = game
        self.ctx = game.context
        self.form = form
        self.options = options
        self.semantics = semantics
        self.progress = progress
        self.goals = game.sys_goals
        self.goal_has_next = tuple(c.has_next for c in game.sys_liveness)
        self.not_assumptions = tuple(~g for g in game.env_goals)
        self.keep_rings = not options.realizability_only
        self.adaptive = self.ctx.options.reordering == "adaptive"
        self.recycled: dict[tuple[int, int, int], Node] = {}
        self.x_iterations = 0
        self.goal_computations = 0
        self.early_exit = False


def _nu_z(run: _Run) -> tuple[Node, list[GoalRings | None], list[int]]:
    """νZ. ⋀_j μY. …: the winning region, each goal's rings and Y iteration count
    (Gauss–Seidel: Z shrinks after every goal; stops when n goals in a row leave it)."""
    n = len(run.goals)
    Z = run.ctx.true
    rings: list[GoalRings | None] = [None] * n
    y_counts = [0] * n
    unchanged = 0
    j = 0
    while unchanged < n:
        if run.progress is not None:
            run.progress(f"fixpoint: pass {run.goal_computations // n + 1}, goal {j + 1} of {n}")
        Y, rings[j], y_counts[j] = _mu_y(run, j, Z)
        run.goal_computations += 1
        Z_new = Z & Y
        if Z_new == Z:
            unchanged += 1
        else:
            unchanged = 0
            Z = Z_new
            if run.options.realizability_only and not initial_condition_holds(
                run.game, Z, run.semantics
            ):
                run.early_exit = True
                break
        j = (j + 1) % n
    return Z, rings, y_counts


def _mu_y(run: _Run, j: int, Z: Node) -> tuple[Node, GoalRings, int]:
    """μY. ⋁_i νX. …: the attractor of goal j inside Z, its rings Y^1 ⊆ Y^2 ⊆ … and the
    layers (one νX per environment goal) of each ring, and the number of rings."""
    ctx = run.ctx
    form = run.form
    goal_term = form.goal(run.goals[j], Z)
    Y = ctx.false
    rings: list[Node] = []
    layers: list[tuple[Node, ...]] = []
    r = 0
    while True:
        r += 1
        progress = form.ring(goal_term, Y)
        layer: list[Node] = []
        Y_new = ctx.false
        for i, not_assumption in enumerate(run.not_assumptions):
            X = _nu_x(run, progress, not_assumption, (j, r, i))
            if run.keep_rings:
                layer.append(X)
            Y_new = Y_new | X
        if Y_new == Y:
            break
        Y = Y_new
        if run.keep_rings:
            rings.append(Y)
            layers.append(tuple(layer))
    return Y, GoalRings(j, tuple(rings), tuple(layers), run.goal_has_next[j]), r - 1


def _nu_x(run: _Run, progress: Node, not_assumption: Node, key: tuple[int, int, int]) -> Node:
    """νX. progress ∨ (¬J_i^e ∧ cpre X) (in the chosen form), started from its value for
    the same (goal, ring, environment goal) in the previous pass when recycling."""
    ctx = run.ctx
    form = run.form
    run.x_iterations += 1
    if not_assumption == ctx.false:
        return form.progress_only(progress)
    recycle = run.options.recycle
    X = run.recycled.get(key, ctx.true) if recycle else ctx.true
    while True:
        if run.adaptive:
            ctx.check_adaptive_reordering()
        X_new = form.hold(progress, not_assumption, X)
        if X_new == X:
            break
        X = X_new
        run.x_iterations += 1
    if recycle:
        run.recycled[key] = X
    return X


# --- entry points -------------------------------------------------------------------------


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
    form = _form(game, trans, options.form)
    before = ctx.reorder_seconds
    ctx.enter_fixpoint_phase()
    seconds.append(("reorder", ctx.reorder_seconds - before))
    start = time.perf_counter()
    run = _Run(game, form, options, semantics, progress)
    winning, rings, y_counts = _nu_z(run)
    seconds.append(("fixpoint", time.perf_counter() - start))
    start = time.perf_counter()
    realizable = initial_condition_holds(game, winning, semantics)
    seconds.append(("initial", time.perf_counter() - start))
    stats_raw = ctx.statistics()
    all_rings: tuple[GoalRings, ...] | None = None
    ring_nodes = 0
    if not options.realizability_only and all(r is not None for r in rings):
        all_rings = tuple(r for r in rings if r is not None)
        ring_nodes = sum(len(y) for g in all_rings for y in g.rings)
    nodes = (
        ("winning", len(winning)),
        ("rings", ring_nodes),
        ("env_transition", len(trans.env_transition)),
        ("sys_clusters", sum(trans.cluster_sizes)),
        ("live", int(stats_raw.get("n_nodes", 0))),
        ("peak", int(stats_raw.get("peak_nodes", 0))),
    )
    stats = SolveStats(
        seconds=tuple(seconds),
        outer_iterations=-(-run.goal_computations // max(1, len(run.goals))),
        goal_computations=run.goal_computations,
        y_iterations=tuple(y_counts),
        x_iterations=run.x_iterations,
        cpre_calls=trans.cpre_calls,
        cpre_seconds=trans.cpre_seconds,
        nodes=nodes,
        clusters=trans.cluster_sizes,
        reorderings=int(stats_raw.get("n_reorderings", 0)),
        early_exit=run.early_exit,
        form=form.name,
    )
    return Solution(
        spec=game.spec,
        semantics=semantics,
        realizable=realizable,
        winning=winning,
        rings=all_rings,
        stats=stats,
        game=game,
        transition=trans,
        options=options,
    )


def solve(
    spec: GR1Spec,
    *,
    semantics: Semantics = "slugs",
    options: SolverOptions | None = None,
    progress: Progress | None = None,
) -> Solution:
    """Solve the GR(1) game of ``spec``: realizability under ``semantics``, the winning
    region and (unless ``options.realizability_only``) the rings for strategies.
    ``progress`` is called with a short note at each step of the outer fixpoint."""
    options = options if options is not None else SolverOptions()
    game = build_game(spec, options.context)
    return solve_game(game, semantics=semantics, options=options, progress=progress)
