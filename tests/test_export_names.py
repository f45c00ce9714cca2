"""The escaping scheme of the exporters, keyword clashes, and the errors of specs a
target cannot express."""

from __future__ import annotations

import dataclasses
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from playcall.errors import InputError
from playcall.export import (
    export_spec,
    parse_structuredslugs,
    to_ltlmop,
    to_spectra,
    to_structuredslugs,
    to_tlsf,
    unescape_name,
)
from playcall.export.ltlmop import SCHEME as LTLMOP
from playcall.export.names import NameTable, escape_always
from playcall.export.spectra import SCHEME as SPECTRA
from playcall.export.structuredslugs import SCHEME as SLUGS
from playcall.export.tlsf import SCHEME as TLSF
from playcall.ltl.ast import Compare, IntConst, IntVar, Next, Var
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import GR1Spec, SpecFormula, Variable
from playcall.synthesis import solve

from .test_export_syntax import KEYWORD_PLAYBOOK

IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


@given(st.text(max_size=30))
def test_escaping_is_reversible_and_gives_identifiers(name: str) -> None:
    escaped = escape_always(name)
    assert IDENT.fullmatch(escaped)
    assert unescape_name(escaped) == name


@given(st.text(max_size=12), st.text(max_size=12))
def test_escaping_is_injective(a: str, b: str) -> None:
    if a != b:
        assert escape_always(a) != escape_always(b)


@pytest.mark.parametrize(
    ("name", "escaped"),
    [
        ("next", "pc_next"),
        ("isr-demo", "pc_isr_2d_demo"),
        ("x@0.0.3", "pc_x_40_0_2e_0_2e_3"),
        ("pc_x", "pc_pc__x"),
        ("a_2d_", "pc_a__2d__"),
        ("R_BC", "pc_R__BC"),
    ],
)
def test_escaping_examples(name: str, escaped: str) -> None:
    assert escape_always(name) == escaped
    assert unescape_name(escaped) == name


def test_unescaped_names_pass_through_and_bad_escapes_are_rejected() -> None:
    assert unescape_name("Fuel") == "Fuel"
    for bad in ("pc_a_zz_", "pc_a_2d", "pc_a.b"):
        with pytest.raises(ValueError):
            unescape_name(bad)


@pytest.mark.parametrize(
    ("scheme", "escaped", "kept"),
    [
        (
            SPECTRA,
            [
                "module",
                "env",
                "sys",
                "next",
                "alw",
                "alwEv",
                "GF",
                "Int",
                "boolean",
                "asm",
                "gar",
                "ini",
                "x-y",
                "pc_a",
            ],
            ["Fuel", "R_BC", "region", "Next"],
        ),
        (TLSF, ["G", "F", "X", "U", "W", "INPUTS", "true", "x.y"], ["next", "module", "Go"]),
        (SLUGS, ["TRUE", "FALSE", "X", "next", "F", "G", "x@1", "a-b"], ["x.y", "module", "true"]),
        (
            LTLMOP,
            [
                "if",
                "If",
                "then",
                "do",
                "Visit",
                "and",
                "NOT",
                "robot",
                "bit0",
                "BIT12",
                "starts",
                "e",
                "s",
            ],
            ["Fuel", "R_BC", "Target", "bitter"],
        ),
    ],
    ids=lambda s: getattr(s, "target", ""),
)
def test_keywords_of_each_target(scheme: object, escaped: list[str], kept: list[str]) -> None:
    from playcall.export.names import NameScheme

    assert isinstance(scheme, NameScheme)
    for name in escaped:
        assert scheme.escape(name) == escape_always(name), name
    for name in kept:
        assert scheme.escape(name) == name, name


def keyword_spec() -> GR1Spec:
    return compile_playbook(parse_playbook(KEYWORD_PLAYBOOK, "keywords.yaml"))


def test_a_playbook_may_use_target_keywords() -> None:
    spec = keyword_spec()
    names = {v.name for v in spec.variables}
    assert {"next", "module", "asm", "alw", "ini"} <= names
    assert solve(spec).realizable


def test_spectra_escapes_keywords_consistently() -> None:
    spec = keyword_spec()
    text = to_spectra(spec)
    assert "sys boolean pc_next;" in text
    assert "sys boolean pc_module;" in text
    assert "env boolean pc_asm;" in text
    assert "sys {pc_env, pc_sys} region;" in text
    assert "gar alw pc_next <-> " in text
    # 'next' appears only as Spectra's operator next(...); every other use is escaped
    body = "\n".join(ln for ln in text.splitlines() if not ln.startswith("//"))
    assert re.findall(r"\bnext\b(?!\()", body) == []
    # every identifier maps back to a name of the spec (or a keyword of Spectra)
    spec_names = {v.name for v in spec.variables} | {"env", "sys"}
    for word in set(re.findall(r"\bpc_\w+", body)):
        assert unescape_name(word) in spec_names | {"keywords"}
    # the header lists the escaped names
    assert "//   pc_next = next" in text


def test_one_scheme_per_file_and_only_where_needed() -> None:
    spec = keyword_spec()
    tlsf = to_tlsf(spec)
    assert "next;" in tlsf and "pc_next" not in tlsf  # 'next' is no TLSF keyword
    slugs = to_structuredslugs(spec)
    assert "pc_next" in slugs and "module" in slugs  # 'next' is a slugs keyword
    back = parse_structuredslugs(slugs)
    assert {unescape_name(v.name) for v in back.variables} == {v.name for v in spec.variables}


def test_ltlmop_escapes_words_of_its_grammar() -> None:
    playbook = KEYWORD_PLAYBOOK.replace("alw:", "Visit:").replace("[alw]", "[Visit]")
    spec = compile_playbook(parse_playbook(playbook, "keywords.yaml"))
    text = to_ltlmop(spec)
    assert "pc_Visit, 1" in text
    assert re.search(r"^pc_next, 1$", text, re.M)
    assert "If you are sensing asm and pc_Visit then" in text


def test_case_insensitive_targets_detect_clashes() -> None:
    table = NameTable(LTLMOP)
    table.add("Fuel")
    with pytest.raises(InputError, match="would both be written"):
        table.add("fuel")


# --- what a target cannot express ------------------------------------------------------------

ASSUMPTION_OVER_OUTPUT = KEYWORD_PLAYBOOK + 'assumptions:\n  - "G (next -> ini)"\n'


def test_an_assumption_over_outputs_without_next_is_rejected() -> None:
    spec = compile_playbook(parse_playbook(ASSUMPTION_OVER_OUTPUT, "a.yaml"))
    for fmt in ("structuredslugs", "slugsin", "spectra", "tlsf", "ltlmop"):
        with pytest.raises(InputError) as info:
            export_spec(spec, fmt)
        diag = info.value.diagnostics[0]
        assert diag.code == "export-env-uses-output"
        assert "assumption:1:safety" in diag.message
        assert diag.location.file == "a.yaml" and diag.location.line > 0


def test_ltlmop_rejects_integers_and_spectra_negative_ranges() -> None:
    spec = GR1Spec(
        "ints",
        (Variable("x", "env", "int", -1, 2), Variable("y", "sys")),
        sys_safety=(SpecFormula(Compare("=", IntVar("x", True), IntConst(0))),),
    )
    with pytest.raises(InputError, match="integer"):
        to_ltlmop(spec)
    with pytest.raises(InputError, match="start at 0"):
        to_spectra(spec)
    shifted = dataclasses.replace(
        spec, variables=(Variable("x", "env", "int", 0, 2), Variable("y", "sys"))
    )
    assert "env Int(0..2) x;" in to_spectra(shifted)
    assert "gar alw next(x) = 0;" in to_spectra(shifted)


def test_nested_temporal_operators_are_rejected() -> None:
    spec = GR1Spec(
        "nested",
        (Variable("a", "env"), Variable("b", "sys")),
        sys_safety=(SpecFormula(Next(Next(Var("b"))), label="bad"),),
    )
    with pytest.raises(InputError, match="next operator inside a next operator"):
        to_structuredslugs(spec)


def test_env_liveness_over_next_outputs_only_in_the_slugs_formats() -> None:
    """slugs reads an environment goal over next outputs (a goal on the step); the other
    targets do not get one."""
    spec = GR1Spec(
        "live",
        (Variable("a", "env"), Variable("b", "sys")),
        env_liveness=(SpecFormula(Next(Var("b")), label="bad"),),
    )
    with pytest.raises(InputError, match="next value of the output"):
        to_tlsf(spec)
    assert "[ENV_LIVENESS]\nb'" in to_structuredslugs(spec, header=False)
    back = parse_structuredslugs(to_structuredslugs(spec), "<live>")
    assert back.env_liveness[0].formula == Next(Var("b"))
    assert solve(back).realizable == solve(spec).realizable
