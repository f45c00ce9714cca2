"""The symbolic layer on real CUDD BDDs: layout, renaming, valuations, and formula
translation checked exhaustively against the explicit evaluator of tests/support."""

from __future__ import annotations

import itertools
import random
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from playcall.errors import BackendError, InputError
from playcall.ltl.ast import (
    Always,
    Arith,
    Compare,
    CompareOp,
    Eventually,
    ExactlyOne,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Var,
    conj,
    disj,
)
from playcall.spec.model import GR1Spec, SpecFormula, Variable
from playcall.symbolic import (
    ContextOptions,
    FormulaEncoder,
    SymbolicContext,
    backend,
    build_game,
)

from .support.brute import Evaluator
from .support.randspec import _Gen, random_variables

REGIONS = ("R_A", "R_B", "R_C")
VARS = (
    Variable("a", "env"),
    Variable("x", "env", "int", -2, 3),
    Variable("region", "sys", "enum", 0, 2, REGIONS),
    Variable("y", "sys", "int", 1, 5),
    Variable("one", "sys", "int", 7, 7),
)


def _all_valuations(variables: tuple[Variable, ...]) -> list[dict[str, int]]:
    names = [v.name for v in variables]
    return [
        dict(zip(names, vals, strict=True))
        for vals in itertools.product(*(range(v.low, v.high + 1) for v in variables))
    ]


def _agree(variables: tuple[Variable, ...], formulas: list[Formula], pairs: int = 60) -> None:
    """Every formula's BDD equals the explicit evaluator on (current, next) valuation
    pairs: all current valuations, ``pairs`` random next valuations each."""
    ctx = SymbolicContext(variables)
    enc = FormulaEncoder(ctx)
    ev = Evaluator(variables)
    vals = _all_valuations(variables)
    rng = random.Random(1)
    names = [v.name for v in variables]
    cases = []
    for cur in vals:
        c = tuple(cur[n] for n in names)
        cube = ctx.minterm(cur)
        for nxt in rng.sample(vals, min(pairs, len(vals))):
            cases.append((c, tuple(nxt[n] for n in names), cube & ctx.minterm(nxt, next=True)))
    for f in formulas:
        node = enc.encode(f)
        check = ev.formula(f)
        for c, n, cube in cases:
            assert (ctx.restrict(node, cube) == ctx.true) == check(c, n), (f, c, n)


def test_layout_interleaves_current_and_next_bits_msb_first() -> None:
    ctx = SymbolicContext(VARS, ContextOptions(reordering="off", variable_order="spec"))
    assert ctx.encoding("a").bits == ("a",)
    assert ctx.encoding("x").bits == ("x@2", "x@1", "x@0")  # 6 values: 3 bits
    assert ctx.encoding("region").bits == ("region@1", "region@0")  # ONE integer
    assert ctx.encoding("one").bits == ()  # a single value needs no bit
    assert ctx.level_order()[:8] == ["a", "a'", "x@2", "x@2'", "x@1", "x@1'", "x@0", "x@0'"]
    # default: booleans, then integer bits interleaved by weight
    inter = SymbolicContext(VARS, ContextOptions(reordering="off"))
    assert [b for b in inter.level_order() if not b.endswith("'")] == [
        "a", "x@2", "y@2", "x@1", "region@1", "y@1", "x@0", "region@0", "y@0"
    ]
    assert inter.level_order()[1] == "a'"
    assert ctx.env_bits == ("a", "x@2", "x@1", "x@0")
    assert ctx.sys_next_bits == ("region@1'", "region@0'", "y@2'", "y@1'", "y@0'")


def test_variable_order_option() -> None:
    vs = (Variable("s", "sys"), Variable("e", "env"))
    ctx = SymbolicContext(vs, ContextOptions(variable_order="inputs_first", reordering="off"))
    assert ctx.level_order() == ["e", "e'", "s", "s'"]


def test_groups_keep_each_bit_next_to_its_primed_copy_under_sifting() -> None:
    ctx = SymbolicContext(VARS)
    enc = FormulaEncoder(ctx)
    u = enc.encode(
        conj([
            Compare("=", IntVar("y", True), Arith("+", IntVar("x"), IntConst(2))),
            Implies(Var("a"), Next(Var("R_C"))),
            Compare("<", Arith("+", IntVar("x", True), IntVar("y")), IntVar("region")),
        ])
    )
    ctx.bdd.reorder()  # explicit group sifting
    order = ctx.level_order()
    for bit in ctx.current_bits:
        assert abs(order.index(bit) - order.index(bit + "'")) == 1
    assert ctx.evaluate(u, {"a": 0, "x": 0, "region": 2, "y": 1, "one": 7}, {
        "a": 0, "x": -2, "region": 0, "y": 2, "one": 7})


def test_prime_unprime_round_trip_and_quantifiers() -> None:
    ctx = SymbolicContext(VARS)
    enc = FormulaEncoder(ctx)
    u = enc.encode(conj([Var("a"), Compare(">=", IntVar("x"), IntVar("y"))]))
    up = ctx.prime(u)
    assert ctx.support(up) <= set(ctx.next_bits)
    assert ctx.unprime(up) == u
    assert ctx.exist(ctx.bits_of(["a"]), u) == enc.encode(
        Compare(">=", IntVar("x"), IntVar("y"))
    )
    assert ctx.forall(ctx.bits_of(["a"]), u) == ctx.false
    v = enc.encode(Var("a"))
    assert ctx.and_exists(u, v, ctx.bits_of(["a"])) == ctx.exist(ctx.bits_of(["a"]), u)
    assert ctx.or_forall(~v, u, ctx.bits_of(["a"])) == ctx.forall(
        ctx.bits_of(["a"]), ~v | u
    )


def test_value_cubes_ranges_and_valuations() -> None:
    ctx = SymbolicContext(VARS)
    assert ctx.value_cube("x", 9) == ctx.false
    assert ctx.count(ctx.range_constraint("x"), ["x"]) == 6
    assert ctx.count(ctx.true, ["x", "y"]) == 30  # only in-range values are counted
    cube = ctx.minterm({"x": -1, "y": 4})
    assert ctx.decode(ctx.assignment({"x": -1, "y": 4}), ["x", "y"]) == {"x": -1, "y": 4}
    assert ctx.holds(ctx.value_cube("x", -1), cube)
    with pytest.raises(ValueError, match="outside its domain"):
        ctx.minterm({"y": 0})


def test_pick_is_lexicographic_and_prefers_kept_values() -> None:
    ctx = SymbolicContext(VARS)
    enc = FormulaEncoder(ctx)
    u = enc.encode(Compare(">", Arith("+", IntVar("x"), IntVar("y")), IntConst(4)))
    assert ctx.pick(u, ["x", "y"]) == {"x": 0, "y": 5}
    assert ctx.pick(u, ["y", "x"]) == {"y": 2, "x": 3}
    assert ctx.pick(u, ["x", "y"], keep={"x": 1, "y": 1}) == {"x": 1, "y": 4}
    # variables are fixed in order: x first (smallest), then y cannot keep 3
    assert ctx.pick(u, ["x", "y"], keep={"y": 3}) == {"x": 0, "y": 5}
    assert ctx.pick(u, ["y", "x"], keep={"y": 3}) == {"y": 3, "x": 2}
    assert ctx.pick(ctx.false, ["x"]) is None
    listed = list(ctx.iter_valuations(u, ["x", "y"]))
    assert listed == sorted(listed, key=lambda d: (d["x"], d["y"]))
    assert len(listed) == ctx.count(u, ["x", "y"]) == sum(
        1 for x in range(-2, 4) for y in range(1, 6) if x + y > 4
    )


def test_comparisons_and_arithmetic_are_exact() -> None:
    ops: tuple[CompareOp, ...] = ("=", "!=", "<", "<=", ">", ">=")
    terms = [
        IntVar("x"),
        IntVar("y", True),
        Arith("+", IntVar("x"), IntVar("y")),
        Arith("-", IntVar("x", True), IntVar("y")),
        Arith("-", IntConst(2), Arith("+", IntVar("region"), IntVar("a"))),
        IntConst(-3),
        IntConst(4),
        IntVar("R_B"),
        IntVar("one"),
    ]
    formulas: list[Formula] = [
        Compare(op, s, t) for op in ops for s in terms for t in terms if s != t
    ]
    formulas = random.Random(3).sample(formulas, 150)
    formulas.append(Next(Compare("<=", IntVar("x"), Arith("+", IntVar("y"), IntConst(1)))))
    _agree(VARS, formulas, pairs=6)


def test_enum_propositions_and_exactly_one() -> None:
    formulas: list[Formula] = [
        Var("R_B"),
        Next(Var("R_C")),
        ExactlyOne((Var("R_A"), Var("R_B"), Var("R_C"))),
        ExactlyOne((Var("R_A"), Var("R_C"))),
        ExactlyOne((Var("R_A"), Var("R_A"))),  # duplicates: never exactly one
        ExactlyOne((Var("a"), Var("R_A"), Compare(">", IntVar("x"), IntConst(0)))),
        ExactlyOne((Var("a"),)),
        Iff(Var("R_A"), Compare("=", IntVar("region"), IntConst(0))),
        Not(disj([Var("R_A"), Next(Var("R_B"))])),
    ]
    _agree(VARS, formulas)
    ctx = SymbolicContext(VARS)
    enc = FormulaEncoder(ctx)
    every = enc.encode(ExactlyOne((Var("R_A"), Var("R_B"), Var("R_C"))))
    assert every == ctx.range_constraint("region")  # true within the domain


def test_random_formulas_agree_with_explicit_evaluation() -> None:
    rng = random.Random(7)
    for _ in range(25):
        variables = random_variables(rng)
        gen = _Gen(rng, variables)
        formulas = [gen.formula(variables, variables, 3) for _ in range(6)]
        _agree(variables, formulas, pairs=20)


@settings(max_examples=60, deadline=None)
@given(
    lo1=st.integers(-9, 9),
    n1=st.integers(1, 12),
    lo2=st.integers(-9, 9),
    n2=st.integers(1, 12),
    c=st.integers(-20, 20),
    op=st.sampled_from(["=", "!=", "<", "<=", ">", ">="]),
    arith=st.sampled_from(["+", "-"]),
)
def test_wide_integer_comparisons(
    lo1: int, n1: int, lo2: int, n2: int, c: int, op: CompareOp, arith: str
) -> None:
    vs = (Variable("u", "env", "int", lo1, lo1 + n1 - 1),
          Variable("v", "sys", "int", lo2, lo2 + n2 - 1))
    f = Compare(op, Arith(arith, IntVar("u"), IntVar("v", True)), IntConst(c))  # type: ignore[arg-type]
    g = Compare(op, IntVar("u"), Arith("+", IntVar("v"), IntConst(c)))
    _agree(vs, [f, g], pairs=n2 * n1)


def _spec(**parts: tuple[SpecFormula, ...]) -> GR1Spec:
    return GR1Spec("t", VARS, **parts)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("part", "formula", "code"),
    [
        ("sys_safety", Var("nope"), "unknown-name"),
        ("sys_safety", Compare("=", IntVar("zz"), IntConst(1)), "unknown-name"),
        ("sys_init", Var("x"), "type-error"),
        ("sys_init", Var("region"), "type-error"),
        ("sys_safety", Next(Next(Var("a"))), "nested-next"),
        ("sys_safety", Next(Compare("=", IntVar("y", True), IntConst(1))), "nested-next"),
        ("sys_init", Next(Var("a")), "next-in-init"),
        ("sys_safety", Implies(Var("a"), Eventually(Var("R_A"))), "temporal-operator"),
        ("sys_liveness", Always(Always(Var("a"))), "temporal-operator"),
    ],
)
def test_formula_errors_are_located_input_errors(part: str, formula: Formula, code: str) -> None:
    sf = SpecFormula(formula, (), label="bad")
    with pytest.raises(InputError) as info:
        build_game(_spec(**{part: (sf,)}))
    (diag,) = info.value.diagnostics
    assert diag.code == code
    assert diag.location.field == "bad"


def test_game_invariants_domains_and_wrappers() -> None:
    inv = SpecFormula(Implies(Var("a"), Var("R_B")), (), "inv")
    step = SpecFormula(Always(Next(Var("R_A"))), (), "step")
    live = SpecFormula(Always(Eventually(Var("R_C"))), (), "live")
    game = build_game(_spec(sys_safety=(inv, step), sys_liveness=(live,)))
    ctx = game.context
    kinds = [(c.kind, c.label) for c in game.sys_init]
    assert ("invariant", "inv") in kinds
    assert ("domain", "domain:region") in kinds and ("domain", "domain:y") in kinds
    assert [c.label for c in game.sys_safety] == ["inv", "step", "domain:region", "domain:y"]
    assert [c.label for c in game.env_init] == ["domain:x"]
    # the invariant's step copy is over next values only
    assert ctx.support(game.sys_safety[0].node) <= set(ctx.next_bits)
    assert game.sys_goals[0] == ctx.value_cube("region", 2)
    assert game.env_goals == (ctx.true,)
    assert not game.liveness_has_next


def test_missing_cudd_raises_backend_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(backend, "_CUDD", None)
    monkeypatch.setitem(sys.modules, "dd.cudd", None)
    with pytest.raises(BackendError, match="DD_CUDD=1"):
        backend.load_cudd()


def test_one_bit_width_for_the_encoder_the_exporters_and_the_summary() -> None:
    """Variable.bit_width is the width the BDD context encodes (its BitLayout) and slugs'
    exporters write, a variable with a single value included (a constant: no bit)."""
    variables = [
        Variable("flag", "env"),
        Variable("mode", "sys", kind="enum", high=2, values=("a", "b", "c")),
        Variable("only", "sys", kind="enum", high=0, values=("x",)),
        Variable("level", "env", kind="int", low=3, high=3),
        Variable("count", "sys", kind="int", low=-4, high=11),
    ]
    ctx = SymbolicContext(variables)
    widths = {v.name: v.bit_width for v in variables}
    assert widths == {"flag": 1, "mode": 2, "only": 0, "level": 0, "count": 4}
    for v in variables:
        assert len(ctx.encoding(v.name).bits) == v.bit_width == ctx.layout.width(v.name)
        assert ctx.encoding(v.name).bits == tuple(reversed(v.bit_names))  # MSB first
    assert variables[4].bit_names == ("count@0", "count@1", "count@2", "count@3")
