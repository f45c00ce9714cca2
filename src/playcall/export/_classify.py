"""Classifying a spec's formulas for export, and the checks every target shares.

Classification (:func:`classify`) follows the GR1Spec conventions of
:mod:`playcall.spec.model` and the game builder (:mod:`playcall.symbolic.game`):

* ``init`` -- a formula of ``env_init`` / ``sys_init``;
* ``transition`` -- a safety body that mentions a next value;
* ``invariant`` -- a safety body without next values: it holds at every state, the
  initial one included, so targets write ◯body as a transition constraint *and* body as
  an initial condition of the same owner;
* ``pre_state`` -- a safety body built by
  :func:`playcall.export.slugs_import.pre_state` (slugs' TRANS line without primes): the
  body constrains the source state of every transition and is exported without the marker;
* ``liveness`` -- a body J of □◇J.

A top-level ``G`` around a safety body and ``G F`` around a liveness body are stripped, as
the game builder does; any other temporal operator cannot be exported.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.export.slugs_import import strip_pre_state
from playcall.ltl.ast import (
    Always,
    Arith,
    Compare,
    Eventually,
    Formula,
    IntVar,
    Next,
    Term,
    atoms,
    has_next,
    walk,
)
from playcall.spec.model import GR1Spec, Part, SpecFormula, part_body

__all__ = [
    "ExportError",
    "Item",
    "ItemKind",
    "check_slugs_rules",
    "classify",
    "diagnostic",
    "location",
    "owner_of",
]

ItemKind: TypeAlias = Literal["init", "transition", "invariant", "pre_state", "liveness"]


class ExportError(Exception):
    """A formula the target cannot express (turned into a Diagnostic at its provenance)."""

    def __init__(self, message: str, fix: str = "", code: str = "export-unsupported") -> None:
        super().__init__(message)
        self.message = message
        self.fix = fix
        self.code = code


@dataclass(frozen=True, slots=True)
class Item:
    """One formula of the spec, classified; ``body`` has no temporal wrapper and no
    pre-state marker."""

    part: Part
    kind: ItemKind
    body: Formula
    source: SpecFormula

    @property
    def owner(self) -> Literal["env", "sys"]:
        return "env" if self.part.startswith("env") else "sys"

    @property
    def label(self) -> str:
        return self.source.label


def location(spec: GR1Spec, sf: SpecFormula, part: str) -> SourceLocation:
    for prov in sf.provenance:
        if prov.location is not None:
            return prov.location
    return SourceLocation(spec.source or spec.name, field=sf.label or part)


def diagnostic(spec: GR1Spec, item: Item, err: ExportError, target: str) -> Diagnostic:
    where = item.label or item.part
    return Diagnostic(
        location(spec, item.source, item.part),
        f"{target} cannot express {where}: {err.message}",
        err.fix,
        err.code,
    )


def classify(spec: GR1Spec, target: str) -> list[Item]:
    """Every formula of ``spec`` as an :class:`Item`, in part order. Raises
    :class:`InputError` for formulas outside GR(1) (nested temporal operators, next
    values in initial conditions, nested next operators)."""
    items: list[Item] = []
    problems: list[Diagnostic] = []
    for part, formulas in spec.parts():
        for sf in formulas:
            body = part_body(sf.formula, part)
            kind: ItemKind
            if part.endswith("init"):
                kind = "init"
            elif part.endswith("liveness"):
                kind = "liveness"
            else:
                inner, marked = strip_pre_state(body)
                if marked:
                    body, kind = inner, "pre_state"
                else:
                    kind = "transition" if has_next(body) else "invariant"
            item = Item(part, kind, body, sf)
            try:
                _check_shape(item)
            except ExportError as err:
                problems.append(diagnostic(spec, item, err, target))
                continue
            items.append(item)
    if problems:
        raise InputError(problems)
    return items


def _check_shape(item: Item) -> None:
    for node in walk(item.body):
        if isinstance(node, Always | Eventually):
            raise ExportError(
                "a temporal operator inside a GR(1) body",
                "write safety formulas as G (φ with X) and liveness as G F (φ)",
                "export-not-gr1",
            )
    if item.kind == "init" and has_next(item.body):
        raise ExportError(
            "a next value in an initial condition", "drop the X / primes", "export-not-gr1"
        )
    _check_nested_next(item.body, False)


def _check_nested_next(f: Formula, under: bool) -> None:
    if isinstance(f, Next):
        if under:
            raise ExportError(
                "a next operator inside a next operator",
                "GR(1) relates only the current and the next state",
                "export-not-gr1",
            )
        _check_nested_next(f.arg, True)
        return
    if isinstance(f, Compare):
        if under and any(primed for t in (f.left, f.right) for primed in _primes(t)):
            raise ExportError(
                "a primed variable inside a next operator",
                "write either X(x = 1) or x' = 1",
                "export-not-gr1",
            )
        return
    for child in f.children():
        _check_nested_next(child, under)


def _primes(t: Term) -> Iterator[bool]:
    if isinstance(t, IntVar):
        yield t.primed
    elif isinstance(t, Arith):
        yield from _primes(t.left)
        yield from _primes(t.right)


def owner_of(spec: GR1Spec, name: str) -> Literal["env", "sys"] | None:
    """The owner of a variable or of the enum variable a value name belongs to."""
    for var in spec.variables:
        if var.name == name:
            return var.owner
    found = spec.enum_value(name)
    return found[0].owner if found is not None else None


def check_slugs_rules(
    spec: GR1Spec,
    items: Sequence[Item],
    target: str,
    *,
    liveness_next_outputs: bool = False,
) -> None:
    """The variable-use rules every target shares with slugs (``[ENV_INIT]`` over inputs
    only, environment safety never over next outputs, environment invariants over inputs
    only). Environment liveness over next outputs (a goal on the step, which slugs reads
    and solves) is accepted with ``liveness_next_outputs`` (the slugs targets) and refused
    otherwise. Raises :class:`InputError`."""
    problems: list[Diagnostic] = []
    for item in items:
        try:
            _check_uses(spec, item, liveness_next_outputs)
        except ExportError as err:
            problems.append(diagnostic(spec, item, err, target))
    if problems:
        raise InputError(problems)


def _check_uses(spec: GR1Spec, item: Item, liveness_next_outputs: bool) -> None:
    if item.owner == "sys" or (item.kind == "liveness" and liveness_next_outputs):
        return
    for name, primed in sorted(atoms(item.body)):
        if owner_of(spec, name) != "sys":
            continue
        if item.kind == "init":
            raise ExportError(
                f"the environment's initial condition mentions the output {name!r}",
                "an assumption's initial condition may mention inputs only",
                "export-env-uses-output",
            )
        if item.kind == "invariant":
            raise ExportError(
                f"the assumption has no next operator and mentions the output {name!r}: as "
                "an invariant it would constrain the next output and the initial output",
                "add X to the input side of the assumption, or move it to the guarantees",
                "export-env-uses-output",
            )
        if primed:
            raise ExportError(
                f"the assumption mentions the next value of the output {name!r}",
                "the environment moves before the system; use the current value",
                "export-env-uses-output",
            )
