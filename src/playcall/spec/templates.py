"""The paper's LTL templates, one function per equation.

Apker, Johnson and Humphrey, "LTL Templates for Play-Calling Supervisory Control",
section IV, equations (1)–(7). Each function returns the formulas exactly as the paper
prints them (with the fixes of docs/semantics.md applied where noted), as
:class:`~playcall.spec.model.SpecFormula` values tagged with their provenance. Safety
formulas are returned as the bodies ρ of □ρ and liveness formulas as the bodies J of □◇J
(see :mod:`playcall.spec.model`).

Notation: C a command, B a behavior, M a mission sensor literal, H a health sensor, R a
region (a value of the single region variable). The merging of several biconditionals
over one behavior (docs/semantics.md, fix 2) is not a template; it is done by the compiler.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from playcall.ltl.ast import (
    Arith,
    Compare,
    ExactlyOne,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Var,
    conj,
    disj,
    neg,
)
from playcall.spec.model import Provenance, SpecFormula


@dataclass(frozen=True, slots=True)
class Literal:
    """A proposition or its negation (a mission sensor ``M`` may be ``¬S_Data``)."""

    name: str
    positive: bool = True

    def formula(self) -> Formula:
        return Var(self.name) if self.positive else neg(Var(self.name))


def _all(names: Sequence[str]) -> list[Formula]:
    return [Var(n) for n in names]


HealthViews = Mapping[str, Formula]
"""What the templates read for a health sensor held with ``hold: k`` (docs/semantics.md,
fix 8): its counter's "held healthy" formula instead of the raw proposition."""


def _health(names: Sequence[str], views: HealthViews | None) -> list[Formula]:
    if not views:
        return _all(names)
    return [views.get(n, Var(n)) for n in names]


def regions_map(
    adjacency: Sequence[tuple[str, Sequence[str]]],
    provenance: dict[str, Provenance],
    exactly_one: Provenance,
) -> tuple[SpecFormula, ...]:
    """Equations (1) and (8): the Regions Map.

    For every region Ri with neighbours Rj:  □(Ri → ◯Ri ∨ ⋁ ◯Rj), and
    □ exactly-one(◯R1, …, ◯Rk).

    Fix (docs/semantics.md, fix 1): the paper writes the last conjunct as a chain of ⊻, which is
    parity (true when three regions hold at once); we state "exactly one". In the
    symbolic encoding the region is a single integer variable, so this conjunct holds by
    construction; it is kept in the specification so that printed output and every
    exporter say it.
    """
    out: list[SpecFormula] = []
    for region, neighbours in adjacency:
        targets = [region, *[n for n in neighbours if n != region]]
        body = Implies(Var(region), disj(Next(Var(t)) for t in targets))
        out.append(SpecFormula(body, (provenance[region],), f"map:{region}"))
    every = [Next(Var(region)) for region, _ in adjacency]
    out.append(SpecFormula(ExactlyOne(tuple(every)), (exactly_one,), "map:exactly-one"))
    return tuple(out)


def play_minimal(
    command: str, behavior_1: str, health: Sequence[str], provenance: Provenance
) -> tuple[tuple[SpecFormula, ...], SpecFormula]:
    """Equation (2): □(B1 ↔ (C ∧ ⋀H)) and □◇((C ∧ ⋀H) → B1).

    Returns (safety formulas, liveness formula).
    """
    return play_with_region(command, behavior_1, None, health, provenance)


def play_with_region(
    command: str,
    behavior_1: str,
    region_1: str | None,
    health: Sequence[str],
    provenance: Provenance,
    *,
    health_views: HealthViews | None = None,
) -> tuple[tuple[SpecFormula, ...], SpecFormula]:
    """Equation (3): □(B1 ↔ (C ∧ R1 ∧ ⋀H)) and □◇((C ∧ ⋀H) → B1).

    With ``region_1=None`` this is equation (2). ``health_views`` replaces the held
    health sensors (fix 8); without it the formulas are exactly these.
    """
    region = [Var(region_1)] if region_1 else []
    condition = conj([Var(command), *region, *_health(health, health_views)])
    safety = SpecFormula(
        Iff(Var(behavior_1), condition), (provenance,), f"play:{command}:{behavior_1}"
    )
    trigger = conj([Var(command), *_health(health, health_views)])
    liveness = SpecFormula(
        Implies(trigger, Var(behavior_1)), (provenance,), f"play:{command}:liveness"
    )
    return (safety,), liveness


def play_with_mission_sensor(
    command: str,
    behavior_1: str,
    region_1: str | None,
    mission: Literal,
    behavior_2: str,
    region_2: str | None,
    health: Sequence[str],
    provenance: Provenance,
    *,
    confirmed: Formula | None = None,
    health_views: HealthViews | None = None,
) -> tuple[tuple[SpecFormula, ...], SpecFormula]:
    """Equation (4), R1 and R2 each optional:

    □(B1 ↔ (C ∧ ⋀H ∧ R1 ∧ ¬M)),  □(B2 ↔ (C ∧ ⋀H ∧ R2 ∧ M)),
    □◇((C ∧ ⋀H) → (B1 ∨ B2)).

    ``confirmed`` (``confirm: k``, docs/semantics.md, fix 8) stands for M: the formula
    "M has read true for k consecutive steps" of :func:`confirmation_counter`;
    ``health_views`` replaces the held health sensors. Without them the formulas are
    exactly the paper's.
    """
    r1 = [Var(region_1)] if region_1 else []
    r2 = [Var(region_2)] if region_2 else []
    m = mission.formula() if confirmed is None else confirmed
    healthy = _health(health, health_views)
    first = conj([Var(command), *healthy, *r1, neg(m)])
    second = conj([Var(command), *healthy, *r2, m])
    safety = (
        SpecFormula(Iff(Var(behavior_1), first), (provenance,), f"play:{command}:{behavior_1}"),
        SpecFormula(Iff(Var(behavior_2), second), (provenance,), f"play:{command}:{behavior_2}"),
    )
    trigger = conj([Var(command), *healthy])
    liveness = SpecFormula(
        Implies(trigger, disj([Var(behavior_1), Var(behavior_2)])),
        (provenance,),
        f"play:{command}:liveness",
    )
    return safety, liveness


def one_play_at_a_time(
    commands: Sequence[str], provenance: dict[str, Provenance]
) -> tuple[SpecFormula, ...]:
    """Equation (5): for each command Ci, □(◯Ci → ⋀_{j≠i} ¬◯Cj) (environment safety)."""
    out: list[SpecFormula] = []
    if len(commands) < 2:
        return ()
    for ci in commands:
        others = conj(neg(Next(Var(cj))) for cj in commands if cj != ci)
        out.append(SpecFormula(Implies(Next(Var(ci)), others), (provenance[ci],), f"mutex:{ci}"))
    return tuple(out)


def initial_conditions(
    commands: Sequence[str],
    mission_sensors: Sequence[str],
    health_sensors: Sequence[str],
    behaviors: Sequence[str],
    regions: Sequence[str],
    start: str,
    provenance: Provenance,
) -> tuple[SpecFormula, SpecFormula]:
    """Equation (6): θe = ⋀¬C ∧ ⋀¬M ∧ ⋀H and θs = ⋀¬B ∧ ⋀_{R≠start} ¬R ∧ R_start.

    The paper's start region is R_o; a playbook may choose another (``start:``).
    Returns (environment initial condition, system initial condition).
    """
    env = conj(
        [
            *(neg(Var(c)) for c in commands),
            *(neg(Var(m)) for m in mission_sensors),
            *_all(health_sensors),
        ]
    )
    sys = conj(
        [
            *(neg(Var(b)) for b in behaviors),
            *(neg(Var(r)) for r in regions if r != start),
            Var(start),
        ]
    )
    return (
        SpecFormula(env, (provenance,), "init:env"),
        SpecFormula(sys, (provenance,), "init:sys"),
    )


def contingency(
    label: str,
    health_false: Sequence[str],
    health_true: Sequence[str],
    behavior: str,
    region: str | None,
    provenance: Provenance,
    *,
    triggered: bool = True,
    masked_by: Sequence[tuple[Sequence[str], Sequence[str]]] = (),
    health_views: HealthViews | None = None,
) -> tuple[SpecFormula, SpecFormula]:
    """Equation (7), the Contingency Structure (Hf, Ht, Bc, R).

    Paper (``triggered=False``):  □(Bc ↔ (R ∧ ⋀Ht))
    Triggered (default, docs/semantics.md, fix 3):  □(Bc ↔ (R ∧ ⋀¬Hf ∧ ⋀Ht))
    Both:  □◇((⋀¬Hf ∧ ⋀Ht) → Bc)

    The printed safety formula ignores the trigger {Hf}, so a healthy UAV passing R_CS
    would "refuel". Table 2 says Bc is "the behavior to perform when the listed health
    sensors fail", so by default the contingency behavior runs only while every sensor of
    Hf has failed (and every sensor of Ht holds) and the vehicle is in R.

    ``masked_by`` (docs/semantics.md, fix 7): the triggers (Hf', Ht') of the contingencies
    of higher priority. Each adds ¬T' = ¬(⋀¬Hf' ∧ ⋀Ht') to the safety condition and to the
    liveness trigger, so the template applies only while none of them is triggered; with
    none (the default) the formulas are exactly those above.

    ``health_views`` (fix 8) replaces every held health sensor, in Hf, Ht and the masks,
    by its "held healthy" formula: a held sensor counts as failed until it has read true
    for k consecutive steps.
    Returns (safety, liveness).
    """
    views = health_views
    failed = [neg(h) for h in _health(health_false, views)]
    region_part = [Var(region)] if region else []
    masks = [
        neg(conj([*(neg(h) for h in _health(hf, views)), *_health(ht, views)]))
        for hf, ht in masked_by
    ]
    condition = conj(
        region_part + (failed if triggered else []) + _health(health_true, views) + masks
    )
    safety = SpecFormula(
        Iff(Var(behavior), condition), (provenance,), f"contingency:{label}:{behavior}"
    )
    trigger = conj(failed + _health(health_true, views) + masks)
    liveness = SpecFormula(
        Implies(trigger, Var(behavior)), (provenance,), f"contingency:{label}:liveness"
    )
    return safety, liveness


def counted(counter: str, k: int) -> Formula:
    """``counter >= k``: the literal a counter counts has read true for the last k steps
    (docs/semantics.md, fix 8)."""
    return Compare(">=", IntVar(counter), IntConst(k))


def confirmation_counter(
    literal: Literal,
    counter: str,
    high: int,
    provenance: Provenance,
    *,
    held: bool = False,
) -> tuple[SpecFormula, tuple[SpecFormula, ...]]:
    """The counter of ``confirm: k`` and ``hold: k`` (docs/semantics.md, fix 8): a system
    variable c in 0..high that counts the consecutive steps the literal L has read true,
    saturating at ``high``. The system sets it from the inputs it has seen, so the
    controller computes it and the verifier checks it like every other guarantee.

    Safety (the next value from the next input):

        □(¬◯L → ◯c = 0)     □((◯L ∧ c < high) → ◯c = c + 1)     □((◯L ∧ c = high) → ◯c = high)

    Initial: (L → c = 1) ∧ (¬L → c = 0) for a confirmation (no reading before the first
    step counts), (L → c = high) ∧ (¬L → c = 0) for a hold (``held``: the sensor was
    healthy before the mission, as (6) assumes). Returns (initial, safety formulas).
    """
    c = IntVar(counter)
    c_next = IntVar(counter, primed=True)
    lit = literal.formula()
    lit_next = Next(lit)
    top = IntConst(high)
    start = high if held else 1
    label = f"{'hold' if held else 'confirm'}:{counter}"
    init = SpecFormula(
        conj(
            [
                Implies(lit, Compare("=", c, IntConst(start))),
                Implies(neg(lit), Compare("=", c, IntConst(0))),
            ]
        ),
        (provenance,),
        f"{label}:init",
    )
    safety = (
        SpecFormula(
            Implies(neg(lit_next), Compare("=", c_next, IntConst(0))),
            (provenance,),
            f"{label}:reset",
        ),
        SpecFormula(
            Implies(
                conj([lit_next, Compare("<", c, top)]),
                Compare("=", c_next, Arith("+", c, IntConst(1))),
            ),
            (provenance,),
            f"{label}:count",
        ),
        SpecFormula(
            Implies(conj([lit_next, Compare("=", c, top)]), Compare("=", c_next, top)),
            (provenance,),
            f"{label}:saturate",
        ),
    )
    return init, safety
