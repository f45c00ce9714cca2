"""The general formula rewrites of playcall.ltl.rewrite: the Transformer base (bottom-up,
one method per node type, a top-down override where a rewrite needs one) and the rewrites
built on it, checked for meaning by evaluating before and after on every valuation of
random specs' variables (playcall.spec.evaluate, which shares no code with them)."""

from __future__ import annotations

import itertools
import random
from collections.abc import Iterator

import pytest

from playcall.ltl import parse
from playcall.ltl.ast import (
    TRUE,
    And,
    Arith,
    Compare,
    ExactlyOne,
    Formula,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Var,
    has_next,
    walk,
)
from playcall.ltl.rewrite import (
    Transformer,
    expand_exactly_one,
    make_next,
    map_children,
    map_compares,
    prime_term,
    push_next,
)
from playcall.spec.evaluate import EnumTable, evaluate
from playcall.spec.model import GR1Spec

from .support.randspec import random_spec

SEEDS = range(40)


def valuations(spec: GR1Spec) -> list[dict[str, int]]:
    names = [v.name for v in spec.variables]
    ranges = [range(v.low, v.high + 1) for v in spec.variables]
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*ranges)]


def steps(spec: GR1Spec, seed: int) -> Iterator[tuple[dict[str, int], dict[str, int]]]:
    """Pairs (current, next): all of them for small state spaces, a sample otherwise."""
    states = valuations(spec)
    pairs = list(itertools.product(states, states))
    if len(pairs) > 400:
        pairs = random.Random(seed).sample(pairs, 400)
    yield from pairs


def formulas(spec: GR1Spec) -> list[Formula]:
    return [sf.formula for _, part in spec.parts() for sf in part]


class Rename(Transformer):
    def __init__(self) -> None:
        self.seen: list[str] = []

    def var(self, f: Var) -> Formula:
        self.seen.append(f.name)
        return Var(f.name.upper())

    def not_(self, f: Not) -> Formula:
        self.seen.append("not")
        return f


def test_a_transformer_rewrites_bottom_up_and_keeps_what_it_does_not_change() -> None:
    f = parse("a & !b -> X c")
    rename = Rename()
    assert rename.transform(f) == parse("A & !B -> X C")
    assert rename.seen == ["a", "b", "not", "c"]  # children before their parent
    unchanged = parse("one(a, b) | G F (x' = x + 1)")
    assert Transformer().transform(unchanged) is unchanged


def test_a_transformer_may_stop_descending_by_overriding_transform() -> None:
    class RenameOutsideNext(Rename):
        def transform(self, f: Formula) -> Formula:
            return f if isinstance(f, Next) else super().transform(f)

    assert RenameOutsideNext().transform(parse("a & X a")) == parse("A & X a")


def test_map_children_applies_a_function_one_level_down() -> None:
    f = parse("(a & b) <-> !c")
    assert map_children(f, lambda c: Not(c)) == parse("!(a & b) <-> !!c")
    assert map_children(Var("a"), lambda c: TRUE) == Var("a")


@pytest.mark.parametrize("seed", SEEDS)
def test_expand_exactly_one_keeps_the_meaning(seed: int) -> None:
    spec = random_spec(seed)
    enums = EnumTable(spec)
    for f in formulas(spec):
        expanded = expand_exactly_one(f)
        assert not any(isinstance(n, ExactlyOne) for n in walk(expanded))
        for current, nxt in steps(spec, seed):
            assert evaluate(expanded, current, nxt, enums) == evaluate(f, current, nxt, enums)


def test_nested_exactly_one_is_expanded_inside_out() -> None:
    f = parse("one(a, one(b, c))")
    expanded = expand_exactly_one(f)
    assert not any(isinstance(n, ExactlyOne) for n in walk(expanded))
    for a, b, c in itertools.product((0, 1), repeat=3):
        values = {"a": a, "b": b, "c": c}
        assert evaluate(expanded, values) == evaluate(f, values)


@pytest.mark.parametrize("seed", SEEDS)
def test_push_next_moves_next_to_the_variables_and_keeps_the_meaning(seed: int) -> None:
    spec = random_spec(seed, liveness_next=True)
    enums = EnumTable(spec)
    for f in formulas(spec):
        pushed = push_next(f)
        for node in walk(pushed):
            assert not isinstance(node, Next) or isinstance(node.arg, Var), pushed
        stepped = make_next(f)
        for current, nxt in steps(spec, seed):
            assert evaluate(pushed, current, nxt, enums) == evaluate(f, current, nxt, enums)
            if not has_next(f):  # ◯f reads f on the next state
                assert evaluate(stepped, current, nxt, enums) == evaluate(f, nxt, None, enums)


def test_push_next_primes_comparisons_and_drops_next_on_constants() -> None:
    assert push_next(parse("X (x = y + 1)")) == parse("x' = y' + 1")
    assert push_next(parse("X (a & true)")) == parse("X a & true")
    assert push_next(Next(TRUE)) == TRUE
    assert make_next(parse("a -> x < 2")) == parse("X a -> x' < 2")
    assert prime_term(Arith("-", IntVar("y"), IntConst(1))) == Arith(
        "-", IntVar("y", True), IntConst(1)
    )


def test_map_compares_replaces_every_comparison() -> None:
    def named(c: Compare) -> Formula:
        assert isinstance(c.right, IntConst)
        return Var(f"{c.op}{c.right.value}")

    f = parse("a & (x = 1 | !(y < 3))")
    assert map_compares(f, named) == And((Var("a"), Or((Var("=1"), Not(Var("<3"))))))
