"""User assumptions and guarantees: parse, resolve names, check the GR(1) shape.

A user formula is a conjunction of parts, each of one of the three GR(1) shapes

* an initial condition: no temporal operator at all (no X, G or F);
* a safety formula ``G φ``: φ has no G or F and at most one level of X;
* a liveness formula ``G F φ``: φ has no temporal operator (no X either).

``G`` distributes over a conjunction, so ``G (a & F b)`` is not accepted but
``G (φ & F ψ)`` with φ, ψ plain is read as ``G φ & G F ψ``, exactly as
:func:`playcall.spec.compiler.split_user_formula` splits it.

An assumption is a statement about the environment: its initial part may mention only
environment propositions (commands and sensors), and its safety part may mention the
*next* value only of environment propositions (it may read the current value of system
propositions). Its liveness part may mention anything.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal, TypeAlias

from yaml.nodes import ScalarNode

from playcall.errors import Diagnostic, SourceLocation
from playcall.ltl.ast import (
    Always,
    And,
    Compare,
    Eventually,
    Formula,
    Next,
    Var,
    atoms,
    walk,
)
from playcall.ltl.parser import FormulaSyntaxError, parse
from playcall.ltl.printers import to_ascii
from playcall.playbook.yamlsrc import ScalarPositions

Role: TypeAlias = Literal["assumption", "guarantee"]
PartKind: TypeAlias = Literal["init", "safety", "liveness"]

ENVIRONMENT_KINDS = frozenset({"play command", "mission sensor", "health sensor"})

_GR1_FIX = (
    "GR(1) formulas are conjunctions of: an initial condition (no X, G or F), "
    "G (φ) with φ over current and X-next values, and G F (φ) with φ over current values"
)


@dataclass(frozen=True, slots=True)
class Vocabulary:
    """The propositions a formula may use: name → what it is ("region", "behavior",
    "mission sensor", "health sensor", "play command", "idle behavior")."""

    kinds: Mapping[str, str]
    notes: Mapping[str, str]  # names that are not propositions, with an explanation

    def is_environment(self, name: str) -> bool:
        return self.kinds.get(name) in ENVIRONMENT_KINDS


@dataclass(frozen=True, slots=True)
class Checked:
    formula: Formula | None
    diagnostics: tuple[Diagnostic, ...]


def _show(formula: Formula) -> str:
    text = to_ascii(formula)
    return text if len(text) <= 60 else text[:57] + "..."


def _temporal(formula: Formula) -> bool:
    return any(isinstance(n, Always | Eventually) for n in walk(formula))


def _next_depth(formula: Formula) -> int:
    if isinstance(formula, Next):
        return 1 + _next_depth(formula.arg)
    if isinstance(formula, Compare):
        return 1 if any(primed for _, primed in atoms(formula)) else 0
    return max((_next_depth(c) for c in formula.children()), default=0)


@dataclass(frozen=True, slots=True)
class _Problem:
    message: str
    fix: str


def split_parts(formula: Formula) -> tuple[list[tuple[PartKind, Formula]], list[_Problem]]:
    """The GR(1) parts of ``formula`` and the problems of the parts that are not."""
    parts: list[tuple[PartKind, Formula]] = []
    problems: list[_Problem] = []

    def top(f: Formula) -> None:
        if isinstance(f, And):
            for arg in f.args:
                top(arg)
        elif isinstance(f, Always):
            always(f.arg, f)
        elif not _temporal(f):
            if _next_depth(f) > 0:
                problems.append(
                    _Problem(
                        f"'{_show(f)}' uses X outside G: an initial condition cannot speak "
                        "of the next step",
                        "write G (...) around it for a property of every step, or drop the X "
                        "for a condition on the first state",
                    )
                )
            else:
                parts.append(("init", f))
        elif isinstance(f, Eventually) and isinstance(f.arg, Always):
            problems.append(
                _Problem(
                    f"'{_show(f)}' (F G, persistence) is not a GR(1) formula",
                    "GR(1) cannot say 'eventually always'; use G F (...) (infinitely often) "
                    "or G (...) (always) instead",
                )
            )
        elif isinstance(f, Eventually):
            problems.append(
                _Problem(
                    f"'{_show(f)}' (F outside G) is not a GR(1) formula",
                    f"write G F ({_show(f.arg)}) to require it infinitely often; "
                    "a one-time goal is not expressible in GR(1) without helper variables",
                )
            )
        else:
            problems.append(
                _Problem(
                    f"'{_show(f)}' has a temporal operator under !, |, -> or <-> or "
                    "inside X: not a GR(1) formula",
                    "put G or G F outermost in each conjunct; " + _GR1_FIX,
                )
            )

    def always(body: Formula, whole: Formula) -> None:
        if isinstance(body, Eventually):
            liveness(body.arg, whole)
        elif isinstance(body, And) and _temporal(body):
            for arg in body.args:
                always(arg, Always(arg))
        elif isinstance(body, Always):
            problems.append(
                _Problem(
                    f"'{_show(whole)}': G directly under G is not GR(1)",
                    f"write G ({_show(body.arg)}) once (G G φ means G φ)",
                )
            )
        elif not _temporal(body):
            if _next_depth(body) > 1:
                problems.append(
                    _Problem(
                        f"'{_show(whole)}' nests X: a GR(1) safety formula relates only the "
                        "current and the next step",
                        "use at most one X on each proposition (X X a is two steps ahead)",
                    )
                )
            else:
                parts.append(("safety", body))
        else:
            problems.append(
                _Problem(
                    f"'{_show(whole)}' nests a temporal operator inside G: not a GR(1) "
                    "formula (for example G (a -> F b), a response property)",
                    "GR(1) has G (φ) with φ over current and X-next values and G F (φ) with φ "
                    "over current values; for a response write G F (...) of the goal, e.g. "
                    "G F (!a | b), or state it as a play",
                )
            )

    def liveness(body: Formula, whole: Formula) -> None:
        if _temporal(body):
            problems.append(
                _Problem(
                    f"'{_show(whole)}' nests a temporal operator inside G F: not GR(1)",
                    "the body of G F (...) must be a plain condition on the current state",
                )
            )
        elif _next_depth(body) > 0:
            problems.append(
                _Problem(
                    f"'{_show(whole)}' uses X inside G F: a GR(1) liveness condition speaks "
                    "of the current state only",
                    "drop the X: G F φ already means 'φ holds again and again'",
                )
            )
        else:
            parts.append(("liveness", body))

    top(formula)
    return parts, problems


def _var_names(formula: Formula) -> list[str]:
    seen: dict[str, None] = {}
    for node in walk(formula):
        if isinstance(node, Var):
            seen.setdefault(node.name, None)
    return list(seen)


def _find(text: str, name: str) -> int:
    match = re.search(rf"(?<![A-Za-z0-9_.]){re.escape(name)}(?![A-Za-z0-9_.])", text)
    return match.start() if match else 0


def check_formula(
    node: ScalarNode,
    yaml_text: str,
    source: str,
    path: str,
    role: Role,
    label: str,
    vocabulary: Vocabulary,
) -> Checked:
    """Parse and check one user formula written as the YAML scalar ``node``."""
    text = str(node.value)
    positions = ScalarPositions(node, yaml_text)
    diags: list[Diagnostic] = []

    def at_index(index: int) -> SourceLocation:
        line, column = positions.at_index(index)
        return SourceLocation(source, line, column, path)

    def error(index: int, code: str, message: str, fix: str) -> None:
        diags.append(Diagnostic(at_index(index), message, fix, code))

    try:
        formula = parse(text, source=source)
    except FormulaSyntaxError as exc:
        line, column = positions.at_line_column(exc.location.line, exc.location.column)
        diags.append(
            Diagnostic(
                SourceLocation(source, line, column, path),
                f"{label} does not parse: {exc.message}",
                exc.fix,
                "formula-syntax",
            )
        )
        return Checked(None, tuple(diags))

    region = next((n for n, kind in vocabulary.kinds.items() if kind == "region"), "")
    for cmp in (n for n in walk(formula) if isinstance(n, Compare)):
        first = next(iter(sorted(atoms(cmp))), ("", False))[0]
        error(
            _find(text, first) if first else 0,
            "formula-comparison",
            f"{label} uses a comparison ('{_show(cmp)}'), but a playbook has no integer variables",
            "write propositions: a region's name"
            + (f" ({region})" if region else "")
            + " holds when the vehicle is in it, a behavior's name while it is performed",
        )

    known: set[str] = set()
    for name in _var_names(formula):
        if name in vocabulary.kinds:
            known.add(name)
            continue
        note = vocabulary.notes.get(name)
        close = difflib.get_close_matches(name, list(vocabulary.kinds), n=1)
        if note:
            message = f"'{name}' in {label} is not a proposition: {note}"
        else:
            message = f"unknown proposition '{name}' in {label}"
            if close:
                message += f"; did you mean '{close[0]}'?"
        fix = (
            f"write '{close[0]}'"
            if close and not note
            else "use a region, behavior, sensor or play command of this playbook"
        )
        fix += " (propositions: " + ", ".join(vocabulary.kinds) + ")"
        error(_find(text, name), "formula-unknown-name", message, fix)

    parts, problems = split_parts(formula)
    for problem in problems:
        error(0, "formula-not-gr1", f"{label}: {problem.message}", problem.fix)

    if role == "assumption":
        _check_environment(parts, known, vocabulary, label, text, error)
    return Checked(formula if not diags else None, tuple(diags))


def _check_environment(
    parts: list[tuple[PartKind, Formula]],
    known: set[str],
    vocabulary: Vocabulary,
    label: str,
    text: str,
    error: Callable[[int, str, str, str], None],
) -> None:
    reported: set[tuple[str, bool]] = set()
    for kind, body in parts:
        if kind == "liveness":
            continue
        for name, primed in sorted(atoms(body)):
            if name not in known or vocabulary.is_environment(name):
                continue
            what = vocabulary.kinds[name]
            if kind == "init" and (name, False) not in reported:
                reported.add((name, False))
                error(
                    _find(text, name),
                    "formula-env-uses-system",
                    f"the initial condition of {label} mentions '{name}', a {what} (a system "
                    "proposition): an assumption may constrain only the environment",
                    "mention only play commands and sensors in an assumption's initial "
                    "condition, or move the formula to guarantees",
                )
            elif kind == "safety" and primed and (name, True) not in reported:
                reported.add((name, True))
                error(
                    _find(text, name),
                    "formula-env-uses-system",
                    f"{label} constrains the next value of '{name}' (X {name}), a {what}: "
                    "the environment cannot decide the vehicle's next step; guarantee-only "
                    "propositions may appear in an assumption only without X",
                    f"use the current value of {name} (drop the X), or move the formula to "
                    "guarantees",
                )
