"""Solve a GR1Spec with omega (``omega.games.gr1``), the reference GR(1) solver.

The translation keeps playcall's (and slugs') game exactly:

* Mealy steps, environment first: ``aut.moore = False``, ``aut.plus_one = False``, so the
  controllable predecessor is ∀x'. ρe → ∃y'. ρs ∧ Z' (omega's ``fixpoint.step``);
* initial states as slugs: ``aut.qinit = "\\A \\E"``: ∀x. θe → ∃y. θs ∧ Z;
* a safety body with a next value is a transition constraint; a body without one is a
  GR1Spec *invariant*: its primed copy joins the owner's action and the body joins the
  owner's initial condition (``spec/model.py`` conventions);
* integer and enumeration variables get their range in the owner's initial condition and,
  primed, in its action (what slugs' "variable limits" do);
* GR(1) as a Streett(1) game: ``win['[]<>']`` are the system goals (``TRUE`` if none) and
  ``win['<>[]']`` the complements of the environment goals (``FALSE`` if none).

Variables are renamed ``v0, v1, ...`` in omega (imported names such as ``x@0.0.7`` or
``start`` are not all valid or free identifiers there). A boolean used as a 0/1 integer
term (``x + b > 1``, which the random specs of tests/support/randspec.py write) is
``(IF b THEN 1 ELSE 0)``, and an enumeration value named in a term is its index. (omega
0.4.0's lexer has the token *names* of ``>`` and ``>=`` swapped, but not their meaning:
both parse as written.)

This is the one bridge to omega: the benchmarks' engine table and the differential tests
(tests/test_synthesis_differential.py, through tests/support/omega_bridge.py) use it.
"""

from __future__ import annotations

import contextlib
import io
import time
from dataclasses import dataclass
from typing import Any

from playcall.ltl.ast import (
    Always,
    And,
    Arith,
    Compare,
    Const,
    Eventually,
    ExactlyOne,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Term,
    Var,
    has_next,
)
from playcall.spec.model import GR1Spec

__all__ = [
    "OmegaResult",
    "build_automaton",
    "omega_realizable",
    "solve_with_omega",
    "to_omega_expr",
]


class _Renderer:
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.ids = {v.name: f"v{i}" for i, v in enumerate(spec.variables)}
        self.kinds = {v.name: v.kind for v in spec.variables}

    def formula(self, f: Formula, primed: bool = False) -> str:
        p = "'" if primed else ""
        if isinstance(f, Const):
            return "TRUE" if f.value else "FALSE"
        if isinstance(f, Var):
            if f.name in self.ids:
                if self.kinds[f.name] != "bool":
                    raise ValueError(f"integer variable {f.name!r} used as a proposition")
                return self.ids[f.name] + p
            found = self.spec.enum_value(f.name)
            if found is None:
                raise ValueError(f"unknown proposition {f.name!r}")
            var, index = found
            return f"({self.ids[var.name]}{p} = {index})"
        if isinstance(f, Not):
            return f"(~ {self.formula(f.arg, primed)})"
        if isinstance(f, And | Or):
            op = r" /\ " if isinstance(f, And) else r" \/ "
            return "(" + op.join(self.formula(a, primed) for a in f.args) + ")"
        if isinstance(f, Implies):
            return f"({self.formula(f.left, primed)} => {self.formula(f.right, primed)})"
        if isinstance(f, Iff):
            return f"({self.formula(f.left, primed)} <=> {self.formula(f.right, primed)})"
        if isinstance(f, ExactlyOne):
            whole = self.whole_enum(f.args)
            if whole is not None:  # exactly one value of one enumeration: its range
                name, var_primed, high = whole
                ident = self.ids[name] + ("'" if (primed or var_primed) else "")
                return rf"((0 <= {ident}) /\ ({ident} <= {high}))"
            args = [self.formula(a, primed) for a in f.args]
            options = []
            for i, arg in enumerate(args):
                others = [f"(~ {o})" for j, o in enumerate(args) if j != i]
                options.append("(" + r" /\ ".join([arg, *others]) + ")")
            return "(" + r" \/ ".join(options) + ")"
        if isinstance(f, Next):
            if primed:
                raise ValueError("nested next operators are not supported")
            return self.formula(f.arg, True)
        if isinstance(f, Compare):
            op = "!=" if f.op == "!=" else f.op
            return f"({self.term(f.left, primed)} {op} {self.term(f.right, primed)})"
        if isinstance(f, Always | Eventually):
            raise ValueError("temporal operators do not belong in GR1Spec bodies")
        raise ValueError(f"unsupported formula node {type(f).__name__}")

    def whole_enum(self, args: tuple[Formula, ...]) -> tuple[str, bool, int] | None:
        """If ``args`` are all the values of one enumeration (all current or all next),
        its name, whether primed, and its highest index."""
        seen: set[int] = set()
        owner: tuple[str, bool] | None = None
        for arg in args:
            is_next = isinstance(arg, Next)
            atom = arg.arg if isinstance(arg, Next) else arg
            if not isinstance(atom, Var) or atom.name in self.ids:
                return None
            found = self.spec.enum_value(atom.name)
            if found is None:
                return None
            key = (found[0].name, is_next)
            if owner is not None and key != owner:
                return None
            owner = key
            seen.add(found[1])
        if owner is None:
            return None
        var = self.spec.variable(owner[0])
        if seen != set(range(var.domain_size)):
            return None
        return owner[0], owner[1], var.high

    def term(self, t: Term, primed: bool) -> str:
        if isinstance(t, IntConst):
            return str(t.value) if t.value >= 0 else f"(0 - {-t.value})"
        if isinstance(t, IntVar):
            if t.name not in self.ids:
                found = self.spec.enum_value(t.name)
                if found is None:
                    raise ValueError(f"unknown name {t.name!r} in an integer term")
                return str(found[1])
            name = self.ids[t.name] + ("'" if (t.primed or primed) else "")
            return f"(IF {name} THEN 1 ELSE 0)" if self.kinds[t.name] == "bool" else name
        if isinstance(t, Arith):
            return f"({self.term(t.left, primed)} {t.op} {self.term(t.right, primed)})"
        raise ValueError(f"unsupported term {t!r}")


class _Translator:
    """GR1Spec formula → BDD of ``aut``: the boolean structure is combined with BDD
    operations (omega's parser recurses on long expressions), atoms go through
    ``aut.add_expr``."""

    def __init__(self, renderer: _Renderer, aut: Any) -> None:
        self.r = renderer
        self.aut = aut
        self.atoms: dict[str, Any] = {}

    def atom(self, text: str) -> Any:
        found = self.atoms.get(text)
        if found is None:
            found = self.aut.add_expr(text)
            self.atoms[text] = found
        return found

    def bdd(self, f: Formula, primed: bool = False) -> Any:
        aut = self.aut
        if isinstance(f, Const):
            return aut.true if f.value else aut.false
        if isinstance(f, Var | Compare):
            return self.atom(self.r.formula(f, primed))
        if isinstance(f, Not):
            return ~self.bdd(f.arg, primed)
        if isinstance(f, And):
            result = aut.true
            for arg in f.args:
                result &= self.bdd(arg, primed)
            return result
        if isinstance(f, Or):
            result = aut.false
            for arg in f.args:
                result |= self.bdd(arg, primed)
            return result
        if isinstance(f, Implies):
            return ~self.bdd(f.left, primed) | self.bdd(f.right, primed)
        if isinstance(f, Iff):
            return self.bdd(f.left, primed).equiv(self.bdd(f.right, primed))
        if isinstance(f, ExactlyOne):
            if self.r.whole_enum(f.args) is not None:
                return self.atom(self.r.formula(f, primed))
            args = [self.bdd(a, primed) for a in f.args]
            result = aut.false
            for i, arg in enumerate(args):
                term = arg
                for j, other in enumerate(args):
                    if j != i:
                        term &= ~other
                result |= term
            return result
        if isinstance(f, Next):
            if primed:
                raise ValueError("nested next operators are not supported")
            return self.bdd(f.arg, True)
        if isinstance(f, Always | Eventually):
            raise ValueError("temporal operators do not belong in GR1Spec bodies")
        raise ValueError(f"unsupported formula node {type(f).__name__}")


def to_omega_expr(spec: GR1Spec, formula: Formula) -> str:
    """The formula in omega's syntax (variables renamed as in :func:`build_automaton`)."""
    return _Renderer(spec).formula(formula)


def build_automaton(spec: GR1Spec) -> Any:
    """An ``omega.symbolic.temporal.Automaton`` for the spec, ready for
    ``omega.games.gr1.solve_streett_game``."""
    from omega.symbolic import temporal as trl

    r = _Renderer(spec)
    aut = trl.Automaton()
    decls: dict[str, Any] = {}
    for var in spec.variables:
        decls[r.ids[var.name]] = "bool" if var.kind == "bool" else (var.low, var.high)
    if decls:
        aut.declare_variables(**decls)
    aut.varlist = {
        "env": [r.ids[v.name] for v in spec.inputs],
        "sys": [r.ids[v.name] for v in spec.outputs],
    }
    aut.prime_varlists()
    t = _Translator(r, aut)
    init = {"env": aut.true, "sys": aut.true}
    action = {"env": aut.true, "sys": aut.true}
    for var in spec.variables:
        if var.kind == "bool":
            continue
        owner, name = var.owner, r.ids[var.name]
        init[owner] &= aut.add_expr(rf"({var.low} <= {name}) /\ ({name} <= {var.high})")
        action[owner] &= aut.add_expr(rf"({var.low} <= {name}') /\ ({name}' <= {var.high})")
    for item in spec.env_init:
        init["env"] &= t.bdd(item.formula)
    for item in spec.sys_init:
        init["sys"] &= t.bdd(item.formula)
    for owner, items in (("env", spec.env_safety), ("sys", spec.sys_safety)):
        for item in items:
            if has_next(item.formula):
                action[owner] &= t.bdd(item.formula)
            else:  # an invariant: ◯body in the action, body initially
                action[owner] &= t.bdd(item.formula, primed=True)
                init[owner] &= t.bdd(item.formula)
    aut.init["env"] = init["env"]
    aut.init["sys"] = init["sys"]
    aut.action["env"] = action["env"]
    aut.action["sys"] = action["sys"]
    for items in (spec.env_liveness, spec.sys_liveness):
        for item in items:
            if has_next(item.formula):
                raise ValueError("omega's GR(1) solver needs liveness goals over current values")
    holds = [~t.bdd(item.formula) for item in spec.env_liveness]
    goals = [t.bdd(item.formula) for item in spec.sys_liveness]
    aut.win["<>[]"] = holds or [aut.false]
    aut.win["[]<>"] = goals or [aut.true]
    aut.qinit = r"\A \E"
    aut.moore = False
    aut.plus_one = False
    return aut


@dataclass(frozen=True, slots=True)
class OmegaResult:
    realizable: bool
    build_s: float  # GR1Spec → BDDs
    solve_s: float  # the Streett(1) fixpoint and the initial-condition check
    transducer_s: float | None  # strategy construction (None when unrealizable or skipped)
    bdd_nodes: int  # live nodes of the manager at the end


def solve_with_omega(spec: GR1Spec, *, transducer: bool = True) -> OmegaResult:
    """Decide realizability with omega and, if realizable, build its transducer."""
    from omega.games import gr1

    t0 = time.perf_counter()
    aut = build_automaton(spec)
    t1 = time.perf_counter()
    z, yij, xijk = gr1.solve_streett_game(aut)
    with contextlib.redirect_stdout(io.StringIO()):  # omega prints why when unrealizable
        realizable = bool(gr1.is_realizable(z, aut))
    t2 = time.perf_counter()
    strategy_s: float | None = None
    if realizable and transducer:
        gr1.make_streett_transducer(z, yij, xijk, aut)
        strategy_s = time.perf_counter() - t2
    return OmegaResult(realizable, t1 - t0, t2 - t1, strategy_s, len(aut.bdd))


def omega_realizable(spec: GR1Spec) -> bool:
    """omega's verdict on ``spec`` (realizability only, no transducer)."""
    return solve_with_omega(spec, transducer=False).realizable
