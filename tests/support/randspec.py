"""A seeded generator of small random GR(1) specs (for differential tests).

Specs have one or two environment and one or two system variables (booleans, small
integers with negative or positive bounds, enums with named values) and random formulas
in all six parts. Conventions kept so that the three solvers agree on the semantics:
environment initial conditions and environment invariants mention environment variables
only; environment safety mentions next values of environment variables only.
"""

from __future__ import annotations

import random
from collections.abc import Sequence

from playcall.ltl.ast import (
    TRUE,
    Arith,
    Compare,
    CompareOp,
    ExactlyOne,
    Formula,
    IntConst,
    IntVar,
    Next,
    Var,
    conj,
    disj,
    has_next,
    neg,
)
from playcall.ltl.ast import (
    Iff as IffNode,
)
from playcall.ltl.ast import (
    Implies as ImpliesNode,
)
from playcall.spec.model import GR1Spec, SpecFormula, Variable

_OPS: tuple[CompareOp, ...] = ("=", "!=", "<", "<=", ">", ">=")


class _Gen:
    def __init__(self, rng: random.Random, variables: Sequence[Variable]) -> None:
        self.rng = rng
        self.variables = tuple(variables)

    def atom(self, pool: Sequence[Variable], next_pool: Sequence[Variable]) -> Formula:
        rng = self.rng
        primed = bool(next_pool) and rng.random() < 0.5
        choices = next_pool if primed else pool
        if not choices:
            return TRUE
        var = rng.choice(list(choices))

        def wrap(f: Formula) -> Formula:
            return Next(f) if primed else f

        if var.kind == "bool":
            return wrap(Var(var.name))
        if var.kind == "enum" and rng.random() < 0.5:
            return wrap(Var(rng.choice(var.values)))
        roll = rng.random()
        left: IntVar | Arith = IntVar(var.name, primed)
        if roll < 0.5:
            const = rng.randint(var.low - 1, var.high + 1)
            return Compare(rng.choice(_OPS), left, IntConst(const))
        others = [v for v in (*pool, *next_pool) if v.kind != "bool" or rng.random() < 0.3]
        other = rng.choice(others) if others else var
        other_primed = other in next_pool and (other not in pool or rng.random() < 0.5)
        right: IntVar | Arith | IntConst = IntVar(other.name, other_primed)
        if roll < 0.8:
            right = Arith(rng.choice(("+", "-")), right, IntConst(rng.randint(-1, 2)))
        elif roll < 0.9:
            left = Arith("+", left, IntVar(other.name, other_primed))
            right = IntConst(rng.randint(-1, 4))
        return Compare(rng.choice(_OPS), left, right)

    def formula(
        self, pool: Sequence[Variable], next_pool: Sequence[Variable], depth: int
    ) -> Formula:
        rng = self.rng
        if depth <= 0 or rng.random() < 0.3:
            return self.atom(pool, next_pool)
        kind = rng.random()
        a = self.formula(pool, next_pool, depth - 1)
        b = self.formula(pool, next_pool, depth - 1)
        if kind < 0.35:
            return ImpliesNode(a, b)
        if kind < 0.55:
            return disj([a, b])
        if kind < 0.7:
            return conj([a, b])
        if kind < 0.8:
            return neg(a)
        if kind < 0.9:
            return IffNode(a, b)
        c = self.formula(pool, next_pool, depth - 1)
        enums = [v for v in pool if v.kind == "enum"]
        if enums and rng.random() < 0.5:
            var = rng.choice(enums)
            picked = rng.sample(var.values, rng.randint(1, len(var.values)))
            return ExactlyOne(tuple(Var(x) for x in picked))
        return ExactlyOne((a, b, c))


def random_variables(rng: random.Random) -> tuple[Variable, ...]:
    out: list[Variable] = []
    counter = 0
    for owner, count in (("env", rng.randint(1, 2)), ("sys", rng.randint(1, 2))):
        for _ in range(count):
            counter += 1
            name = f"{owner[0]}{counter}"
            roll = rng.random()
            if roll < 0.45:
                out.append(Variable(name, owner, "bool"))  # type: ignore[arg-type]
            elif roll < 0.75:
                low = rng.randint(-1, 1)
                high = low + rng.randint(1, 2)
                out.append(Variable(name, owner, "int", low, high))  # type: ignore[arg-type]
            else:
                size = rng.randint(2, 3)
                values = tuple(f"{name.upper()}_{k}" for k in range(size))
                out.append(
                    Variable(name, owner, "enum", 0, size - 1, values)  # type: ignore[arg-type]
                )
    rng.shuffle(out)
    return tuple(out)


def random_spec(
    seed: int,
    *,
    liveness_next: bool = False,
    max_states: int = 48,
) -> GR1Spec:
    """A random spec; ``liveness_next`` lets liveness formulas mention next values."""
    rng = random.Random(seed)
    while True:
        variables = random_variables(rng)
        states = 1
        for v in variables:
            states *= v.domain_size
        if states <= max_states:
            break
    env = [v for v in variables if v.owner == "env"]
    every = list(variables)
    gen = _Gen(rng, variables)

    def some(pool: Sequence[Variable], next_pool: Sequence[Variable], lo: int, hi: int,
             label: str, depth: int = 2) -> tuple[SpecFormula, ...]:
        return tuple(
            SpecFormula(gen.formula(pool, next_pool, depth), (), f"{label}{k}")
            for k in range(rng.randint(lo, hi))
        )

    env_init = some(env, (), 0, 1, "ei")
    sys_init = some(every, (), 0, 2, "si")
    def env_step() -> Formula:
        if rng.random() < 0.3:
            return gen.formula(env, (), 1)  # an invariant over environment variables
        f = gen.formula(every, env, 2)
        # without next it would be an invariant mentioning system variables
        return f if has_next(f) else gen.formula(env, (), 1)

    env_safety = tuple(SpecFormula(env_step(), (), f"es{k}") for k in range(rng.randint(0, 2)))
    sys_safety = tuple(
        SpecFormula(
            gen.formula(every, (), 1) if rng.random() < 0.2 else gen.formula(every, every, 2),
            (),
            f"ss{k}",
        )
        for k in range(rng.randint(0, 3))
    )
    live_next: Sequence[Variable] = every if liveness_next else ()
    env_liveness = some(every, live_next, 0, 2, "el", 1)
    sys_liveness = some(every, live_next, 0, 2, "sl", 1)
    return GR1Spec(
        name=f"random-{seed}",
        variables=variables,
        env_init=env_init,
        env_safety=env_safety,
        env_liveness=env_liveness,
        sys_init=sys_init,
        sys_safety=sys_safety,
        sys_liveness=sys_liveness,
    )
