"""The LTL parser: precedence, flattening, comparisons, Unicode input and error positions."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from playcall.errors import Diagnostic, SourceLocation
from playcall.ltl import (
    FALSE,
    KEYWORDS,
    TRUE,
    Always,
    And,
    Arith,
    Compare,
    Eventually,
    ExactlyOne,
    Formula,
    FormulaSyntaxError,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Var,
    parse,
    to_ascii,
)

a, b, c, d = Var("a"), Var("b"), Var("c"), Var("d")
x, y = IntVar("x"), IntVar("y")


# --- precedence and associativity ---------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a | b & c", Or((a, And((b, c))))),
        ("a & b | c", Or((And((a, b)), c))),
        ("a -> b -> c", Implies(a, Implies(b, c))),
        ("(a -> b) -> c", Implies(Implies(a, b), c)),
        ("a | b -> c", Implies(Or((a, b)), c)),
        ("a <-> b -> c", Iff(a, Implies(b, c))),
        ("a -> b <-> c", Iff(Implies(a, b), c)),
        ("(a <-> b) <-> c", Iff(Iff(a, b), c)),
        ("a <-> (b <-> c)", Iff(a, Iff(b, c))),
        ("!a & b", And((Not(a), b))),
        ("!(a & b)", Not(And((a, b)))),
        ("!a'", Not(Next(a))),
        ("X a'", Next(Next(a))),  # the prime binds tighter than any prefix operator
        ("a''", Next(Next(a))),
        ("(a & b)'", Next(And((a, b)))),
        ("G F a", Always(Eventually(a))),
        ("GF a", Always(Eventually(a))),
        ("GF(a)", Always(Eventually(a))),
        ("F G a", Eventually(Always(a))),
        ("G a -> F b", Implies(Always(a), Eventually(b))),
        ("G (a -> F b)", Always(Implies(a, Eventually(b)))),
        ("! G X a", Not(Always(Next(a)))),
        ("X a & b", And((Next(a), b))),
        ("G x = 3", Always(Compare("=", x, IntConst(3)))),  # prefix applies to the comparison
        ("!x = 3", Not(Compare("=", x, IntConst(3)))),
        ("x = 3 & a", And((Compare("=", x, IntConst(3)), a))),
    ],
)
def test_precedence(text: str, expected: Formula) -> None:
    assert parse(text) == expected


def test_only_unparenthesised_chains_flatten() -> None:
    assert parse("a & b & c") == And((a, b, c))
    assert parse("(a & b) & c") == And((And((a, b)), c))
    assert parse("a & (b & c)") == And((a, And((b, c))))
    assert parse("a | b | c | d") == Or((a, b, c, d))
    assert parse("(a | b) | (c | d)") == Or((Or((a, b)), Or((c, d))))
    assert parse("((a))") == a


def test_constants_are_kept() -> None:
    assert parse("true & a") == And((TRUE, a))
    assert parse("a | FALSE") == Or((a, FALSE))
    assert parse("TRUE") == TRUE
    assert parse("false") == FALSE


def test_exactly_one() -> None:
    assert parse("one(a, b, c)") == ExactlyOne((a, b, c))
    assert parse("one(a)") == ExactlyOne((a,))
    assert parse("one(a & b, c -> d)") == ExactlyOne((And((a, b)), Implies(c, d)))
    assert parse("!one(a, b)'") == Not(Next(ExactlyOne((a, b))))


# --- names and keywords -------------------------------------------------------------


def test_identifiers() -> None:
    assert parse("R_BC") == Var("R_BC")
    assert parse("_x.y2") == Var("_x.y2")
    assert parse("GFuel & Fuel & Xa & one_of") == And(
        (Var("GFuel"), Var("Fuel"), Var("Xa"), Var("one_of"))
    )


@pytest.mark.parametrize("word", sorted(KEYWORDS - {"true", "false", "TRUE", "FALSE"}))
def test_keywords_are_not_names(word: str) -> None:
    with pytest.raises(FormulaSyntaxError):
        parse(f"a & {word}")
    with pytest.raises(FormulaSyntaxError) as info:
        parse(f"x = {word}")
    assert f"'{word}'" in info.value.message


# --- comparisons --------------------------------------------------------------------


def test_comparisons() -> None:
    assert parse("reg = 3") == Compare("=", IntVar("reg"), IntConst(3))
    assert parse("reg == 3") == Compare("=", IntVar("reg"), IntConst(3))
    assert parse("x' <= x + 1") == Compare(
        "<=", IntVar("x", primed=True), Arith("+", x, IntConst(1))
    )
    assert parse("x - y - 1 > 0") == Compare(
        ">", Arith("-", Arith("-", x, y), IntConst(1)), IntConst(0)
    )
    assert parse("x - (y - 1) >= -2") == Compare(
        ">=", Arith("-", x, Arith("-", y, IntConst(1))), IntConst(-2)
    )
    assert parse("(x + 1) != y'") == Compare(
        "!=", Arith("+", x, IntConst(1)), IntVar("y", primed=True)
    )
    assert parse("x<-1") == Compare("<", x, IntConst(-1))
    assert parse("x - -1 < 0") == Compare("<", Arith("-", x, IntConst(-1)), IntConst(0))


def test_identifier_is_intvar_only_inside_a_comparison() -> None:
    assert parse("x & x = 1") == And((Var("x"), Compare("=", x, IntConst(1))))
    assert parse("x' & x' = 1") == And(
        (Next(Var("x")), Compare("=", IntVar("x", True), IntConst(1)))
    )
    assert parse("X (x = 1)") == Next(Compare("=", x, IntConst(1)))


# --- alternative spellings ----------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "ascii_text"),
    [
        ("□(a → ◇b)", "G (a -> F b)"),
        ("[](a -> <>b)", "G (a -> F b)"),
        ("□◇a", "G F a"),
        ("¬a ∧ b ∨ c", "!a & b | c"),
        ("~a && b || c", "!a & b | c"),
        ("a /\\ b \\/ c", "a & b | c"),
        ("a ↔ b", "a <-> b"),
        ("◯R_BC", "X R_BC"),
        ("a′", "X a"),
        ("x ≤ 3 ∧ y ≥ 1 ∧ x ≠ y", "x <= 3 & y >= 1 & x != y"),
    ],
)
def test_alternative_spellings(text: str, ascii_text: str) -> None:
    assert parse(text) == parse(ascii_text)
    assert to_ascii(parse(text)) == ascii_text


def test_comments_and_whitespace() -> None:
    text = """
        G (a ->   # when a holds
           F b)   # b follows
    """
    assert parse(text) == Always(Implies(a, Eventually(b)))
    assert parse("a#&b") == a


# --- errors -------------------------------------------------------------------------


def _error(
    text: str, source: str = "<formula>", line: int = 1, column: int = 1
) -> FormulaSyntaxError:
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text, source=source, line=line, column=column)
    return info.value


def test_error_carries_location_token_message_fix() -> None:
    err = _error("a & & b")
    assert err.location == SourceLocation("<formula>", 1, 5)
    assert err.token == "&"
    assert err.message == "expected a proposition or '(' after '&', found '&'"
    assert err.fix
    assert isinstance(err.diagnostic, Diagnostic)
    assert err.diagnostic.location == err.location
    assert err.diagnostic.code == "formula-syntax"
    assert str(err) == err.diagnostic.render()
    assert err.__cause__ is None and err.__suppress_context__


def test_error_positions_use_the_callers_offsets() -> None:
    # The formula starts at line 7, column 12 of a YAML file.
    err = _error("a &", source="pb.yaml", line=7, column=12)
    assert err.location == SourceLocation("pb.yaml", 7, 15)
    assert "after '&'" in err.message
    assert err.token == ""
    # On later lines the column is the column inside the text.
    err = _error("a\n  & & b", source="pb.yaml", line=3, column=9)
    assert err.location == SourceLocation("pb.yaml", 4, 5)
    assert "'&'" in err.message
    assert str(err).startswith("pb.yaml:4:5: error: ")


@pytest.mark.parametrize(
    ("text", "column", "token", "in_message"),
    [
        ("a b", 3, "b", "expected an operator between 'a' and 'b'"),
        ("G", 2, "", "after 'G'"),
        ("", 1, "", "empty"),
        ("a)", 2, ")", "unmatched ')'"),
        ("(a & b", 7, "", "missing ')' to close the '(' at <formula>:1:1"),
        ("a <-> b <-> c", 9, "<->", "'<->' does not chain"),
        ("x < y < z", 7, "<", "comparisons do not chain"),
        ("a ^ b", 3, "^", "xor"),
        ("a ⊻ b", 3, "⊻", "xor"),
        ("a xor b", 3, "xor", "xor"),
        ("a @ b", 3, "@", "unexpected character '@'"),
        ("one a", 5, "a", "expected '(' after 'one'"),
        ("a , b", 3, ",", "outside one(...)"),
        ("a & 3", 5, "3", "'3' is an integer term, not a formula"),
        ("x = (a & b)", 6, "a & b", "'a & b' is a formula"),
        ("x = true", 5, "true", "not an integer term"),
        ("(x + 1)' = 3", 1, "(x + 1)'", "only a variable can be primed"),
        ("x'' = 3", 1, "x''", "only a variable can be primed"),
        ("(X x) = 3", 2, "X x", "temporal formula"),
        ("a => b", 4, ">", "after '='"),
    ],
)
def test_error_messages(text: str, column: int, token: str, in_message: str) -> None:
    err = _error(text)
    assert err.location.column == column
    assert err.token == token
    assert in_message in err.message


def test_error_fix_hints() -> None:
    assert "one(a, b, c)" in _error("a ^ b").fix
    assert "'->'" in _error("a => b").fix
    assert "keyword" in _error("G = 3").fix
    assert "parentheses" in _error("a <-> b <-> c").fix


def test_deep_nesting_is_a_syntax_error_not_a_crash() -> None:
    err = _error("!" * 5000 + "a")
    assert "nests operators more than 100 deep" in err.message
    assert err.location.column == 101  # the operator 101 levels down
    parse("!" * 99 + "a")  # 100 levels: the limit (docs/playbook.md, Limits)
    assert "5000 digits" in _error("x = " + "1" * 5000).message


def test_error_pickles() -> None:
    err = _error("a &", source="f.yaml", line=2, column=3)
    copy = pickle.loads(pickle.dumps(err))
    assert (copy.message, copy.location, copy.token, copy.fix) == (
        err.message,
        err.location,
        err.token,
        err.fix,
    )


_ALPHABET = [*"ab xGFX!&|()'=<>-+1,#^@\n", "->", "<->", "one(", "□", "◇", "∧", "true"]


@given(st.lists(st.sampled_from(_ALPHABET), max_size=20).map("".join))
def test_never_leaks_a_lark_exception(text: str) -> None:
    try:
        result = parse(text)
    except FormulaSyntaxError as err:
        assert err.message
        assert err.location.line >= 1 and err.location.column >= 1
    else:
        assert isinstance(result, Formula)
        assert parse(to_ascii(result)) == result


def test_documented_examples_parse() -> None:
    docs = Path(__file__).resolve().parents[1] / "docs" / "formulas.md"
    block = docs.read_text("utf-8").split("## Examples", 1)[1].split("```text", 1)[1]
    lines = [line for line in block.split("```", 1)[0].splitlines() if line.strip()]
    assert len(lines) >= 5
    for line in lines:
        f = parse(line)
        assert parse(to_ascii(f)) == f
    assert parse(lines[0]) == Always(
        Iff(Var("SearchArea"), And((Var("TrackTargetBC"), Var("Fuel"), Var("Sensor"))))
    )


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a & b", False),
        ("X a", True),
        ("a -> X(b | c)", True),
        ("x = y + 1", False),
        ("x' = y + 1", True),
        ("a & (x = y' - 1)", True),
        ("G F (x < 3)", False),
        ("!(a <-> b) | x + 1 != 2", False),
    ],
)
def test_has_next(text: str, expected: bool) -> None:
    from playcall.ltl.ast import atoms, has_next, walk

    formula = parse(text)
    assert has_next(formula) is expected
    # the definition: an X node, or a variable mentioned under next
    assert expected == (
        any(isinstance(n, Next) for n in walk(formula)) or any(p for _, p in atoms(formula))
    )
