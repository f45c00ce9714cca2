"""A GR(1) specification compiled to BDDs: the symbolic game the solver plays on.

From a :class:`~playcall.spec.model.GR1Spec`

    (θe ∧ □ρe ∧ ⋀_i □◇J_i^e)  →  (θs ∧ □ρs ∧ ⋀_j □◇J_j^s)

the builder produces, per part, a tuple of :class:`Conjunct` (one BDD per source formula,
with its provenance), following these rules:

1. **Invariants** (LTLMoP's convention). A safety formula with no next operator at all
   (no ``Next`` node, no primed ``IntVar``) is an invariant □body. It is read as the same
   formula over next values, ◯body, in its owner's transition relation, *and* body is
   added to its owner's initial condition (so that body holds at every step, including
   the first).
2. **Domains.** An ``int``/``enum`` variable whose domain size ``n`` is not a power of two
   has bit patterns ``offset >= n``; their exclusion is added to the owner's initial
   condition (over current bits) and to the owner's safety (over next bits), as slugs does
   for integer variables.
3. **Temporal wrappers.** A top-level ``G`` around a safety body and a top-level ``G F``
   around a liveness body are stripped (the model stores bodies, but imported specs may
   keep them); any other temporal operator, and next in an initial condition, is an error.
4. An empty liveness part means one trivial goal ``true`` (□◇true), as in slugs.

Errors in formulas (unknown names, type errors ...) are collected for the whole spec and
raised together as one :class:`~playcall.errors.InputError` located at the formulas'
provenance.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal, TypeAlias

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.ltl.ast import Formula, has_next
from playcall.spec.model import GR1Spec, Part, SpecFormula, part_body
from playcall.symbolic.backend import Node
from playcall.symbolic.context import ContextOptions, SymbolicContext
from playcall.symbolic.encode import FormulaEncoder, FormulaError

__all__ = ["Conjunct", "ConjunctKind", "SymbolicGame", "build_game"]

ConjunctKind: TypeAlias = Literal["formula", "invariant", "domain", "trivial"]


@dataclass(frozen=True, slots=True, eq=False)
class Conjunct:
    """One conjunct of a part of the game, with where it came from.

    ``kind``: ``formula`` (a spec formula as written), ``invariant`` (the initial-state
    copy of an invariant safety formula), ``domain`` (a range constraint of ``variable``),
    ``trivial`` (the implicit ``true`` goal of an empty liveness part).
    """

    node: Node
    part: Part
    kind: ConjunctKind
    label: str
    source: SpecFormula | None = None
    variable: str = ""
    has_next: bool = False


@dataclass(frozen=True, slots=True, eq=False)
class SymbolicGame:
    """The compiled game. Conjunct tuples keep provenance for explanations; the node
    properties are their conjunctions."""

    spec: GR1Spec
    context: SymbolicContext
    env_init: tuple[Conjunct, ...]
    sys_init: tuple[Conjunct, ...]
    env_safety: tuple[Conjunct, ...]
    sys_safety: tuple[Conjunct, ...]
    env_liveness: tuple[Conjunct, ...]
    sys_liveness: tuple[Conjunct, ...]
    encoder: FormulaEncoder
    encode_seconds: float = 0.0
    _cache: dict[str, Node] = field(default_factory=dict, repr=False)

    def encode(self, formula: Formula, *, next: bool = False) -> Node:
        """Translate another formula in this game's context (e.g. for explanations)."""
        return self.encoder.encode(formula, next=next)

    def _conj(self, key: str, parts: tuple[Conjunct, ...]) -> Node:
        node = self._cache.get(key)
        if node is None:
            node = self.context.conj(c.node for c in parts)
            self._cache[key] = node
        return node

    @property
    def env_init_node(self) -> Node:
        """θe (with invariants and domain constraints of environment variables)."""
        return self._conj("env_init", self.env_init)

    @property
    def sys_init_node(self) -> Node:
        """θs (with invariants and domain constraints of system variables)."""
        return self._conj("sys_init", self.sys_init)

    @property
    def env_transition(self) -> Node:
        """ρe, monolithic."""
        return self._conj("env_safety", self.env_safety)

    @property
    def env_goals(self) -> tuple[Node, ...]:
        """J_i^e (at least one)."""
        return tuple(c.node for c in self.env_liveness)

    @property
    def sys_goals(self) -> tuple[Node, ...]:
        """J_j^s (at least one)."""
        return tuple(c.node for c in self.sys_liveness)

    @property
    def liveness_has_next(self) -> bool:
        """Whether some liveness formula mentions next values (then the solver uses the
        combined single-cpre form, see :mod:`playcall.synthesis.gr1`)."""
        return any(c.has_next for c in (*self.env_liveness, *self.sys_liveness))


def _location(spec: GR1Spec, sf: SpecFormula, part: Part) -> SourceLocation:
    for prov in sf.provenance:
        if prov.location is not None:
            return prov.location
    return SourceLocation(spec.source or spec.name, field=sf.label or part)


def build_game(
    spec: GR1Spec,
    options: ContextOptions | None = None,
    *,
    context: SymbolicContext | None = None,
) -> SymbolicGame:
    """Compile ``spec`` into a :class:`SymbolicGame` (in a fresh context unless one is
    given). Raises :class:`~playcall.errors.InputError` for untranslatable formulas."""
    start = time.perf_counter()
    ctx = context if context is not None else SymbolicContext(spec.variables, options)
    encoder = FormulaEncoder(ctx)
    parts: dict[Part, list[Conjunct]] = {
        "env_init": [],
        "env_safety": [],
        "env_liveness": [],
        "sys_init": [],
        "sys_safety": [],
        "sys_liveness": [],
    }
    diagnostics: list[Diagnostic] = []
    for part, formulas in spec.parts():
        owner = part.split("_")[0]
        for sf in formulas:
            label = sf.label
            body = part_body(sf.formula, part)
            try:
                nxt = has_next(body)
                if part.endswith("init"):
                    if nxt:
                        raise FormulaError(
                            "next operator in an initial condition",
                            fix="initial conditions are state formulas; drop X / primes",
                            code="next-in-init",
                        )
                    parts[part].append(Conjunct(encoder.encode(body), part, "formula", label, sf))
                elif part.endswith("safety"):
                    if nxt:
                        parts[part].append(
                            Conjunct(encoder.encode(body), part, "formula", label, sf, "", True)
                        )
                    else:
                        init_part: Part = "env_init" if owner == "env" else "sys_init"
                        parts[part].append(
                            Conjunct(
                                encoder.encode(body, next=True),
                                part,
                                "formula",
                                label,
                                sf,
                                "",
                                True,
                            )
                        )
                        parts[init_part].append(
                            Conjunct(encoder.encode(body), init_part, "invariant", label, sf)
                        )
                else:
                    parts[part].append(
                        Conjunct(encoder.encode(body), part, "formula", label, sf, "", nxt)
                    )
            except FormulaError as exc:
                diagnostics.append(
                    Diagnostic(_location(spec, sf, part), exc.message, exc.fix, exc.code)
                )
            except RecursionError:
                diagnostics.append(
                    Diagnostic(
                        _location(spec, sf, part),
                        "formula nested too deeply to translate",
                        "split it into several formulas",
                        "formula-too-deep",
                    )
                )
    if diagnostics:
        raise InputError(diagnostics)
    for var in spec.variables:
        if var.kind == "bool":
            continue
        enc = ctx.encoding(var.name)
        if enc.size == 1 << enc.width:
            continue
        init_part = "env_init" if var.owner == "env" else "sys_init"
        safety_part: Part = "env_safety" if var.owner == "env" else "sys_safety"
        label = f"domain:{var.name}"
        parts[init_part].append(
            Conjunct(ctx.range_constraint(var.name), init_part, "domain", label, None, var.name)
        )
        parts[safety_part].append(
            Conjunct(
                ctx.range_constraint(var.name, next=True),
                safety_part,
                "domain",
                label,
                None,
                var.name,
                True,
            )
        )
    for live in ("env_liveness", "sys_liveness"):
        live_part: Part = "env_liveness" if live == "env_liveness" else "sys_liveness"
        if not parts[live_part]:
            parts[live_part].append(Conjunct(ctx.true, live_part, "trivial", "true"))
    encoder.clear_cache()
    return SymbolicGame(
        spec=spec,
        context=ctx,
        env_init=tuple(parts["env_init"]),
        sys_init=tuple(parts["sys_init"]),
        env_safety=tuple(parts["env_safety"]),
        sys_safety=tuple(parts["sys_safety"]),
        env_liveness=tuple(parts["env_liveness"]),
        sys_liveness=tuple(parts["sys_liveness"]),
        encoder=encoder,
        encode_seconds=time.perf_counter() - start,
    )
