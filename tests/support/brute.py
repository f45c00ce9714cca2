"""An explicit-state GR(1) solver for tiny specs, independent of the symbolic engine.

It enumerates every in-range state, evaluates formulas on valuations directly (its own
evaluator of the AST, with the spec conventions: enum value propositions, ExactlyOne as a
count, exact integer arithmetic, invariants = safety formulas without next, which hold
initially and in every next state), and computes slugs' combined form of the GR(1)
fixpoint with sets of states as Python integers (bitmasks):

    W = νZ. ⋀_j μY. ⋁_i νX. cpre((J_j ∧ Z') ∨ Y' ∨ (¬J_i^e ∧ X'))
    cpre(T)(s) = ∀x'. ∃y'. ρe(s, x'y') → ρs(s, x'y') ∧ T(s, x'y')

Both initial-condition semantics are provided. Out-of-range values never occur here, so
the domain constraints of the symbolic engine are implicit.
"""

from __future__ import annotations

import itertools
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass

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
from playcall.spec.model import GR1Spec, Variable

Valuation = tuple[int, ...]
Eval = Callable[[Valuation, Valuation], bool]
TermEval = Callable[[Valuation, Valuation], int]

_OPS: dict[str, Callable[[int, int], bool]] = {
    "=": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


def _on_next(body: Eval) -> Eval:
    """An invariant's step reading: the body over next values."""
    return lambda c, n: body(n, n)


class Evaluator:
    """Compiles formulas to Python closures over (current, next) value tuples."""

    def __init__(self, variables: Sequence[Variable]) -> None:
        self.index = {v.name: k for k, v in enumerate(variables)}
        self.variables = tuple(variables)
        self.values: dict[str, tuple[int, int]] = {}
        for k, v in enumerate(variables):
            if v.kind == "enum":
                for idx, name in enumerate(v.values):
                    if name not in self.index:
                        self.values.setdefault(name, (k, idx))

    def formula(self, f: Formula, primed: bool = False) -> Eval:
        if isinstance(f, Const):
            value = f.value
            return lambda c, n: value
        if isinstance(f, Var):
            if f.name in self.index:
                k = self.index[f.name]
                if primed:
                    return lambda c, n: n[k] == 1
                return lambda c, n: c[k] == 1
            k, idx = self.values[f.name]
            if primed:
                return lambda c, n: n[k] == idx
            return lambda c, n: c[k] == idx
        if isinstance(f, Not):
            a = self.formula(f.arg, primed)
            return lambda c, n: not a(c, n)
        if isinstance(f, And):
            parts = [self.formula(x, primed) for x in f.args]
            return lambda c, n: all(p(c, n) for p in parts)
        if isinstance(f, Or):
            parts = [self.formula(x, primed) for x in f.args]
            return lambda c, n: any(p(c, n) for p in parts)
        if isinstance(f, Implies):
            a, b = self.formula(f.left, primed), self.formula(f.right, primed)
            return lambda c, n: (not a(c, n)) or b(c, n)
        if isinstance(f, Iff):
            a, b = self.formula(f.left, primed), self.formula(f.right, primed)
            return lambda c, n: a(c, n) == b(c, n)
        if isinstance(f, ExactlyOne):
            parts = [self.formula(x, primed) for x in f.args]
            return lambda c, n: sum(1 for p in parts if p(c, n)) == 1
        if isinstance(f, Next):
            assert not primed
            return self.formula(f.arg, True)
        if isinstance(f, Compare):
            op = _OPS[f.op]
            left, right = self.term(f.left, primed), self.term(f.right, primed)
            return lambda c, n: op(left(c, n), right(c, n))
        raise TypeError(f"unsupported formula {f!r}")

    def term(self, t: Term, primed: bool) -> TermEval:
        if isinstance(t, IntConst):
            value = t.value
            return lambda c, n: value
        if isinstance(t, IntVar):
            if t.name in self.index:
                k = self.index[t.name]
                if primed or t.primed:
                    return lambda c, n: n[k]
                return lambda c, n: c[k]
            idx = self.values[t.name][1]
            return lambda c, n: idx
        if isinstance(t, Arith):
            a, b = self.term(t.left, primed), self.term(t.right, primed)
            if t.op == "+":
                return lambda c, n: a(c, n) + b(c, n)
            return lambda c, n: a(c, n) - b(c, n)
        raise TypeError(f"unsupported term {t!r}")


@dataclass
class ExplicitResult:
    realizable_slugs: bool
    realizable_robotics: bool
    winning: frozenset[Valuation]
    states: tuple[Valuation, ...]


class ExplicitGame:
    """All states of a tiny spec, with ρe/ρs as per-state bitmasks of successors."""

    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        variables = spec.variables
        ev = Evaluator(variables)
        domains = [range(v.low, v.high + 1) for v in variables]
        self.states: tuple[Valuation, ...] = tuple(itertools.product(*domains))
        self.index = {s: k for k, s in enumerate(self.states)}
        n = len(self.states)
        self.n = n
        self.full = (1 << n) - 1
        env_pos = [k for k, v in enumerate(variables) if v.owner == "env"]
        sys_pos = [k for k, v in enumerate(variables) if v.owner == "sys"]
        self.env_pos, self.sys_pos = env_pos, sys_pos

        def env_part(s: Valuation) -> Valuation:
            return tuple(s[k] for k in env_pos)

        blocks: dict[Valuation, int] = {}
        for k, s in enumerate(self.states):
            key = env_part(s)
            blocks[key] = blocks.get(key, 0) | (1 << k)
        self.blocks = list(blocks.values())

        def split(part: str) -> tuple[list[Eval], list[Eval]]:
            step: list[Eval] = []
            init: list[Eval] = []
            for sf in spec.part(part):  # type: ignore[arg-type]
                if has_next(sf.formula):
                    step.append(ev.formula(sf.formula))
                else:
                    body = ev.formula(sf.formula)
                    init.append(body)
                    step.append(_on_next(body))
            return step, init

        env_step, env_inv = split("env_safety")
        sys_step, sys_inv = split("sys_safety")
        env_init = [ev.formula(sf.formula) for sf in spec.env_init] + env_inv
        sys_init = [ev.formula(sf.formula) for sf in spec.sys_init] + sys_inv
        self.theta_e = self._mask(lambda s: all(f(s, s) for f in env_init))
        self.theta_s = self._mask(lambda s: all(f(s, s) for f in sys_init))
        self.rho_e: list[int] = []
        self.rho_s: list[int] = []
        for s in self.states:
            me = ms = 0
            for k, t in enumerate(self.states):
                if all(f(s, t) for f in env_step):
                    me |= 1 << k
                if all(f(s, t) for f in sys_step):
                    ms |= 1 << k
            self.rho_e.append(me)
            self.rho_s.append(ms)

        def goals(part: str) -> list[list[int]]:
            """Per goal, per state s, the mask of steps (s, t) satisfying it."""
            out: list[list[int]] = []
            for sf in spec.part(part):  # type: ignore[arg-type]
                f = ev.formula(sf.formula)
                if has_next(sf.formula):
                    rows = [
                        sum(1 << k for k, t in enumerate(self.states) if f(s, t))
                        for s in self.states
                    ]
                else:
                    rows = [self.full if f(s, s) else 0 for s in self.states]
                out.append(rows)
            if not out:
                out.append([self.full] * n)
            return out

        self.sys_goals = goals("sys_liveness")
        self.env_goals = goals("env_liveness")

    def _mask(self, pred: Callable[[Valuation], bool]) -> int:
        return sum(1 << k for k, s in enumerate(self.states) if pred(s))

    def cpre(self, target: Callable[[int], int]) -> int:
        """States s with ∀x'. ∃y'. ρe → ρs ∧ target(s) (target(s): mask of t)."""
        result = 0
        for k in range(self.n):
            allowed = (self.full & ~self.rho_e[k]) | (self.rho_s[k] & target(k))
            if all(allowed & block for block in self.blocks):
                result |= 1 << k
        return result

    def winning(self) -> int:
        Z = self.full
        while True:
            Z_old = Z
            for J in self.sys_goals:
                Y = 0
                while True:
                    Y_old = Y
                    Y_acc = 0
                    for Je in self.env_goals:
                        X = self.full

                        while True:

                            def target(k: int, J: list[int] = J, Je: list[int] = Je,
                                       X: int = X, Y: int = Y_old, Z: int = Z) -> int:
                                return (J[k] & Z) | Y | (~Je[k] & X)

                            X_new = self.cpre(target)
                            if X_new == X:
                                break
                            X = X_new
                        Y_acc |= X
                    Y = Y_acc
                    if Y_old == Y:
                        break
                Z &= Y
            if Z_old == Z:
                return Z

    def solve(self) -> ExplicitResult:
        W = self.winning()
        # slugs: ∀x. (∃y. θe) → ∃y. θe ∧ θs ∧ W
        slugs = True
        for block in self.blocks:
            if self.theta_e & block and not (self.theta_e & self.theta_s & W & block):
                slugs = False
        robotics = (self.theta_e & self.theta_s & ~W) == 0
        winning = frozenset(s for k, s in enumerate(self.states) if (W >> k) & 1)
        return ExplicitResult(slugs, robotics, winning, self.states)


def brute_force(spec: GR1Spec) -> ExplicitResult:
    return ExplicitGame(spec).solve()
