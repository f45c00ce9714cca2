"""Syntax and meaning of the Spectra, TLSF and LTLMoP exports, without those tools.

The Spectra and TLSF tools are not installed, so each exported text is checked by a
small parser of the subset the exporter emits (Lark grammars below, following Spectra's
and syfco's grammars: identifiers, keywords, operators and their precedences), which also
checks that every identifier used is declared. The parsed text is then *read back* into
a GR1Spec over the original variables -- one-hot TLSF signals and Spectra enum literals
``region = R_BC`` as the enum value ``R_BC`` -- and solved: same realizability and same
winning region as the original spec. That checks that each formula went to the right
section with the right temporal operator, including the initial copies of invariants.

LTLMoP's structured English is read back with the rules of LTLMoP's
``parseEnglishToLTL`` (its tense convention: "you are ..." / "do" / "always" are next
values in a safety sentence, "you were ..." current values, everything current in a
liveness sentence; "if and only if" is the requirement's biconditional) and checked the
same way.
"""

from __future__ import annotations

import dataclasses
import functools
import re
from pathlib import Path

import dd.cudd as cudd
import pytest
from lark import Lark, Token, Tree

from playcall.export import to_ltlmop, to_spectra, to_tlsf, unescape_name
from playcall.ltl.ast import (
    FALSE,
    TRUE,
    Compare,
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
from playcall.ltl.parser import parse
from playcall.pipeline import load_spec
from playcall.playbook import parse_playbook
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import GR1Spec, Part, SpecFormula
from playcall.synthesis import solve

from .support.randspec import random_spec
from .test_export_roundtrip import UNREALIZABLE, random_playbook_specs

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"

# --- TLSF -----------------------------------------------------------------------------------

TLSF_GRAMMAR = r"""
start: info main
info: "INFO" "{" "TITLE" ":" STRING "DESCRIPTION" ":" STRING "SEMANTICS" ":" semantics \
      "TARGET" ":" "Mealy" "}"
semantics: "Mealy" | "Mealy" "," "Strict"
main: "MAIN" "{" signals signals section* "}"
signals: signals_name "{" (ID ";")* "}"
!signals_name: "INPUTS" | "OUTPUTS"
section: section_name "{" (expr ";")* "}"
!section_name: "INITIALLY" | "PRESET" | "REQUIRE" | "ASSERT" | "ASSUME" | "GUARANTEE"
// syfco: unary operators bind tightest, then &&, ||, and -> / <-> share the loosest level
?expr: or_ | or_ IMP expr -> binary
IMP: "->" | "<->"
?or_: and_ | or_ "||" and_ -> or_
?and_: unary | and_ "&&" unary -> and_
?unary: atom | "!" unary -> not_ | "X" unary -> next_ | "G" unary -> globally
      | "F" unary -> finally_
?atom: ID -> var | "true" -> true | "false" -> false | "(" expr ")"
ID: /[A-Za-z_@][A-Za-z0-9_@']*/
STRING: /"([^"\\]|\\.)*"/
COMMENT: /\/\/[^\n]*/
%ignore COMMENT
%ignore /\s+/
"""


@functools.cache
def tlsf_parser() -> Lark:
    return Lark(TLSF_GRAMMAR, parser="lalr")


def tlsf_signal(name: str, spec: GR1Spec) -> Formula:
    """A TLSF signal as a formula over the spec's variables: a boolean or enum value is
    itself; the bit ``x@k`` of an integer is "bit k of x - low is set"."""
    m = re.fullmatch(r"(.+)@(\d+)", name)
    var = next((v for v in spec.variables if m and v.name == m.group(1)), None)
    if m is None or var is None or var.kind != "int":
        return Var(name)
    k = int(m.group(2))
    values = [v for v in range(var.low, var.high + 1) if ((v - var.low) >> k) & 1]
    return disj(Compare("=", IntVar(var.name), IntConst(v)) for v in values)


def tlsf_formula(tree: Tree[Token] | Token, spec: GR1Spec) -> Formula:
    assert isinstance(tree, Tree), tree
    kids = tree.children
    if tree.data == "var":
        return tlsf_signal(unescape_name(str(kids[0])), spec)
    if tree.data == "true":
        return TRUE
    if tree.data == "false":
        return FALSE
    if tree.data == "not_":
        return Not(tlsf_formula(kids[0], spec))
    if tree.data == "next_":
        return Next(tlsf_formula(kids[0], spec))
    if tree.data in ("globally", "finally_"):
        raise AssertionError(f"temporal operator {tree.data} inside a GR(1) body")
    if tree.data == "and_":
        return conj([tlsf_formula(kids[0], spec), tlsf_formula(kids[1], spec)])
    if tree.data == "or_":
        return disj([tlsf_formula(kids[0], spec), tlsf_formula(kids[1], spec)])
    if tree.data == "binary":
        left, right = tlsf_formula(kids[0], spec), tlsf_formula(kids[2], spec)
        return Implies(left, right) if str(kids[1]) == "->" else Iff(left, right)
    raise AssertionError(tree.data)


def strip_tlsf_temporal(tree: Tree[Token] | Token) -> tuple[str, Tree[Token] | Token]:
    """``("safety", φ)`` for ``G φ``, ``("liveness", φ)`` for ``G F φ``."""
    assert isinstance(tree, Tree) and tree.data == "globally"
    inner = tree.children[0]
    if isinstance(inner, Tree) and inner.data == "finally_":
        return "liveness", inner.children[0]
    return "safety", inner


def tlsf_to_spec(text: str, spec: GR1Spec) -> GR1Spec:
    tree = tlsf_parser().parse(text)
    main = next(t for t in tree.children if isinstance(t, Tree) and t.data == "main")
    declared: set[str] = set()
    parts: dict[Part, list[SpecFormula]] = {}
    for node in main.children:
        assert isinstance(node, Tree)
        if node.data == "signals":
            declared.update(str(t) for t in node.children[1:])
            continue
        name_node = node.children[0]
        assert isinstance(name_node, Tree)
        section = str(name_node.children[0])
        for expr in node.children[1:]:
            for token in expr.scan_values(lambda t: isinstance(t, Token) and t.type == "ID"):
                assert str(token) in declared, f"undeclared signal {token}"
            kind = "init"
            body: Tree[Token] | Token = expr
            if section in ("ASSUME", "GUARANTEE"):
                kind, body = strip_tlsf_temporal(expr)
            elif section in ("REQUIRE", "ASSERT"):
                kind = "safety"
            owner = "env" if section in ("INITIALLY", "REQUIRE", "ASSUME") else "sys"
            part: Part = f"{owner}_{kind}"  # type: ignore[assignment]
            parts.setdefault(part, []).append(SpecFormula(tlsf_formula(body, spec)))
    return rebuild(spec, parts)


def rebuild(spec: GR1Spec, parts: dict[Part, list[SpecFormula]]) -> GR1Spec:
    return GR1Spec(
        spec.name,
        spec.variables,
        **{
            p: tuple(parts.get(p, ()))
            for p in (
                "env_init",
                "env_safety",
                "env_liveness",
                "sys_init",
                "sys_safety",
                "sys_liveness",
            )
        },  # type: ignore[arg-type]
    )


def assert_same_game(spec: GR1Spec, back: GR1Spec) -> None:
    a, b = solve(spec), solve(back)
    assert a.realizable == b.realizable
    states = a.context.ranges([v.name for v in spec.variables])
    assert cudd.copy_bdd(b.winning, a.context.bdd) & states == a.winning & states


@functools.cache
def isr() -> GR1Spec:
    return load_spec(ISR).spec


def playbook_specs() -> list[tuple[str, GR1Spec]]:
    out = [("isr", isr())]
    out += [(p.stem, load_spec(p).spec) for p in UNREALIZABLE]
    out += [(s.name, s) for s in random_playbook_specs()[:20]]
    return out


CASES = playbook_specs()


@pytest.mark.parametrize("strict", [False, True], ids=["mealy", "strict"])
@pytest.mark.parametrize(("name", "spec"), CASES, ids=[c[0] for c in CASES])
def test_tlsf_parses_and_means_the_spec(name: str, spec: GR1Spec, strict: bool) -> None:
    text = to_tlsf(spec, strict=strict)
    assert ("SEMANTICS:   Mealy,Strict" in text) == strict
    assert_same_game(spec, tlsf_to_spec(text, spec))


@pytest.mark.parametrize("strict", [False, True], ids=["mealy", "strict"])
@pytest.mark.parametrize("seed", range(25))
def test_tlsf_of_random_specs_with_integers(seed: int, strict: bool) -> None:
    spec = random_spec(seed)
    assert_same_game(spec, tlsf_to_spec(to_tlsf(spec, strict=strict), spec))


def test_tlsf_initial_conditions_are_not_assumptions() -> None:
    text = to_tlsf(isr())
    assume = text[text.index("ASSUME {") : text.index("GUARANTEE {")]
    assert "Fuel && Sensor;" not in assume  # θe is in INITIALLY, not in ASSUME
    initially = text[text.index("INITIALLY {") : text.index("PRESET {")]
    assert "Fuel && Sensor;" in initially


# --- Spectra ------------------------------------------------------------------------------

SPECTRA_GRAMMAR = r"""
start: "module" ID decl* stmt*
decl: OWNER type ID ";"
OWNER: "env" | "sys"
type: "boolean" -> boolean | "Int" "(" INT ".." INT ")" -> int | "{" ID ("," ID)* "}" -> enum
stmt: KIND TEMPORAL expr ";"
KIND: "asm" | "gar"
TEMPORAL: "ini" | "alwEv" | "alw"
// Spectra: -> loosest, then <->, |, &, the comparisons, !
?expr: iff | iff "->" expr -> implies
?iff: or_ | or_ "<->" or_ -> iff
?or_: and_ | or_ "|" and_ -> or_
?and_: rel | and_ "&" rel -> and_
?rel: unary | unary CMP unary -> compare
?unary: atom | "!" unary -> not_
?atom: ID -> var | INT -> int_ | "true" -> true | "false" -> false
     | "next" "(" expr ")" -> next_ | "(" expr ")"
CMP: "=" | "!=" | "<=" | ">=" | "<" | ">"
ID: /[A-Za-z_][A-Za-z0-9_]*/
INT: /[0-9]+/
COMMENT: /\/\/[^\n]*/
%ignore COMMENT
%ignore /\s+/
"""

SPECTRA_KEYWORDS = {
    "module",
    "env",
    "sys",
    "next",
    "alw",
    "alwEv",
    "ini",
    "asm",
    "gar",
    "boolean",
    "Int",
    "true",
    "false",
    "G",
    "GF",
    "spec",
    "trans",
}


@functools.cache
def spectra_parser() -> Lark:
    return Lark(SPECTRA_GRAMMAR, parser="lalr")


class SpectraReader:
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.enums: dict[str, tuple[str, ...]] = {}
        self.declared: set[str] = set()

    def formula(self, tree: Tree[Token] | Token) -> Formula:
        assert isinstance(tree, Tree), tree
        kids = tree.children
        if tree.data == "var":
            name = unescape_name(str(kids[0]))
            assert str(kids[0]) in self.declared, f"undeclared {kids[0]}"
            return Var(name)
        if tree.data == "true":
            return TRUE
        if tree.data == "false":
            return FALSE
        if tree.data == "not_":
            return Not(self.formula(kids[0]))
        if tree.data == "next_":
            return Next(self.formula(kids[0]))
        if tree.data == "and_":
            return conj([self.formula(kids[0]), self.formula(kids[1])])
        if tree.data == "or_":
            return disj([self.formula(kids[0]), self.formula(kids[1])])
        if tree.data == "implies":
            return Implies(self.formula(kids[0]), self.formula(kids[1]))
        if tree.data == "iff":
            return Iff(self.formula(kids[0]), self.formula(kids[1]))
        if tree.data == "compare":
            return self.compare(kids[0], str(kids[1]), kids[2])
        raise AssertionError(tree.data)

    def compare(self, left: Tree[Token] | Token, op: str, right: Tree[Token] | Token) -> Formula:
        def name_of(t: Tree[Token] | Token) -> tuple[str, bool] | None:
            assert isinstance(t, Tree)
            if t.data == "next_":
                inner = name_of(t.children[0])
                return None if inner is None else (inner[0], True)
            if t.data == "var":
                return str(t.children[0]), False
            return None

        lhs, rhs = name_of(left), name_of(right)
        if lhs is not None and rhs is not None and lhs[0] in self.enums:
            values = self.enums[lhs[0]]
            assert rhs[0] in values and op in ("=", "!=")
            lit: Formula = Var(unescape_name(rhs[0]))
            lit = Next(lit) if lhs[1] else lit
            return lit if op == "=" else Not(lit)
        terms: list[IntConst | IntVar] = []
        for side, named in ((left, lhs), (right, rhs)):
            assert isinstance(side, Tree)
            if side.data == "int_":
                terms.append(IntConst(int(str(side.children[0]))))
            else:
                assert named is not None
                terms.append(IntVar(unescape_name(named[0]), named[1]))
        return Compare(op, terms[0], terms[1])  # type: ignore[arg-type]


def spectra_to_spec(text: str, spec: GR1Spec) -> GR1Spec:
    tree = spectra_parser().parse(text)
    reader = SpectraReader(spec)
    parts: dict[Part, list[SpecFormula]] = {}
    for node in tree.children:
        if isinstance(node, Token):  # the module name
            continue
        if node.data == "decl":
            kind, name = node.children[1], str(node.children[2])
            assert name not in SPECTRA_KEYWORDS
            reader.declared.add(name)
            assert isinstance(kind, Tree)
            if kind.data == "enum":
                values = tuple(str(v) for v in kind.children)
                assert not set(values) & SPECTRA_KEYWORDS
                reader.enums[name] = values
            continue
        word, temporal, expr = (node.children[0], node.children[1], node.children[2])
        owner = "env" if str(word) == "asm" else "sys"
        kind_name = {"ini": "init", "alw": "safety", "alwEv": "liveness"}[str(temporal)]
        part: Part = f"{owner}_{kind_name}"  # type: ignore[assignment]
        parts.setdefault(part, []).append(SpecFormula(reader.formula(expr)))
    return rebuild(spec, parts)


@pytest.mark.parametrize(("name", "spec"), CASES, ids=[c[0] for c in CASES])
def test_spectra_parses_and_means_the_spec(name: str, spec: GR1Spec) -> None:
    assert_same_game(spec, spectra_to_spec(to_spectra(spec), spec))


NONNEGATIVE = [s for s in map(random_spec, range(60)) if all(v.low >= 0 for v in s.variables)]


@pytest.mark.parametrize("index", range(15))
def test_spectra_of_random_specs_with_integers(index: int) -> None:
    spec = NONNEGATIVE[index]
    assert_same_game(spec, spectra_to_spec(to_spectra(spec), spec))


# --- LTLMoP -------------------------------------------------------------------------------

_PHRASE = re.compile(r"(you (?:are|were)(?: not)? (?:in|sensing|activating))")


class LTLMoPReader:
    """LTLMoP's sentence rules, for the sentences the exporter writes."""

    def __init__(self, spec: GR1Spec, text: str) -> None:
        self.spec = spec

        def block(header: str) -> list[str]:
            lines = text.splitlines()
            start = next(i for i, ln in enumerate(lines) if ln.startswith(header))
            out: list[str] = []
            for ln in lines[start + 1 :]:
                if not ln.strip():
                    break
                if not ln.startswith("#"):
                    out.append(ln.split(",")[0].strip())
            return out

        self.sensors = block("Sensors:")
        self.robot = block("Actions:") + block("Customs:")

    def words(self, text: str, nxt: bool) -> str:
        """LTLMoP's replaceLogicOp, plus next() on every proposition when ``nxt``."""
        out = []
        for token in re.findall(r"[\w.]+|[()]", text):
            if token == "and":
                out.append("&")
            elif token == "or":
                out.append("|")
            elif token == "not":
                out.append("!")
            elif token in ("(", ")"):
                out.append(token)
            else:
                name = unescape_name(token)
                out.append(f"(X {name})" if nxt else name)
        return " ".join(out)

    def condition(self, text: str, safety: bool) -> str:
        pieces = [p for p in _PHRASE.split(text) if p.strip()]
        out = ""
        for phrase, body in zip(pieces[::2], pieces[1::2], strict=True):
            body = body.strip()
            connector = ""
            m = re.match(r"(.*) (and|or)$", body)
            if m:
                body, connector = m.group(1), {"and": "&", "or": "|"}[m.group(2)]
            nxt = safety and " are " in phrase
            formula = f"({self.words(body, nxt)})"
            if " not " in phrase:
                formula = f"!{formula}"
            out += f"{formula} {connector} "
        return out

    def requirement(self, text: str) -> tuple[str, str]:
        low = text.lower()
        for prefix in (
            "infinitely often do ",
            "infinitely often sense ",
            "infinitely often ",
            "visit ",
        ):
            if low.startswith(prefix):
                return "liveness", self.words(text[len(prefix) :], False)
        for prefix in ("always ", "do ", "sense "):
            if low.startswith(prefix):
                return "safety", self.words(text[len(prefix) :], True)
        raise AssertionError(f"unknown requirement {text!r}")

    def owner(self, formula: Formula) -> str:
        from playcall.ltl.ast import names

        return "env" if names(formula) <= {unescape_name(s) for s in self.sensors} else "sys"

    def sentence(self, line: str) -> tuple[Part, Formula]:
        if line.startswith("Env starts with "):
            rest = line[len("Env starts with ") :]
            if rest == "false":
                return "env_init", conj(Not(Var(unescape_name(s))) for s in self.sensors)
            return "env_init", parse(self.words(rest, False))
        if line.startswith("Robot starts"):
            m = re.fullmatch(r"Robot starts(?: in (\w+))?(?: with (.+))?", line)
            assert m is not None, line
            parts: list[Formula] = []
            if m.group(1):
                parts.append(Var(unescape_name(m.group(1))))
            if m.group(2) == "false":
                parts.extend(Not(Var(unescape_name(r))) for r in self.robot)
            elif m.group(2):
                parts.append(parse(self.words(m.group(2), False)))
            return "sys_init", conj(parts)
        m = re.fullmatch(r"If (.+) then (.+)", line)
        iff = re.fullmatch(r"(.+) if and only if (.+)", line)
        if m:
            kind, req = self.requirement(m.group(2))
            cond = self.condition(m.group(1), kind == "safety")
            formula = parse(f"({cond}) -> ({req})")
        elif iff:
            kind, req = self.requirement(iff.group(1))
            cond = self.condition(iff.group(2), kind == "safety")
            formula = parse(f"({cond}) <-> ({req})")
        else:
            kind, req = self.requirement(line)
            formula = parse(req)
        requirement = parse(req)
        owner = self.owner(requirement)
        part: Part = f"{owner}_{kind}"  # type: ignore[assignment]
        return part, formula


def ltlmop_to_spec(text: str, spec: GR1Spec) -> GR1Spec:
    reader = LTLMoPReader(spec, text)
    body = text[text.index("Spec:") :].splitlines()[1:]
    parts: dict[Part, list[SpecFormula]] = {}
    for line in body:
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        assert not line.startswith("[]"), f"an LTL line: {line}"
        part, formula = reader.sentence(line)
        parts.setdefault(part, []).append(SpecFormula(formula))
    return rebuild(spec, parts)


ENGLISH_CASES = [c for c in CASES if not any(v.name == "behavior" for v in c[1].variables)]


@pytest.mark.parametrize(("name", "spec"), ENGLISH_CASES, ids=[c[0] for c in ENGLISH_CASES])
def test_ltlmop_english_means_the_spec(name: str, spec: GR1Spec) -> None:
    text = to_ltlmop(spec)
    assert "line(s) are LTL" not in text  # every playbook formula has an English form
    assert_same_game(spec, ltlmop_to_spec(text, spec))


def test_ltlmop_sections_and_isr_sentences() -> None:
    loaded = load_spec(ISR)
    text = to_ltlmop(loaded.spec, playbook=loaded.playbook)
    for heading in (
        "======== SETTINGS ========",
        "Actions:",
        "CompileOptions:",
        "Customs:",
        "RegionFile:",
        "Sensors:",
        "======== SPECIFICATION ========",
        "Spec:",
    ):
        assert heading in text
    assert "Robot starts in R_o with false" in text
    assert (
        "Do SearchArea if and only if you are in R_BC and TrackTargetBC and Fuel and Sensor "
        "and you are not sensing Target or you are in R_F and SearchForest" in text
    )
    assert "If you were in R_CS then always R_CS or R_o" in text
    assert "If you are not sensing Fuel then infinitely often do Refuel" in text
    assert "# Regions: pc_isr_2d_demo.regions must define R_o, R_CS, R_BC, R_F" in text
    assert "#   R_CS adjacent to R_o" in text


def test_ltlmop_falls_back_to_ltl_for_exclusive_behaviors() -> None:
    specs = [s for s in random_playbook_specs() if any(v.name == "behavior" for v in s.variables)]
    assert specs
    text = to_ltlmop(specs[0])
    assert "line(s) are LTL" in text
    assert "# LTL (no structured-English form):" in text
    assert re.search(r"^\[\]\(", text, re.M)


def test_ltlmop_writes_ltl_for_names_its_parser_splits() -> None:
    """A proposition containing 'sensed' would be cut by LTLMoP's condition splitter."""
    spec = isr()
    renamed = dataclasses.replace(
        spec,
        variables=tuple(
            dataclasses.replace(v, name="TargetSensed") if v.name == "Target" else v
            for v in spec.variables
        ),
    )
    from playcall.ltl.ast import Formula as F

    def rename(f: F) -> F:
        from playcall.ltl.rewrite import map_children

        if isinstance(f, Var) and f.name == "Target":
            return Var("TargetSensed")
        return map_children(f, rename)

    renamed = dataclasses.replace(
        renamed,
        **{
            p: tuple(dataclasses.replace(sf, formula=rename(sf.formula)) for sf in fs)
            for p, fs in spec.parts()
        },  # type: ignore[arg-type]
    )
    text = to_ltlmop(renamed)
    assert "line(s) are LTL" in text
    assert "TargetSensed" in text
    english = [ln for ln in text.splitlines() if ln.startswith(("If ", "Do "))]
    assert not any("TargetSensed" in ln for ln in english)


def test_keyword_playbook_exports_parse() -> None:
    playbook = parse_playbook(KEYWORD_PLAYBOOK, "keywords.yaml")
    spec = compile_playbook(playbook)
    assert_same_game(spec, spectra_to_spec(to_spectra(spec), spec))
    assert_same_game(spec, tlsf_to_spec(to_tlsf(spec), spec))
    assert_same_game(spec, ltlmop_to_spec(to_ltlmop(spec), spec))


KEYWORD_PLAYBOOK = """\
playbook: keywords
vehicles: [v1]
hub: env
regions: {env: {}, sys: {}}
adjacency: star
behaviors:
  next: {task: AreaSearchTask}
  module: {task: LoiterTask}
sensors:
  alw: {kind: health}
  ini: {kind: mission}
plays:
  asm: {behavior_1: next, region_1: sys, mission_sensor: ini, behavior_2: module,
        region_2: env, health: [alw]}
"""
