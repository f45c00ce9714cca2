"""Translate a GR1Spec to omega (PyPI ``omega`` 0.4.0) and solve it there.

omega's Streett(1) game (``omega.games.gr1.solve_streett_game``) is configured to match
playcall's slugs semantics:

* ``moore = False``, ``plus_one = False``: Mealy system, ``cpre(T) = ∀x'. ∃y'.
  (EnvNext → SysNext ∧ T')`` (omega's ``fixpoint.step``);
* ``qinit = '\\A \\E'``: ``∀x. ∃y. EnvInit → SysInit ∧ Win`` (equal to slugs' check
  when EnvInit mentions environment variables only, as the random specs ensure);
* environment liveness J_i^e enters as persistence ``<>[] ~J_i^e`` (``win['<>[]']``),
  system liveness as ``win['[]<>']``; empty parts are ``[false]`` / ``[true]``.

Formulas are printed in omega's TLA+-like syntax with the same conventions as the engine
(invariants, enum value propositions, domain constraints added to init and to next values
of the owner's action). omega's lexer has the tokens of ``>`` and ``>=`` swapped in its
names, so comparisons are printed with ``<`` and ``<=`` only.
"""

from __future__ import annotations

import contextlib
import io

from playcall.ltl.ast import (
    And,
    Arith,
    Compare,
    Const,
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


class _Printer:
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.names = {v.name: v for v in spec.variables}
        self.values: dict[str, tuple[str, int]] = {}
        for v in spec.variables:
            if v.kind == "enum":
                for k, value in enumerate(v.values):
                    self.values.setdefault(value, (v.name, k))

    @staticmethod
    def _num(k: int) -> str:
        return f"({k})" if k < 0 else str(k)

    def formula(self, f: Formula, primed: bool = False) -> str:
        p = "'" if primed else ""
        if isinstance(f, Const):
            return "TRUE" if f.value else "FALSE"
        if isinstance(f, Var):
            if f.name in self.names:
                return f"{f.name}{p}"
            var, k = self.values[f.name]
            return f"({var}{p} = {k})"
        if isinstance(f, Not):
            return f"~ ({self.formula(f.arg, primed)})"
        if isinstance(f, And):
            return "(" + r" /\ ".join(f"({self.formula(a, primed)})" for a in f.args) + ")"
        if isinstance(f, Or):
            return "(" + r" \/ ".join(f"({self.formula(a, primed)})" for a in f.args) + ")"
        if isinstance(f, Implies):
            return f"(({self.formula(f.left, primed)}) => ({self.formula(f.right, primed)}))"
        if isinstance(f, Iff):
            return f"(({self.formula(f.left, primed)}) <=> ({self.formula(f.right, primed)}))"
        if isinstance(f, ExactlyOne):
            parts = [self.formula(a, primed) for a in f.args]
            terms = []
            for k, part in enumerate(parts):
                others = [f"~ ({q})" for m, q in enumerate(parts) if m != k]
                terms.append("(" + r" /\ ".join([f"({part})", *others]) + ")")
            return "(" + r" \/ ".join(terms) + ")"
        if isinstance(f, Next):
            return self.formula(f.arg, True)
        if isinstance(f, Compare):
            left = self.term(f.left, primed)
            right = self.term(f.right, primed)
            op = f.op
            if op == "=":
                return f"({left} = {right})"
            if op == "!=":
                return f"({left} != {right})"
            if op == "<":
                return f"({left} < {right})"
            if op == "<=":
                return f"({left} <= {right})"
            if op == ">":
                return f"({right} < {left})"
            return f"({right} <= {left})"
        raise TypeError(f"unsupported formula {f!r}")

    def term(self, t: Term, primed: bool) -> str:
        if isinstance(t, IntConst):
            return self._num(t.value)
        if isinstance(t, IntVar):
            if t.name in self.names:
                var = self.names[t.name]
                name = t.name + ("'" if (primed or t.primed) else "")
                if var.kind == "bool":
                    return f"(IF {name} THEN 1 ELSE 0)"
                return name
            return str(self.values[t.name][1])
        if isinstance(t, Arith):
            return f"({self.term(t.left, primed)} {t.op} {self.term(t.right, primed)})"
        raise TypeError(f"unsupported term {t!r}")


def omega_realizable(spec: GR1Spec) -> bool:
    """omega's verdict (slugs semantics) on ``spec``; liveness must be over current
    values and Booleans must not be used as integers."""
    from omega.games import gr1
    from omega.symbolic import temporal as trl

    pr = _Printer(spec)
    aut = trl.Automaton()
    decl: dict[str, object] = {}
    for v in spec.variables:
        decl[v.name] = "bool" if v.kind == "bool" else (v.low, v.high)
    aut.declare_variables(**decl)
    aut.varlist = {
        "env": [v.name for v in spec.variables if v.owner == "env"],
        "sys": [v.name for v in spec.variables if v.owner == "sys"],
    }
    init: dict[str, list[str]] = {"env": [], "sys": []}
    action: dict[str, list[str]] = {"env": [], "sys": []}
    for owner in ("env", "sys"):
        for sf in spec.part(f"{owner}_init"):  # type: ignore[arg-type]
            init[owner].append(pr.formula(sf.formula))
        for sf in spec.part(f"{owner}_safety"):  # type: ignore[arg-type]
            if has_next(sf.formula):
                action[owner].append(pr.formula(sf.formula))
            else:
                init[owner].append(pr.formula(sf.formula))
                action[owner].append(pr.formula(sf.formula, True))
    for v in spec.variables:
        if v.kind != "bool":
            lo, hi = pr._num(v.low), pr._num(v.high)
            init[v.owner].append(rf"({lo} <= {v.name}) /\ ({v.name} <= {hi})")
            action[v.owner].append(rf"({lo} <= {v.name}') /\ ({v.name}' <= {hi})")

    def conj(parts: list[str]) -> str:
        return r" /\ ".join(f"({p})" for p in parts) if parts else "TRUE"

    aut.init["env"] = conj(init["env"])
    aut.init["sys"] = conj(init["sys"])
    aut.action["env"] = conj(action["env"])
    aut.action["sys"] = conj(action["sys"])
    env_live = [pr.formula(sf.formula) for sf in spec.env_liveness]
    sys_live = [pr.formula(sf.formula) for sf in spec.sys_liveness]
    aut.win["<>[]"] = aut.bdds_from(*[f"~ ({f})" for f in env_live]) if env_live else [
        aut.false
    ]
    aut.win["[]<>"] = aut.bdds_from(*sys_live) if sys_live else [aut.true]
    aut.qinit = r"\A \E"
    aut.moore = False
    aut.plus_one = False
    with contextlib.redirect_stdout(io.StringIO()):
        z, _, _ = gr1.solve_streett_game(aut)
        return bool(gr1.is_realizable(z, aut))
