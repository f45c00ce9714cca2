"""The printers: exact round trips through the parser, minimal parentheses, LaTeX."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from playcall.ltl import (
    ASCII,
    FALSE,
    KEYWORDS,
    TRUE,
    UNICODE,
    Always,
    And,
    Arith,
    Compare,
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
    Prec,
    Term,
    Var,
    latex_name,
    parse,
    precedence,
    render,
    to_ascii,
    to_latex,
    to_unicode,
)

a, b, c, d = Var("a"), Var("b"), Var("c"), Var("d")
x, y = IntVar("x"), IntVar("y")

# --- strategies ---------------------------------------------------------------------

names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_.]{0,6}", fullmatch=True).filter(
    lambda n: n not in KEYWORDS
)
terms: st.SearchStrategy[Term] = st.recursive(
    st.one_of(
        st.builds(IntConst, st.integers(-20, 20)),
        st.builds(IntVar, names, st.booleans()),
    ),
    lambda sub: st.builds(Arith, st.sampled_from(["+", "-"]), sub, sub),
    max_leaves=5,
)
compare_ops = st.sampled_from(["=", "!=", "<", "<=", ">", ">="])
leaves: st.SearchStrategy[Formula] = st.one_of(
    st.builds(lambda v: TRUE if v else FALSE, st.booleans()),
    st.builds(Var, names),
    st.builds(Compare, compare_ops, terms, terms),
)


def _extend(sub: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
    many = st.lists(sub, min_size=2, max_size=4).map(tuple)
    return st.one_of(
        st.builds(Not, sub),
        st.builds(Next, sub),
        st.builds(Always, sub),
        st.builds(Eventually, sub),
        st.builds(And, many),
        st.builds(Or, many),
        st.builds(Implies, sub, sub),
        st.builds(Iff, sub, sub),
        st.builds(ExactlyOne, st.lists(sub, min_size=1, max_size=3).map(tuple)),
    )


formulas: st.SearchStrategy[Formula] = st.recursive(leaves, _extend, max_leaves=14)


# --- round trips --------------------------------------------------------------------


@settings(max_examples=400)
@given(formulas)
def test_ascii_round_trip_is_exact(f: Formula) -> None:
    assert parse(to_ascii(f)) == f


@settings(max_examples=400)
@given(formulas)
def test_unicode_round_trip_is_exact(f: Formula) -> None:
    assert parse(to_unicode(f)) == f


@given(formulas)
def test_canonical_ascii_is_a_fixed_point(f: Formula) -> None:
    text = to_ascii(f)
    assert to_ascii(parse(text)) == text
    assert to_unicode(parse(to_unicode(f))) == to_unicode(f)


@given(formulas)
def test_latex_is_balanced(f: Formula) -> None:
    tex = to_latex(f)
    assert tex.count("{") == tex.count("}")
    assert tex.count("(") == tex.count(")")
    assert "&" not in tex and "|" not in tex


@pytest.mark.parametrize(
    "text",
    [
        "G (SearchArea <-> (TrackTargetBC & Fuel & Sensor))",
        "[]<>(a -> b)",
        "((a)) && b || ~c",
        "x' <= x + 1 # comment",
        "GF a",
        "(a & b)'",
        "a -> (b -> c)",
        "reg == 3",
    ],
)
def test_printing_a_parse_is_canonical(text: str) -> None:
    canonical = to_ascii(parse(text))
    assert parse(canonical) == parse(text)
    assert to_ascii(parse(canonical)) == canonical


# --- parentheses --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("formula", "text"),
    [
        (Or((a, And((b, c)))), "a | b & c"),
        (And((Or((a, b)), c)), "(a | b) & c"),
        (And((a, And((b, c)))), "a & (b & c)"),
        (And((And((a, b)), c)), "(a & b) & c"),
        (Or((Or((a, b)), c)), "(a | b) | c"),
        (Implies(a, Implies(b, c)), "a -> b -> c"),
        (Implies(Implies(a, b), c), "(a -> b) -> c"),
        (Iff(Iff(a, b), c), "(a <-> b) <-> c"),
        (Iff(a, Iff(b, c)), "a <-> (b <-> c)"),
        (Iff(a, Implies(b, c)), "a <-> b -> c"),
        (Implies(Iff(a, b), c), "(a <-> b) -> c"),
        (Not(And((a, b))), "!(a & b)"),
        (Not(Not(a)), "!!a"),
        (Not(Next(a)), "!X a"),
        (Next(Next(a)), "X X a"),
        (Always(Eventually(a)), "G F a"),
        (Always(Implies(a, Eventually(b))), "G (a -> F b)"),
        (And((TRUE, a)), "true & a"),
        (ExactlyOne((a, Or((b, c)))), "one(a, b | c)"),
        (Next(ExactlyOne((a,))), "X one(a)"),
        (Always(Compare("=", x, IntConst(3))), "G (x = 3)"),
        (Not(Compare("!=", x, IntConst(3))), "!(x != 3)"),
        (And((Compare("<", x, y), a)), "x < y & a"),
        (Compare("<=", IntVar("x", True), Arith("+", x, IntConst(1))), "x' <= x + 1"),
        (Compare("=", Arith("-", Arith("-", x, y), IntConst(1)), IntConst(0)), "x - y - 1 = 0"),
        (Compare("=", Arith("-", x, Arith("-", y, IntConst(1))), IntConst(0)), "x - (y - 1) = 0"),
        (Compare("=", Arith("+", x, Arith("+", y, y)), IntConst(0)), "x + (y + y) = 0"),
        (Compare(">", Arith("-", x, IntConst(-3)), IntConst(-1)), "x - -3 > -1"),
    ],
)
def test_ascii_parentheses_are_minimal(formula: Formula, text: str) -> None:
    assert to_ascii(formula) == text
    assert parse(text) == formula


def test_unicode_uses_the_papers_notation() -> None:
    assert to_unicode(Always(Eventually(a))) == "□◇a"
    assert to_unicode(Next(Var("R_BC"))) == "◯R_BC"
    assert to_unicode(Always(Implies(Var("R_o"), Or((Next(Var("R_o")), Next(Var("R_F"))))))) == (
        "□(R_o → ◯R_o ∨ ◯R_F)"
    )
    assert to_unicode(Iff(Not(a), And((b, c)))) == "¬a ↔ b ∧ c"
    assert to_unicode(Compare(">=", x, IntConst(2))) == "x ≥ 2"


def test_latex_of_equation_2() -> None:
    f = parse("G (SearchArea <-> (TrackTargetBC & Fuel & Sensor))")
    assert to_latex(f) == (
        r"\square (\mathit{SearchArea} \leftrightarrow "
        r"\mathit{TrackTargetBC} \wedge \mathit{Fuel} \wedge \mathit{Sensor})"
    )


def test_latex_symbols() -> None:
    f = parse("GF (R_BC & X R_CS | !Fuel) -> x' != 0 & TRUE")
    assert to_latex(f) == (
        r"\square \Diamond (R_{\mathit{BC}} \wedge \bigcirc R_{\mathit{CS}}"
        r" \vee \neg \mathit{Fuel}) \rightarrow \mathit{x}' \neq 0 \wedge \top"
    )
    assert to_latex(ExactlyOne((a, b))) == r"\mathrm{one}(\mathit{a}, \mathit{b})"


@pytest.mark.parametrize(
    ("name", "tex"),
    [
        ("R_BC", r"R_{\mathit{BC}}"),
        ("R_o", r"R_{\mathit{o}}"),
        ("Fuel", r"\mathit{Fuel}"),
        ("track_target", r"\mathit{track\_target}"),
        ("R_BC_2", r"\mathit{R\_BC\_2}"),
    ],
)
def test_latex_names(name: str, tex: str) -> None:
    assert latex_name(name) == tex


def test_precedence_table() -> None:
    order: list[Formula | Term] = [
        Iff(a, b),
        Implies(a, b),
        Or((a, b)),
        And((a, b)),
        Not(a),
        Compare("=", x, y),
        Arith("+", x, y),
        a,
    ]
    assert [precedence(n) for n in order] == sorted(Prec)
    assert precedence(Next(a)) == precedence(Always(a)) == precedence(Eventually(a)) == Prec.PREFIX


def test_custom_style_shares_the_renderer() -> None:
    style = dataclasses.replace(ASCII, and_=" && ", or_=" || ", always="[]")
    f = Always(Or((And((a, b)), c)))
    assert render(f, style) == "[](a && b || c)"
    assert parse(render(f, style)) == f
    assert render(Arith("+", x, IntConst(1)), UNICODE) == "x + 1"


def test_unknown_node_is_a_type_error() -> None:
    class Odd(Formula):
        __slots__ = ()

    with pytest.raises(TypeError):
        to_ascii(And((a, Odd())))
