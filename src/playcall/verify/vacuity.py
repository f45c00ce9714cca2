"""Vacuous realizability: assumptions that make every guarantee hold trivially.

A GR(1) specification (θe ∧ □ρe ∧ ⋀□◇J_i^e) → (θs ∧ □ρs ∧ ⋀□◇J_j^s) is **vacuous**
when the vehicle wins it without its goals: keeping its own initial condition and safety
formulas, it can make the environment break its assumptions from every admissible
initial input (under the ``robotics`` semantics: from every initial state). Formally,
the game of the specification with every goal J_j^s replaced by ``false`` is realizable;
then "realizable" says nothing about the playbook's goals, and the controller may simply
wait for the world to break its rules. (Well-separation, Maoz and Ringert, FSE 2016,
asks the same question.)

Its winning region is the least fixpoint of the GR(1) fixpoint with no goal,

    V = μY. ⋁_i νX. cpre(Y) ∨ (¬J_i^e ∧ cpre(X))

(the vehicle forces either a state where the environment has no admissible input, or a
run that stays out of some J_i^e forever) computed on the solver's own transition
relation, so it costs a few controllable predecessors after a solve
(:func:`is_vacuous`).

Why it is vacuous, from the strongest reason to the weakest (``Vacuity.kind``):

* ``no-initial-input``: no initial input satisfies the environment's initial condition;
* ``unsatisfiable``: no run of the world at all, whatever the vehicle does, satisfies the
  assumptions (θe ∧ □ρe ∧ ⋀□◇J_i^e has no model: contradictory liveness such as
  ``G !C`` with ``GF C``, or safety that stops the world);
* ``forced``: the assumptions can hold, but the vehicle, keeping its own rules, can
  always make the environment break them;
* ``no-initial-state`` (``robotics`` only): the two initial conditions have no common
  state.

The *core* is a 1-minimal set of the playbook's parts (elements of
:mod:`playcall.verify.explain`) with the same reason: for the first three the
assumption-side parts (assumptions, sensor shorthands, the one-play-at-a-time
assumption (5), the environment's initial condition), with the vehicle's rules kept as
they are; for ``no-initial-state`` any parts.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from playcall.spec.model import GR1Spec
from playcall.symbolic.backend import Node
from playcall.symbolic.game import SymbolicGame, build_game
from playcall.synthesis import (
    SolverOptions,
    TransitionRelation,
    initial_condition_holds,
    solve,
)
from playcall.verify.explain import Element, _keys, restrict, spec_elements

__all__ = ["Vacuity", "find_vacuity", "is_vacuous", "vacuity_kind", "vacuous_region"]

ENV_PARTS = ("env_init", "env_safety", "env_liveness")

_REASONS = {
    "no-initial-input": "no initial input satisfies the environment's initial condition",
    "unsatisfiable": "no run of the environment satisfies them all, whatever the vehicle does",
    "forced": "the vehicle, keeping its own rules, can always make the environment break them",
    "no-initial-state": "no initial state satisfies both initial conditions",
}


@dataclass(frozen=True)
class Vacuity:
    """Why a specification is vacuous, and a 1-minimal core of the parts responsible."""

    kind: str  # no-initial-input, unsatisfiable, forced, no-initial-state
    core: tuple[Element, ...]
    minimal: bool
    checks: int = 0

    @property
    def reason(self) -> str:
        return _REASONS[self.kind]

    @property
    def headline(self) -> str:
        if self.kind == "no-initial-state":
            return f"the initial conditions can never hold together: {self.reason}"
        return f"the assumptions can never hold: {self.reason}"

    def describe(self) -> str:
        """The headline and the core, one part a line (for an exception's message)."""
        lines = [self.headline + ", so every guarantee holds trivially"]
        lines += [f"  - {e.render()}" for e in self.core]
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "headline": self.headline,
            "minimal": self.minimal,
            "core": [
                {
                    "kind": e.kind,
                    "name": e.name,
                    "description": e.description,
                    "location": None if e.location is None else e.location.to_json(),
                }
                for e in self.core
            ],
        }


# --- the fixpoints ------------------------------------------------------------------------


def vacuous_region(game: SymbolicGame, trans: TransitionRelation) -> Node:
    """The states from which the vehicle, keeping ρs, forces the environment to break its
    assumptions: μY. ⋁_i νX. cpre(Y) ∨ (¬J_i^e ∧ cpre(X)) (the combined form, one cpre
    of a step target, when a liveness formula mentions next values, as in the solver)."""
    ctx = game.context
    combined = game.liveness_has_next
    not_goals = tuple(~g for g in game.env_goals)
    region = ctx.false
    while True:
        base = ctx.prime(region) if combined else trans.cpre(region)
        grown = region
        for not_goal in not_goals:
            stay = ctx.true
            while True:
                if combined:
                    new = trans.cpre_next(base | (not_goal & ctx.prime(stay)))
                else:
                    new = base | (not_goal & trans.cpre(stay))
                if new == stay:
                    break
                stay = new
            grown = grown | stay
        if grown == region:
            return region
        region = grown


def _satisfiable(game: SymbolicGame) -> bool:
    """Whether some run of the world (the vehicle's variables free, its rules ignored)
    satisfies θe ∧ □ρe ∧ ⋀□◇J_i^e: the Emerson–Lei fair-states fixpoint
    νZ. ⋀_i EX E[Z U (Z ∧ J_i)] over ρe, intersected with θe."""
    ctx = game.context
    spec = game.spec
    names = [v.name for v in spec.variables]
    sys_names = [v.name for v in spec.variables if v.owner == "sys"]
    rho = game.env_transition & ctx.ranges(sys_names, next=True)
    init = game.env_init_node & ctx.ranges(sys_names)
    if init == ctx.false:
        return False
    next_bits = (*ctx.env_next_bits, *ctx.sys_next_bits)

    def ex(target_next: Node) -> Node:
        return ctx.and_exists(rho, target_next, next_bits)

    region = ctx.ranges(names)
    while True:
        new = region
        for conjunct in game.env_liveness:
            goal = conjunct.node
            target = region & ex(goal & ctx.prime(region)) if conjunct.has_next else region & goal
            reach = ctx.false
            while True:
                grown = target | (region & ex(ctx.prime(reach)))
                if grown == reach:
                    break
                reach = grown
            new = new & (reach if conjunct.has_next else ex(ctx.prime(reach)))
        if new == region:
            break
        region = new
    return (init & region) != ctx.false


def is_vacuous(solution: Any) -> bool:
    """Whether a solved specification is vacuous (see the module docstring): one least
    fixpoint on ``solution``'s own game and transition relation."""
    game = solution.game
    region = vacuous_region(game, solution.transition)
    return initial_condition_holds(game, region, solution.semantics)


def vacuity_kind(game: SymbolicGame, semantics: str = "slugs") -> str:
    """The strongest reason (see the module docstring) of a game known to be vacuous."""
    ctx = game.context
    if game.env_init_node == ctx.false:
        return "no-initial-input"
    if not _satisfiable(game):
        return "unsatisfiable"
    if semantics == "robotics" and (game.env_init_node & game.sys_init_node) == ctx.false:
        return "no-initial-state"
    return "forced"


# --- the core -----------------------------------------------------------------------------


def _env_keys(spec: GR1Spec) -> set[tuple[str, str]]:
    keys: set[tuple[str, str]] = set()
    for part, items in spec.parts():
        if part in ENV_PARTS:
            for item in items:
                keys.update(k for k in _keys(item) if k is not None)
    return keys


def _predicate(kind: str, semantics: str) -> Callable[[GR1Spec], bool]:
    def holds(spec: GR1Spec) -> bool:
        game = build_game(spec)
        ctx = game.context
        if kind == "no-initial-input":
            return bool(game.env_init_node == ctx.false)
        if kind == "unsatisfiable":
            return not _satisfiable(game)
        if kind == "no-initial-state":
            return bool((game.env_init_node & game.sys_init_node) == ctx.false)
        return initial_condition_holds(
            game,
            vacuous_region(game, TransitionRelation(game)),
            semantics,  # type: ignore[arg-type]
        )

    return holds


def vacuity_core(
    spec: GR1Spec,
    kind: str,
    semantics: str = "slugs",
    *,
    budget_seconds: float | None = None,
) -> tuple[tuple[Element, ...], bool, int]:
    """A 1-minimal set of parts with the same reason ``kind`` (see the module docstring):
    (core, verified minimal, checks made). With ``budget_seconds`` the shrinking stops
    when the budget is spent (the core is then not verified minimal)."""
    deadline = None if budget_seconds is None else time.perf_counter() + budget_seconds
    elements = spec_elements(spec)
    holds = _predicate(kind, semantics)
    if kind == "no-initial-state":
        candidates = [e.key for e in elements]
        fixed: set[tuple[str, str]] = set()
    else:
        env = _env_keys(spec)
        candidates = [e.key for e in elements if e.key in env]
        fixed = {e.key for e in elements if e.key not in env}
    checks = 0
    cache: dict[frozenset[tuple[str, str]], bool] = {}

    def vacuous(keep: Iterable[tuple[str, str]]) -> bool:
        nonlocal checks
        key = frozenset(keep)
        if key not in cache:
            checks += 1
            cache[key] = holds(restrict(spec, set(key) | fixed))
        return cache[key]

    core = list(candidates)
    by_key = {e.key: e for e in elements}
    complete = True
    changed = True
    while changed and complete:
        changed = False
        for key in list(core):
            if deadline is not None and time.perf_counter() > deadline:
                complete = False
                break
            trial = [k for k in core if k != key]
            if vacuous(trial):
                core = trial
                changed = True
    minimal = complete and all(not vacuous([k for k in core if k != key]) for key in core)
    ordered = tuple(by_key[k] for k in (e.key for e in elements) if k in core)
    return ordered, minimal, checks


def find_vacuity(
    spec: GR1Spec,
    semantics: str = "slugs",
    *,
    solution: Any = None,
    budget_seconds: float | None = 10.0,
) -> Vacuity | None:
    """``None`` unless ``spec`` is vacuous; else why, with a core. ``solution``: a solve of
    ``spec`` under ``semantics`` to reuse (its game and transition relation)."""
    if solution is None:
        solution = solve(
            spec,
            semantics=semantics,  # type: ignore[arg-type]
            options=SolverOptions(realizability_only=True),
        )
    if not solution.realizable or not is_vacuous(solution):
        return None
    kind = vacuity_kind(solution.game, semantics)
    core, minimal, checks = vacuity_core(spec, kind, semantics, budget_seconds=budget_seconds)
    return Vacuity(kind, core, minimal, checks)
