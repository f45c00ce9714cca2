"""The precedence-climbing parser of boolean slugs formulas builds the LALR parser's trees.

``_boolean_tree`` is the fast path of the slugs import; the Lark grammar stays the
reference (and produces every error message). Random token sequences, valid or not, must
give either no tree or exactly the tree the LALR parser gives.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lark import Token, Tree
from lark.exceptions import UnexpectedInput

from playcall.errors import InputError
from playcall.export import parse_structuredslugs
from playcall.export.slugs_import import (
    _boolean_tree,
    _LineError,
    _parser,
    _Reader,
    _tokenize,
)
from playcall.spec.model import Variable

WORDS = [
    "a", "b'", "c", "TRUE", "FALSE", "X", "n", "n'", "3", "0",
    "&", "|", "^", "->", "<->", "!", "(", ")", "[", "]", "()",
    "=", "<", "+", "-", "!=",
]  # fmt: skip


def reader() -> _Reader:
    r = _Reader("<test>", "structuredslugs")
    for var in (
        Variable("a", "env"),
        Variable("b", "sys"),
        Variable("c", "sys"),
        Variable("n", "sys", "int", 0, 5),
    ):
        r.by_name[var.name] = var
    return r


def lalr(text: str) -> Tree[Token] | None:
    try:
        return _parser().parse(_tokenize(text, 1, reader()))
    except UnexpectedInput:
        return None


def depth(tree: Tree[Token]) -> int:
    return 1 + max((depth(c) for c in tree.children if isinstance(c, Tree)), default=0)


def fast_tree(text: str) -> Tree[Token] | None:
    """The fast path's tree, after checking the depth it reports."""
    parsed = _boolean_tree(_tokenize(text, 1, reader()))
    if parsed is None:
        return None
    tree, reported = parsed
    assert reported == depth(tree), text
    return tree


def boolean_formulas() -> st.SearchStrategy[str]:
    atoms = st.sampled_from(["a", "b'", "c", "TRUE", "FALSE"])
    return st.recursive(
        atoms,
        lambda inner: st.one_of(
            st.tuples(st.sampled_from(["!", "X ", "()"]), inner).map("".join),
            inner.map(lambda f: f"X({f})"),
            st.tuples(inner, st.sampled_from(["&", "|", "^", "->", "<->"]), inner).map(" ".join),
            inner.map(lambda f: f"({f})"),
            inner.map(lambda f: f"[{f}]"),
        ),
        max_leaves=12,
    )


@settings(max_examples=400, deadline=None)
@given(boolean_formulas())
def test_boolean_formulas_take_the_fast_path_and_get_the_lalr_tree(text: str) -> None:
    fast = fast_tree(text)
    assert fast is not None, text
    assert fast == _parser().parse(_tokenize(text, 1, reader())), text


@settings(max_examples=600, deadline=None)
@given(st.lists(st.sampled_from(WORDS), min_size=1, max_size=12))
def test_any_token_sequence_gets_no_tree_or_the_lalr_tree(words: list[str]) -> None:
    text = " ".join(words)
    try:
        fast = fast_tree(text)
    except _LineError:  # '[ ]' (LTL's always) is refused before parsing
        return
    if fast is not None:
        assert fast == lalr(text), text


def test_left_grouping_and_precedence() -> None:
    tree = fast_tree("a -> c -> !b' <-> a | c & X a")
    assert tree is not None
    assert tree.data == "iff"
    left, right = tree.children
    assert isinstance(left, Tree) and left.data == "implies"
    assert isinstance(left.children[0], Tree) and left.children[0].data == "implies"
    assert isinstance(right, Tree) and right.data == "or_"
    assert isinstance(right.children[1], Tree) and right.children[1].data == "and_"


def test_integers_and_errors_leave_the_fast_path() -> None:
    for text in ("n = 3", "a & (n' < n + 1)", "a &", "(a", "a b"):
        assert fast_tree(text) is None, text


def test_brackets_deeper_than_the_limit_go_to_the_lalr_parser() -> None:
    text = "(" * 150 + "a" + ")" * 150
    tokens = _tokenize(text, 1, reader())
    assert _boolean_tree(tokens) is None
    assert _parser().parse(tokens) == Tree("boolvar", [tokens[150]])


@pytest.mark.parametrize(
    "line",
    [
        "!" * 120 + "b'",
        " & ".join(["b'"] + ["a"] * 120),
        "(" * 120 + "b'" + " & a)" * 120,
        "!" * 120 + "(n' = 1)",
    ],
    ids=["not-chain", "and-chain", "bracketed-and-chain", "integer-line"],
)
def test_the_depth_limit_holds_on_both_paths(line: str) -> None:
    text = f"[INPUT]\na\n[OUTPUT]\nb\nn:0...3\n[SYS_TRANS]\n{line}\n"
    with pytest.raises(InputError, match="nests operators more than 100 deep") as caught:
        parse_structuredslugs(text, "deep.structuredslugs")
    assert "deep.structuredslugs:7" in str(caught.value)


def test_the_worst_nesting_of_precedence_levels_does_not_recurse_too_deep() -> None:
    line = "a <-> b' -> c ^ a | b' & (" * 31 + "a" + ")" * 31
    assert fast_tree(line) is not None
    deeper = "a <-> b' -> c ^ a | b' & (" * 400 + "a" + ")" * 400
    assert fast_tree(deeper) is None  # the LALR parser takes it
