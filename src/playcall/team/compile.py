"""Team constraints → GR(1) formulas over qualified names, with provenance.

Each constraint compiles to formulas of the parts of a GR(1) specification, every one
tagged ``Provenance("team", NAME, location=<its fleet-file entry>)``, so that
:mod:`playcall.verify.explain` names the constraint in an unrealizable core. The formulas
speak of qualified names only (``uav-1.R_CS``: the region value ``R_CS`` of uav-1's
region variable, ``uav-1.TrackTargetBC``: uav-1's command), so they are the same in the
joint product and in any later mode that splits them between the vehicles (the
assume-guarantee contracts of docs/team.md, "Modes").

The formulas (docs/team.md, "Constraints", states them in words):

* ``at_most {count: k, in: R}`` over vehicles V: the invariant "no k+1 of V in R",
  ``⋀_{S ⊆ V, |S| = k+1} ¬⋀_{v ∈ S} v.R`` (k = 0: ``⋀_v ¬v.R``).
* ``coverage {region: R, while: P, count: k}`` over V: with ``called = ⋀_{v ∈ V} v.P``
  and ``covered = ⋁_{S ⊆ V, |S| = k} ⋀_{v ∈ S} v.R``, the safety
  ``□((called ∧ covered ∧ ◯called) → ◯covered)`` (coverage, once reached, is kept while
  the call lasts) and the liveness ``□◇(called → covered)`` (it is reached again and
  again): a call that lasts forever is covered from some step on, at every step.
* ``separation {not_same_region: [R...]}`` over V: the invariant
  ``⋀_R ⋀_{a ≠ b ∈ V} ¬(a.R ∧ b.R)``.
* ``guarantee`` / ``assumption``: the formula split into its GR(1) parts
  (:func:`playcall.spec.compiler.split_user_formula`), as the system's or the
  environment's.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from playcall.ltl.ast import Formula, Implies, Next, Var, conj, disj, neg
from playcall.spec.compiler import split_user_formula
from playcall.spec.model import Part, Provenance, SpecFormula
from playcall.team.model import AtMost, Coverage, Separation, TeamConstraint, TeamFormula, qualify

__all__ = ["CompiledConstraint", "at_least", "compile_constraint", "provenance"]


@dataclass(frozen=True, slots=True)
class CompiledConstraint:
    """The formulas of one constraint, each with the part of the spec it belongs to."""

    constraint: TeamConstraint
    formulas: tuple[tuple[Part, SpecFormula], ...]


def provenance(constraint: TeamConstraint) -> Provenance:
    """``team NAME @ fleet.yaml:LINE:COL``, the constraint's summary as detail."""
    return Provenance("team", constraint.name, "", constraint.location, constraint.summary())


def _in(vehicle: str, region: str) -> Formula:
    return Var(qualify(vehicle, region))


def at_least(count: int, vehicles: tuple[str, ...], region: str) -> Formula:
    """At least ``count`` of ``vehicles`` are in ``region`` (a disjunction over the sets
    of ``count`` vehicles; true for 0)."""
    if count <= 0:
        return conj(())
    return disj(
        conj(_in(v, region) for v in group) for group in itertools.combinations(vehicles, count)
    )


def compile_constraint(constraint: TeamConstraint) -> CompiledConstraint:
    """The formulas of ``constraint`` (see the module docstring)."""
    prov = (provenance(constraint),)
    label = f"team:{constraint.name}"
    out: list[tuple[Part, SpecFormula]] = []
    if isinstance(constraint, AtMost):
        groups = itertools.combinations(constraint.vehicles, constraint.count + 1)
        body = conj(neg(conj(_in(v, constraint.region) for v in group)) for group in groups)
        out.append(("sys_safety", SpecFormula(body, prov, label)))
    elif isinstance(constraint, Coverage):
        called = conj(Var(qualify(v, constraint.play)) for v in constraint.vehicles)
        covered = at_least(constraint.count, constraint.vehicles, constraint.region)
        hold = Implies(conj([called, covered, Next(called)]), Next(covered))
        out.append(("sys_safety", SpecFormula(hold, prov, f"{label}:hold")))
        out.append(("sys_liveness", SpecFormula(Implies(called, covered), prov, f"{label}:reach")))
    elif isinstance(constraint, Separation):
        body = conj(
            neg(conj([_in(a, region), _in(b, region)]))
            for region in constraint.regions
            for a, b in itertools.combinations(constraint.vehicles, 2)
        )
        out.append(("sys_safety", SpecFormula(body, prov, label)))
    else:
        assert isinstance(constraint, TeamFormula)
        owner = "sys" if constraint.role == "guarantee" else "env"
        for index, (part, body) in enumerate(split_user_formula(constraint.formula)):
            target: Part = f"{owner}_{part}"  # type: ignore[assignment]
            out.append((target, SpecFormula(body, prov, f"{label}:{part}:{index + 1}")))
    return CompiledConstraint(constraint, tuple(out))
