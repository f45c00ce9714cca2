"""Import slugs specifications (``.structuredslugs`` and ``.slugsin``) as a :class:`GR1Spec`.

Two formats, both from the slugs GR(1) synthesizer (Ehlers and Raman):

* ``.structuredslugs``: sections ``[INPUT] [OUTPUT] [ENV_INIT] [SYS_INIT] [ENV_TRANS]
  [SYS_TRANS] [ENV_LIVENESS] [SYS_LIVENESS]``; ``#`` comments; variables ``x`` (boolean)
  or ``x:0...7`` (integer range, both bounds included); one infix formula per line (the
  lines of a section are conjoined, each liveness line is one □◇ goal). Formula syntax as
  in slugs' ``StructuredSlugsParser`` (``tools/StructuredSlugsParser/grammar.wi``):
  ``! ~``, ``& && /\\``, ``| || \\/``, ``^``, ``-> -->``, ``<-> <-->``, ``TRUE FALSE``,
  postfix ``'`` (next value), prefix ``X`` / ``next`` / ``()`` (next of a subformula),
  ``( )`` and ``[ ]`` brackets (a line that *starts* with ``[`` is a section header, as in
  slugs), comparisons ``= != < <= > >=`` between integer terms built
  from integer variables, numerals and ``+`` / ``-``. Precedence, loosest first:
  ``<->``, ``->``, ``^``, ``|``, ``&``, unary. Like slugs, every binary operator groups to
  the *left*: ``a -> b -> c`` is ``(a -> b) -> c``. A line that is already in slugs'
  prefix notation (``| ! a b``) is accepted as such, as slugs' own compiler does.
  ``0`` and ``1`` are accepted as constants where a formula is expected.
* ``.slugsin``: slugs' internal format: the same sections, boolean variables only,
  formulas in Polish (prefix) notation with ``! & | ^``, constants ``1`` ``0``, primed
  variables, and memory buffers ``$ N f0 ... fN-1`` (the value is the last formula) whose
  members may refer to earlier members with ``? i``. Integer variables compiled by slugs
  appear as their bits (``x@0.0.7``, ``x@1``, ...) and are imported as booleans.

Which values each section may mention follows slugs (``synthesisContextBasics.cpp``):
``[ENV_INIT]`` current inputs only; ``[SYS_INIT]`` current inputs and outputs;
``[ENV_TRANS]`` anything but next outputs; ``[SYS_TRANS]``, ``[ENV_LIVENESS]`` and
``[SYS_LIVENESS]`` anything. A liveness line with next values is a predicate on the step
(current values, next inputs, next outputs): □◇ of it holds when infinitely many steps
satisfy it, and an ``[ENV_LIVENESS]`` line over next outputs is one the system's own moves
can keep or break (the solver handles it, see :mod:`playcall.synthesis.gr1`; playbooks
have no liveness over next values at all). Integer arithmetic is exact (as slugs'
bit-vector encoding: ``x' = x + 1`` is false when ``x`` is at its maximum), and integer
variables get their declared range, which slugs enforces with "variable limits" in the
owner's INIT and TRANS.

Transition lines without a next value ("current-state" TRANS lines)
------------------------------------------------------------------------
In slugs a ``[SYS_TRANS]`` line is a conjunct of the transition relation ρs(s, x', y').
A line with no prime, e.g. genbuf's ``(EMPTY -> !(DEQ))``, constrains only the *pre*-state
s of every transition. In :class:`GR1Spec`, by contrast, a safety body without ``Next`` is
an *invariant*: it is checked on every next state and, through the initial condition, on
the initial state. The two readings are close but not identical:

* slugs requires φ at every state the play leaves, that is at every state of an infinite
  play, the initial one included (the initial state must be winning, and a state that
  violates φ has no legal system move). In that sense the invariant reading is right.
* They differ where the *opponent* has no legal move. slugs computes the controllable
  predecessor ∀x'. ρe → ∃y'. ρs ∧ Z'; at a state where ρe has no successor the system
  wins whatever φ says, so slugs lets the system enter such a state even if it violates φ
  (and forgives φ in the initial state if the environment is stuck there). The invariant
  reading forbids entering it. Symmetrically for ``[ENV_TRANS]``.
* An ``[ENV_TRANS]`` line over current *outputs* (allowed in slugs) has no invariant
  reading at all: ◯φ would mention next outputs, which environment safety may not.

Hence the faithful encoding keeps slugs' meaning literally: such a line becomes the
transition constraint ``φ ∧ ◯⊤`` (:func:`pre_state`): the body mentions ``Next``, so by
the GR1Spec convention it is a constraint on (current, next) pairs, and ``◯⊤`` adds
nothing to its meaning, which is exactly "φ holds in the pre-state". This is the default,
``current_state="exact"``. :func:`strip_pre_state` recognizes the marker (exporters back
to slugs should print φ alone). ``current_state="invariant"`` stores φ unchanged (the
GR1Spec invariant: ◯φ plus φ initially) where that is expressible, i.e. for system lines
and environment lines over inputs only; it gives the same realizability whenever neither
player can be left without a legal move (true of every shipped benchmark; the tests show
a small spec where the two readings disagree and slugs' answer is the exact one's).

The engine (:func:`playcall.symbolic.build_game`) classifies safety bodies with
:func:`~playcall.ltl.ast.has_next`, which sees the ``◯⊤`` conjunct, so it solves the exact
reading. Anything that simplifies ``Next(TRUE)`` away before that classification would
silently switch to the invariant reading; an explicit "pre-state" marker in GR1Spec
would be more robust than this syntactic one.

The formula grammar is a Lark (LALR) grammar string in this module rather than a
``.lark`` file, so that it ships without a package-data entry. Errors are
:class:`~playcall.errors.InputError` with file, line, column, the section, and a fix;
every problem of a file is reported at once.

Why one module of this size: the structuredslugs and slugsin readers share one
expression parser and one set of diagnostics.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeAlias

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedEOF, UnexpectedInput, UnexpectedToken
from lark.lexer import Lexer

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.limits import CODE as LIMIT_CODE
from playcall.limits import (
    LIMITS_DOC,
    MAX_FORMULA_DEPTH,
    MAX_FORMULA_NODES,
    MAX_INT_DIGITS,
    MAX_SLUGS_BYTES,
    long_digits,
    read_text,
    tree_depth,
)
from playcall.ltl.ast import (
    FALSE,
    TRUE,
    And,
    Arith,
    Compare,
    CompareOp,
    Const,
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
    conj,
    disj,
    has_next,
    names,
)
from playcall.spec.model import GR1Spec, Part, Provenance, SpecFormula, Variable

__all__ = [
    "FORMATS",
    "SECTIONS",
    "CurrentState",
    "load_slugs",
    "parse_slugsin",
    "parse_structuredslugs",
    "pre_state",
    "strip_pre_state",
]

CurrentState: TypeAlias = Literal["exact", "invariant"]
Section: TypeAlias = Literal[
    "INPUT",
    "OUTPUT",
    "ENV_INIT",
    "SYS_INIT",
    "ENV_TRANS",
    "SYS_TRANS",
    "ENV_LIVENESS",
    "SYS_LIVENESS",
]
SECTIONS: tuple[Section, ...] = (
    "INPUT",
    "OUTPUT",
    "ENV_INIT",
    "SYS_INIT",
    "ENV_TRANS",
    "SYS_TRANS",
    "ENV_LIVENESS",
    "SYS_LIVENESS",
)
_PART: dict[str, Part] = {
    "ENV_INIT": "env_init",
    "SYS_INIT": "sys_init",
    "ENV_TRANS": "env_safety",
    "SYS_TRANS": "sys_safety",
    "ENV_LIVENESS": "env_liveness",
    "SYS_LIVENESS": "sys_liveness",
}
FORMATS: dict[str, str] = {".structuredslugs": "structuredslugs", ".slugsin": "slugsin"}
_MAX_DIAGNOSTICS = 50

# --- the current-state marker --------------------------------------------------------

_NEXT_TRUE = Next(TRUE)


def pre_state(formula: Formula) -> Formula:
    """``φ ∧ ◯⊤``: φ as a constraint on the pre-state of every transition (slugs' meaning
    of a TRANS line without primes). The conjunct ``◯⊤`` is semantically void; it makes the
    body a transition constraint under the GR1Spec convention instead of an invariant."""
    return And((formula, _NEXT_TRUE))


def strip_pre_state(formula: Formula) -> tuple[Formula, bool]:
    """``(φ, True)`` if ``formula`` was built by :func:`pre_state`, else ``(formula,
    False)``."""
    if isinstance(formula, And) and formula.args and formula.args[-1] == _NEXT_TRUE:
        rest = formula.args[:-1]
        return (rest[0] if len(rest) == 1 else And(rest)), True
    return formula, False


# --- errors ----------------------------------------------------------------------------


class _LineError(Exception):
    """A problem in one line; turned into a Diagnostic with the line's location."""

    def __init__(self, column: int, message: str, fix: str = "", code: str = "") -> None:
        super().__init__(message)
        self.column = column
        self.message = message
        self.fix = fix
        self.code = code


@dataclass
class _Reader:
    """State shared by both formats: where we are, what was declared, what went wrong."""

    source: str
    fmt: str
    variables: list[Variable] = field(default_factory=list)
    by_name: dict[str, Variable] = field(default_factory=dict)
    parts: dict[Part, list[SpecFormula]] = field(default_factory=dict)
    diagnostics: list[Diagnostic] = field(default_factory=list)

    def error(
        self, line: int, column: int, message: str, fix: str = "", code: str = "", field: str = ""
    ) -> None:
        if len(self.diagnostics) < _MAX_DIAGNOSTICS:
            loc = SourceLocation(self.source, line, column, field)
            self.diagnostics.append(Diagnostic(loc, message, fix, code))

    def declare(self, var: Variable, line: int, column: int) -> None:
        if var.name in self.by_name:
            self.error(
                line,
                column,
                f"variable {var.name!r} is declared twice",
                "give every input and output a distinct name",
                "duplicate-variable",
            )
            return
        self.by_name[var.name] = var
        self.variables.append(var)

    def suggest(self, name: str) -> str:
        close = difflib.get_close_matches(name, list(self.by_name), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        return hint + "declare every variable under [INPUT] or [OUTPUT] before using it"


def _section_lines(text: str, reader: _Reader) -> Iterator[tuple[Section, int, int, str]]:
    """Yield ``(section, line number, column of the text, text)`` for every content line,
    reporting unknown sections and lines outside any section."""
    section: Section | None = None
    skipping = False  # inside an unknown section: its lines were reported with the header
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        column = raw.index(stripped[0]) + 1
        if stripped.startswith("["):
            name = stripped[1:-1].strip() if stripped.endswith("]") else ""
            known = next((s for s in SECTIONS if s == name), None)
            section, skipping = known, known is None
            if known is None:
                near = difflib.get_close_matches(name.upper(), SECTIONS, n=1)
                hint = f"did you mean [{near[0]}]? " if near else ""
                if not re.fullmatch(r"\[\s*[A-Za-z_]+\s*\]", stripped):
                    hint = "a line that starts with '[' is a section header; bracket a formula "
                    hint += "that starts the line with '(' instead; "
                reader.error(
                    number,
                    column,
                    f"unknown section {stripped}",
                    hint + "sections are " + " ".join(f"[{s}]" for s in SECTIONS),
                    "unknown-section",
                )
            continue
        if section is None:
            if not skipping:
                skipping = True
                reader.error(
                    number,
                    column,
                    "this line is not inside a section",
                    "start the file with a section header such as [INPUT]",
                    "no-section",
                )
            continue
        if reader.fmt == "structuredslugs" and "#" in stripped:
            stripped = stripped[: stripped.index("#")].rstrip()
        yield section, number, column, stripped


# --- checks shared by both formats -------------------------------------------------------

_INIT_SECTIONS = ("ENV_INIT", "SYS_INIT")


def _check_use(section: Section, var: Variable, is_next: bool, column: int) -> None:
    """Raise if ``section`` may not mention ``var`` (current or next), as slugs does."""
    owner = "input" if var.owner == "env" else "output"
    if section in _INIT_SECTIONS and is_next:
        raise _LineError(
            column,
            f"[{section}] is an initial condition; it cannot mention the next value {var.name}'",
            f"remove the prime, or move the formula to [{section[:3]}_TRANS]",
            "next-in-init",
        )
    if section == "ENV_INIT" and var.owner == "sys":
        raise _LineError(
            column,
            f"[ENV_INIT] may only mention inputs; {var.name!r} is an output",
            "move the formula to [SYS_INIT]",
            "output-in-env-init",
        )
    if section == "ENV_TRANS" and var.owner == "sys" and is_next:
        raise _LineError(
            column,
            f"[{section}] is an assumption; it cannot mention the next value of {owner} "
            f"{var.name!r} (the environment moves before the system)",
            f"use the current value {var.name}, or move the formula to [SYS_{section[4:]}]",
            "next-output-in-assumption",
        )


def _store(
    reader: _Reader,
    section: Section,
    formula: Formula,
    line: int,
    column: int,
    text: str,
    current_state: CurrentState,
) -> None:
    part = _PART[section]
    if section.endswith("_TRANS") and not has_next(formula):
        mentions_output = any(
            reader.by_name[name].owner == "sys" for name in names(formula) if name in reader.by_name
        )
        if current_state == "exact" or (section == "ENV_TRANS" and mentions_output):
            formula = pre_state(formula)
    prov = Provenance(
        kind="imported",
        name=section,
        location=SourceLocation(reader.source, line, column, section),
        detail=text,
    )
    reader.parts.setdefault(part, []).append(
        SpecFormula(formula, (prov,), label=f"slugs:{section}:{line}")
    )


def _spec_name(source: str, name: str | None) -> str:
    if name:
        return name
    if source.startswith("<"):
        return source.strip("<>") or "slugs"
    return Path(source).name.split(".")[0] or "slugs"


def _finish(reader: _Reader, name: str | None, current_state: CurrentState) -> GR1Spec:
    if reader.diagnostics:
        raise InputError(reader.diagnostics)
    return GR1Spec(
        name=_spec_name(reader.source, name),
        variables=tuple(reader.variables),
        env_init=tuple(reader.parts.get("env_init", ())),
        env_safety=tuple(reader.parts.get("env_safety", ())),
        env_liveness=tuple(reader.parts.get("env_liveness", ())),
        sys_init=tuple(reader.parts.get("sys_init", ())),
        sys_safety=tuple(reader.parts.get("sys_safety", ())),
        sys_liveness=tuple(reader.parts.get("sys_liveness", ())),
        options=(("format", reader.fmt), ("current_state", current_state)),
        source=reader.source,
    )


# --- prefix (Polish) notation: .slugsin, and prefix lines in .structuredslugs -------------

_PREFIX_RESERVED = frozenset({"!", "&", "|", "^", "$", "?", "0", "1"})


class _Prefix:
    """Parser of one line in slugs' Polish notation."""

    def __init__(self, reader: _Reader, section: Section, text: str, column: int) -> None:
        self.reader = reader
        self.section = section
        self.tokens = [(m.group(0), column + m.start()) for m in re.finditer(r"\S+", text)]
        self.pos = 0

    def parse(self) -> Formula:
        result = self.expr([])
        if self.pos < len(self.tokens):
            token, col = self.tokens[self.pos]
            raise _LineError(
                col,
                f"unexpected {token!r} after a complete formula",
                "in prefix notation every operator comes before its operands "
                "(| a b means a | b); remove the extra tokens",
                "syntax",
            )
        return result

    def take(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.tokens):
            end = self.tokens[-1][1] + len(self.tokens[-1][0]) if self.tokens else 1
            raise _LineError(
                end,
                f"the line ends where {what} is expected",
                "each of & | ^ takes two operands and ! one, in prefix notation",
                "syntax",
            )
        item = self.tokens[self.pos]
        self.pos += 1
        return item

    def count(self, op: str, col: int) -> int:
        token, tcol = self.take(f"a number after {op!r}")
        if not token.isdigit():
            raise _LineError(
                tcol, f"{op!r} must be followed by a number, found {token!r}", "", "syntax"
            )
        if long_digits(token):
            raise _LineError(
                tcol,
                f"{op!r} is followed by a number of {len(token)} digits; playcall reads "
                f"integers of at most {MAX_INT_DIGITS} digits ({LIMITS_DOC})",
                "write a smaller number",
                LIMIT_CODE,
            )
        del col
        return int(token)

    def expr(self, memory: list[Formula]) -> Formula:
        """One formula in prefix notation, read with an explicit stack, so that a line of
        any nesting parses without recursion. Every formula built is measured: its depth
        (``& a & b c`` flattens into one And of depth 2) must stay within
        MAX_FORMULA_DEPTH and its size written out in full (``? i`` repeats a whole
        formula) within MAX_FORMULA_NODES."""
        # frames: ["!", col], [op, col, left or None], ["$", count, members]
        stack: list[list[Any]] = []
        buffers: list[list[Formula]] = [memory]  # the innermost is what '? i' refers to
        # id -> (formula, depth, size); holding the formula keeps its id from being reused
        measured: dict[int, tuple[Formula, int, int]] = {}

        def measure(formula: Formula) -> tuple[int, int]:
            entry = measured.get(id(formula))
            return (entry[1], entry[2]) if entry is not None else (1, 1)

        def store(formula: Formula, depth: int, size: int, col: int) -> Formula:
            if depth > MAX_FORMULA_DEPTH:
                raise _LineError(
                    col,
                    f"the formula nests operators more than {MAX_FORMULA_DEPTH} deep, the "
                    f"limit ({LIMITS_DOC})",
                    "split it into several lines of the section",
                    LIMIT_CODE,
                )
            if size > MAX_FORMULA_NODES:
                raise _LineError(
                    col,
                    f"the formula stands for more than {MAX_FORMULA_NODES:,} operators and "
                    f"variables when written out ('? i' repeats a whole formula), the limit "
                    f"({LIMITS_DOC})",
                    "split it into several lines of the section",
                    LIMIT_CODE,
                )
            measured[id(formula)] = (formula, depth, size)
            return formula

        def combine(op: str, left: Formula, right: Formula, col: int) -> Formula:
            (ld, ln), (rd, rn) = measure(left), measure(right)
            if op == "^":
                iff = store(Iff(left, right), 1 + max(ld, rd), 1 + ln + rn, col)
                return store(Not(iff), 2 + max(ld, rd), 2 + ln + rn, col)
            kind: type[And | Or] = And if op == "&" else Or
            value = conj([left, right]) if op == "&" else disj([left, right])
            if value is left or value is right or not isinstance(value, kind):
                return value  # a constant dropped out: nothing new was built
            # flattening lifts the arguments of a left or right operand of the same kind
            ld, ln = (ld - 1, ln - 1) if isinstance(left, kind) else (ld, ln)
            rd, rn = (rd - 1, rn - 1) if isinstance(right, kind) else (rd, rn)
            return store(value, 1 + max(ld, rd), 1 + ln + rn, col)

        while True:
            current = buffers[-1]
            token, col = self.take("an operand")
            value: Formula
            if token == "!":
                stack.append(["!", col])
                continue
            if token in ("&", "|", "^"):
                stack.append([token, col, None])
                continue
            if token == "$":
                count = self.count("$", col)
                if count == 0:
                    raise _LineError(col, "a memory buffer '$ 0' is empty", "use '$ N' with N > 0")
                buffers.append([])
                stack.append(["$", count, buffers[-1]])
                continue
            if token == "1":
                value = TRUE
            elif token == "0":
                value = FALSE
            elif token == "?":
                index = self.count("?", col)
                if index >= len(current):
                    where = "outside a memory buffer" if not current else f"{len(current)} formulas"
                    raise _LineError(
                        col,
                        f"'? {index}' refers to a formula that is not defined yet ({where})",
                        "'? i' may only refer to an earlier member of the enclosing '$ N' buffer",
                        "bad-memory-reference",
                    )
                value = current[index]
            else:
                value = self.variable(token, col)
            while stack:  # hand the finished operand to the operators waiting for it
                frame = stack[-1]
                if frame[0] == "!":
                    stack.pop()
                    depth, size = measure(value)
                    value = store(Not(value), depth + 1, size + 1, frame[1])
                elif frame[0] == "$":
                    frame[2].append(value)
                    if len(frame[2]) < frame[1]:
                        break
                    stack.pop()  # the buffer stands for its last member: value as it is
                    buffers.pop()
                elif frame[2] is None:
                    frame[2] = value
                    break
                else:
                    stack.pop()
                    value = combine(frame[0], frame[2], value, frame[1])
            else:
                return value

    def variable(self, token: str, col: int) -> Formula:
        primed = token.endswith("'")
        name = token[:-1] if primed else token
        var = self.reader.by_name.get(name)
        if var is None:
            raise _LineError(
                col, f"unknown variable {name!r}", self.reader.suggest(name), "unknown-variable"
            )
        if var.kind != "bool":
            raise _LineError(
                col,
                f"integer variable {name!r} cannot be used as a proposition in prefix notation",
                "write the line in infix notation, e.g. x = 3",
                "int-as-bool",
            )
        _check_use(self.section, var, primed, col)
        return Next(Var(name)) if primed else Var(name)


def _is_prefix_line(text: str, reader: _Reader) -> bool:
    """slugs' own test (``isValidRecursiveSlugsProperty``): only ``| & !``, ``0 1`` and
    declared boolean variables, and exactly one value on the stack."""
    depth = 0
    for token in reversed(text.split()):
        if token in ("|", "&"):
            if depth < 2:
                return False
            depth -= 1
        elif token == "!":
            if depth < 1:
                return False
        elif token in ("0", "1"):
            depth += 1
        else:
            name = token[:-1] if token.endswith("'") else token
            var = reader.by_name.get(name)
            if var is None or var.kind != "bool":
                return False
            depth += 1
    return depth == 1


# --- infix notation: the structuredslugs grammar ------------------------------------------

_GRAMMAR = r"""
?start: biimp
?biimp: imp | biimp _IFF imp -> iff
?imp: xor | imp _IMPLIES xor -> implies
?xor: disj | xor _XOR disj -> xor
?disj: conj | disj _OR conj -> or_
?conj: unary | conj _AND unary -> and_
?unary: atom | _NOT unary -> not_ | NEXT unary -> next_
?atom: TRUE -> true
     | FALSE -> false
     | BOOLVAR -> boolvar
     | _LPAR biimp _RPAR
     | _LBRACK biimp _RBRACK
     | sum CMP sum -> compare
     | sum -> bare
?sum: product | sum _PLUS product -> add | sum _MINUS product -> sub
?product: numatom | numatom TIMES numatom -> mul
?numatom: INTVAR -> intvar | NUMBER -> number | _LPAR sum _RPAR
%declare _IFF _IMPLIES _XOR _OR _AND _NOT NEXT TRUE FALSE BOOLVAR _LPAR _RPAR _LBRACK
%declare _RBRACK CMP _PLUS _MINUS TIMES INTVAR NUMBER
"""

_READABLE = {
    "_IFF": "'<->'",
    "_IMPLIES": "'->'",
    "_XOR": "'^'",
    "_OR": "'|'",
    "_AND": "'&'",
    "_NOT": "'!'",
    "NEXT": "'X'",
    "TRUE": "TRUE",
    "FALSE": "FALSE",
    "BOOLVAR": "a boolean variable",
    "INTVAR": "an integer variable",
    "NUMBER": "a number",
    "_LPAR": "'('",
    "_RPAR": "')'",
    "_LBRACK": "'['",
    "_RBRACK": "']'",
    "CMP": "a comparison (= != < <= > >=)",
    "_PLUS": "'+'",
    "_MINUS": "'-'",
    "TIMES": "'*'",
    "$END": "the end of the line",
}


class _TokenList(Lexer):
    """Lark custom lexer: the input is already a list of tokens (typed by declaration)."""

    def __init__(self, lexer_conf: object) -> None:
        del lexer_conf

    def lex(self, data: list[Token]) -> Iterator[Token]:  # type: ignore[override]
        yield from data


_PARSER: Lark | None = None


def _parser() -> Lark:
    global _PARSER
    if _PARSER is None:
        _PARSER = Lark(_GRAMMAR, parser="lalr", lexer=_TokenList)
    return _PARSER


_OPERATORS: tuple[tuple[str, str], ...] = (
    ("<-->", "_IFF"),
    ("<->", "_IFF"),
    ("-->", "_IMPLIES"),
    ("->", "_IMPLIES"),
    ("&&", "_AND"),
    ("/\\", "_AND"),
    ("&", "_AND"),
    ("||", "_OR"),
    ("\\/", "_OR"),
    ("|", "_OR"),
    ("^", "_XOR"),
    ("!=", "CMP"),
    ("!", "_NOT"),
    ("~", "_NOT"),
    ("<=", "CMP"),
    (">=", "CMP"),
    ("<>", "LTL"),
    ("<", "CMP"),
    (">", "CMP"),
    ("=", "CMP"),
    ("+", "_PLUS"),
    ("-", "_MINUS"),
    ("*", "TIMES"),
    ("/", "DIVIDE"),
    (")", "_RPAR"),
    ("]", "_RBRACK"),
)
_WORD = re.compile(r"[A-Za-z_.@][A-Za-z0-9_.@]*'?")
_KEYWORDS = {"TRUE": "TRUE", "FALSE": "FALSE", "X": "NEXT", "next": "NEXT"}
_LTL_WORDS = frozenset({"F", "G", "U", "W"})
RESERVED_NAMES = frozenset({"TRUE", "FALSE", "X", "next", "F", "G", "U", "W"})


def _ltl_error(col: int, op: str) -> _LineError:
    return _LineError(
        col,
        f"the LTL operator {op!r} is not part of GR(1) section syntax",
        "sections already carry the temporal operators: [*_TRANS] lines mean G(line), "
        "[*_LIVENESS] lines mean G F(line); write only the body (next values with ')",
        "temporal-operator",
    )


_OPERATOR_KINDS: dict[str, str] = {"(": "_LPAR", "[": "_LBRACK", **dict(_OPERATORS)}
_TOKEN = re.compile(
    r"\s+|(?P<pair>\(\s*\)|\[\s*\])|(?P<word>"
    + _WORD.pattern
    + r")|(?P<number>[0-9]+)|(?P<op>"
    + "|".join(re.escape(op) for op in _OPERATOR_KINDS)
    + ")"
)
"""One token at a time, the alternatives tried in this order: whitespace, an empty pair
(slugs' next operator), a word, a number, then an opening bracket or the operators in the
order of :data:`_OPERATORS` (longest spelling first). No word or number starts with a
bracket or an operator, so the order among those four only matters inside ``op``."""


def _tokenize(text: str, column: int, reader: _Reader) -> list[Token]:
    tokens: list[Token] = []
    i = 0
    end = len(text)
    while i < end:
        match = _TOKEN.match(text, i)
        col = column + i
        if match is None:
            raise _LineError(
                col,
                f"unexpected character {text[i]!r}",
                "formulas use ! & | ^ -> <-> ' ( ), TRUE, FALSE, variables, numbers and "
                "= != < <= > >= + -",
                "syntax",
            )
        group = match.lastgroup
        value = match.group(0)
        if group == "word":
            tokens.append(_word_token(value, i, col, reader))
        elif group == "op":
            kind = _OPERATOR_KINDS[value]
            if kind == "LTL":
                raise _ltl_error(col, value)
            if kind == "DIVIDE":
                raise _LineError(
                    col,
                    "division is not supported",
                    "slugs supports + on integers; rewrite the comparison without '/'",
                    "unsupported-operator",
                )
            tokens.append(Token(kind, value, i, 1, col))
        elif group == "number":
            if long_digits(value):
                raise _LineError(
                    col,
                    f"a number of {len(value)} digits; playcall reads integers of "
                    f"at most {MAX_INT_DIGITS} digits ({LIMITS_DOC})",
                    "write a smaller number",
                    LIMIT_CODE,
                )
            tokens.append(Token("NUMBER", value, i, 1, col))
        elif group == "pair":
            if value[0] == "[":
                raise _ltl_error(col, "[]")
            tokens.append(Token("NEXT", value, i, 1, col))
        i = match.end()
    return tokens


def _word_token(value: str, start: int, col: int, reader: _Reader) -> Token:
    primed = value.endswith("'")
    name = value[:-1] if primed else value
    if name in _KEYWORDS:
        if primed:
            raise _LineError(
                col,
                f"{name!r} cannot be primed",
                "only variables have next values; write X(...) for the next value of a subformula",
                "syntax",
            )
        return Token(_KEYWORDS[name], value, start, 1, col)
    if name in _LTL_WORDS:
        raise _ltl_error(col, name)
    var = reader.by_name.get(name)
    if var is None:
        raise _LineError(
            col, f"unknown variable {name!r}", reader.suggest(name), "unknown-variable"
        )
    return Token("BOOLVAR" if var.kind == "bool" else "INTVAR", value, start, 1, col)


def _first_column(node: Tree[Token] | Token, default: int) -> int:
    if isinstance(node, Token):
        return node.column if node.column is not None else default
    for child in node.children:
        return _first_column(child, default)
    return default


_CMP_OPS: dict[str, CompareOp] = {
    "=": "=",
    "!=": "!=",
    "<": "<",
    "<=": "<=",
    ">": ">",
    ">=": ">=",
}


class _Infix:
    """Builds the AST of one parsed infix line, checking variable uses on the way."""

    def __init__(self, reader: _Reader, section: Section, column: int) -> None:
        self.reader = reader
        self.section = section
        self.column = column

    def formula(self, node: Tree[Token] | Token, under_next: bool) -> Formula:
        if isinstance(node, Token):  # pragma: no cover - every token is wrapped by a rule
            raise _LineError(self.column, f"unexpected {node!r}", "", "syntax")
        kind = node.data
        kids = node.children
        if kind == "true":
            return TRUE
        if kind == "false":
            return FALSE
        if kind == "boolvar":
            token = kids[0]
            assert isinstance(token, Token)
            return self.boolvar(token, under_next)
        if kind == "not_":
            return Not(self.formula(kids[0], under_next))
        if kind == "next_":
            token = kids[0]
            assert isinstance(token, Token)
            if under_next:
                raise _LineError(
                    _first_column(token, self.column),
                    "nested next operators are not supported",
                    "GR(1) transition constraints relate only the current and the next state",
                    "nested-next",
                )
            return Next(self.formula(kids[1], True))
        if kind in ("and_", "or_", "iff", "implies", "xor"):
            left = self.formula(kids[0], under_next)
            right = self.formula(kids[1], under_next)
            if kind == "and_":
                return conj([left, right])
            if kind == "or_":
                return disj([left, right])
            if kind == "iff":
                return Iff(left, right)
            if kind == "implies":
                return Implies(left, right)
            return Not(Iff(left, right))
        if kind == "compare":
            op = kids[1]
            assert isinstance(op, Token)
            return Compare(
                _CMP_OPS[str(op)], self.term(kids[0], under_next), self.term(kids[2], under_next)
            )
        if kind == "bare":
            inner = kids[0]
            while isinstance(inner, Tree) and inner.data == "numatom":
                inner = inner.children[0]
            if isinstance(inner, Tree) and inner.data == "number":
                value = str(inner.children[0])
                if value in ("0", "1"):
                    return Const(value == "1")
            what = "an integer expression"
            if isinstance(inner, Tree) and inner.data == "intvar":
                what = f"the integer variable {str(inner.children[0])!r}"
            raise _LineError(
                _first_column(kids[0], self.column),
                f"{what} is used where a formula is expected",
                "compare it with something, e.g. x = 3 or x' < x + 1",
                "int-as-formula",
            )
        raise _LineError(  # pragma: no cover - the grammar has no other formula rules
            _first_column(node, self.column), f"unsupported construct {kind}", "", "syntax"
        )

    def boolvar(self, token: Token, under_next: bool) -> Formula:
        value = str(token)
        primed = value.endswith("'")
        name = value[:-1] if primed else value
        col = token.column or self.column
        if primed and under_next:
            raise _LineError(
                col,
                f"{value} is primed inside a next operator",
                "write either X(x) or x', not both",
                "nested-next",
            )
        var = self.reader.by_name[name]
        _check_use(self.section, var, primed or under_next, col)
        return Next(Var(name)) if primed else Var(name)

    def term(self, node: Tree[Token] | Token, under_next: bool) -> Term:
        if isinstance(node, Token):  # pragma: no cover
            raise _LineError(self.column, f"unexpected {node!r}", "", "syntax")
        kind = node.data
        kids = node.children
        if kind == "numatom":
            return self.term(kids[0], under_next)
        if kind == "number":
            return IntConst(int(str(kids[0])))
        if kind == "intvar":
            token = kids[0]
            assert isinstance(token, Token)
            value = str(token)
            primed = value.endswith("'")
            name = value[:-1] if primed else value
            col = token.column or self.column
            if primed and under_next:
                raise _LineError(
                    col,
                    f"{value} is primed inside a next operator",
                    "write either X(x = 1) or x' = 1, not both",
                    "nested-next",
                )
            _check_use(self.section, self.reader.by_name[name], primed or under_next, col)
            return IntVar(name, primed)
        if kind in ("add", "sub"):
            return Arith(
                "+" if kind == "add" else "-",
                self.term(kids[0], under_next),
                self.term(kids[1], under_next),
            )
        if kind == "mul":
            raise _LineError(
                _first_column(node, self.column),
                "multiplication is not supported",
                "write k * x as x + x + ... (slugs itself only compiles +)",
                "unsupported-operator",
            )
        raise _LineError(  # pragma: no cover
            _first_column(node, self.column), f"unsupported term {kind}", "", "syntax"
        )


def _syntax_error(exc: UnexpectedInput, tokens: list[Token], text: str, column: int) -> _LineError:
    expected: set[str] = set()
    if isinstance(exc, UnexpectedToken | UnexpectedEOF):
        expected = set(exc.expected)
    readable = sorted({_READABLE.get(name, name) for name in expected})
    hint = "expected " + ", ".join(readable) if readable else "check the brackets and operators"
    token = getattr(exc, "token", None)
    if isinstance(token, Token) and token.type != "$END":
        col = token.column if token.column is not None else column
        found = f"unexpected {str(token)!r}"
        if token.type == "INTVAR":
            hint += f"; {token} is an integer variable: compare it, e.g. {token} = 1"
        elif token.type == "CMP" and tokens and tokens[0].type == "BOOLVAR":
            hint += "; comparisons need integer variables (declare them as name:low...high)"
    else:
        col = column + len(text)
        found = "the formula ends too early"
    return _LineError(col, found, hint, "syntax")


def _subtrees(tree: Tree[Token]) -> list[Tree[Token]]:
    return [c for c in tree.children if isinstance(c, Tree)]


_BINARY: dict[str, tuple[int, str]] = {
    "_IFF": (1, "iff"),
    "_IMPLIES": (2, "implies"),
    "_XOR": (3, "xor"),
    "_OR": (4, "or_"),
    "_AND": (5, "and_"),
}
_CLOSING = {"_LPAR": "_RPAR", "_LBRACK": "_RBRACK"}
_CONSTANTS = {"TRUE": "true", "FALSE": "false", "BOOLVAR": "boolvar"}


_FAST_BRACKETS = 32
"""Brackets nested deeper go to the LALR parser: it needs no recursion, and precedence
climbing needs up to seven Python frames per bracket."""


class _NotBoolean(Exception):
    """The token list leaves the boolean subset that :func:`_boolean_tree` parses."""


def _boolean_tree(tokens: list[Token]) -> tuple[Tree[Token], int] | None:
    """The tree that :data:`_GRAMMAR`'s parser builds for a formula without integers, by
    precedence climbing, with its depth (a leaf is at depth 1); ``None`` for anything else
    (integer terms, a syntax error, brackets nested more than :data:`_FAST_BRACKETS` deep),
    which the LALR parser then handles.

    Most lines of a specification are boolean, and Lark's LALR parser in Python costs about
    as much per token as the rest of the import together; this builds the same trees (the
    same rule names, children and tokens, every binary operator left-associative, from
    ``<->`` binding loosest to ``&`` binding tightest, then ``!`` and ``X``), so
    :class:`_Infix` reads both alike. The tests compare the two on random formulas."""
    count = len(tokens)
    position = 0

    def expression(min_precedence: int, brackets: int) -> tuple[Tree[Token], int]:
        nonlocal position
        left, depth = unary(brackets)
        while position < count:
            operator = _BINARY.get(tokens[position].type)
            if operator is None or operator[0] < min_precedence:
                break
            position += 1
            right, right_depth = expression(operator[0] + 1, brackets)
            left, depth = Tree(operator[1], [left, right]), 1 + max(depth, right_depth)
        return left, depth

    def unary(brackets: int) -> tuple[Tree[Token], int]:
        nonlocal position
        prefixes: list[Token] = []
        while position < count and tokens[position].type in ("_NOT", "NEXT"):
            prefixes.append(tokens[position])
            position += 1
        if position >= count:
            raise _NotBoolean
        token = tokens[position]
        position += 1
        kind = _CONSTANTS.get(token.type)
        if kind is not None:
            tree, depth = Tree(kind, [token]), 1
        elif token.type in _CLOSING:
            if brackets >= _FAST_BRACKETS:
                raise _NotBoolean
            tree, depth = expression(1, brackets + 1)
            if position >= count or tokens[position].type != _CLOSING[token.type]:
                raise _NotBoolean
            position += 1
        else:
            raise _NotBoolean
        for prefix in reversed(prefixes):
            tree = Tree("not_", [tree]) if prefix.type == "_NOT" else Tree("next_", [prefix, tree])
        return tree, depth + len(prefixes)

    try:
        parsed = expression(1, 0)
    except _NotBoolean:
        return None
    return parsed if position == count else None


def _parse_infix(reader: _Reader, section: Section, text: str, column: int) -> Formula:
    tokens = _tokenize(text, column, reader)
    if not tokens:
        raise _LineError(column, "empty formula", "", "syntax")
    parsed = _boolean_tree(tokens)
    if parsed is None:
        try:
            tree = _parser().parse(tokens)
        except UnexpectedInput as exc:
            raise _syntax_error(exc, tokens, text, column) from None
        too_deep = tree_depth(tree, _subtrees, MAX_FORMULA_DEPTH) is not None
    else:
        tree, depth = parsed
        too_deep = depth > MAX_FORMULA_DEPTH
    if too_deep:
        raise _LineError(
            column,
            f"the formula nests operators more than {MAX_FORMULA_DEPTH} deep, the limit "
            f"({LIMITS_DOC})",
            "split it into several lines of the section",
            LIMIT_CODE,
        )
    return _Infix(reader, section, column).formula(tree, False)


# --- declarations --------------------------------------------------------------------------

_NAME = re.compile(r"[A-Za-z_.][A-Za-z0-9_.]*")


def _declare_structured(reader: _Reader, section: Section, line: int, col: int, text: str) -> None:
    owner: Literal["env", "sys"] = "env" if section == "INPUT" else "sys"
    name, sep, domain = text.partition(":")
    name = name.strip()
    if not _NAME.fullmatch(name):
        reader.error(
            line,
            col,
            f"{name!r} is not a valid variable name",
            "names are letters, digits, '_' and '.', starting with a letter, '_' or '.' "
            "(slugs reserves ' and @)",
            "bad-name",
        )
        return
    if name in RESERVED_NAMES:
        reader.error(
            line,
            col,
            f"{name!r} is a keyword of slugs' formula syntax and cannot name a variable",
            "rename the variable",
            "reserved-name",
        )
        return
    if not sep:
        reader.declare(Variable(name, owner), line, col)
        return
    bounds = domain.split("...")
    if len(bounds) != 2:
        reader.error(
            line,
            col + len(text) - len(domain),
            f"bad range {domain.strip()!r} for {name!r}",
            f"write {name}:LOW...HIGH with integer bounds, e.g. {name}:0...7",
            "bad-range",
        )
        return
    if any(long_digits(b) for b in bounds):
        reader.error(
            line,
            col + len(text) - len(domain),
            f"a bound of {name!r} has more than {MAX_INT_DIGITS} digits, the limit ({LIMITS_DOC})",
            f"write {name}:LOW...HIGH with smaller bounds, e.g. {name}:0...7",
            LIMIT_CODE,
        )
        return
    try:
        low, high = int(bounds[0]), int(bounds[1])
    except ValueError:
        reader.error(
            line,
            col + len(text) - len(domain),
            f"the bounds of {name!r} are not integers: {domain.strip()!r}",
            f"write {name}:LOW...HIGH with integer bounds, e.g. {name}:0...7",
            "bad-range",
        )
        return
    if low > high:
        reader.error(
            line,
            col + len(text) - len(domain),
            f"empty range {low}...{high} for {name!r} (the lower bound is above the upper)",
            f"write {name}:{high}...{low}",
            "bad-range",
        )
        return
    reader.declare(Variable(name, owner, "int", low, high), line, col)


def _declare_slugsin(reader: _Reader, section: Section, line: int, col: int, text: str) -> None:
    owner: Literal["env", "sys"] = "env" if section == "INPUT" else "sys"
    if " " in text or "\t" in text or "'" in text or text in _PREFIX_RESERVED:
        reader.error(
            line,
            col,
            f"{text!r} is not a valid slugsin variable name",
            "one name per line, without spaces or ', and not one of ! & | ^ $ ? 0 1",
            "bad-name",
        )
        return
    reader.declare(Variable(text, owner), line, col)


# --- entry points --------------------------------------------------------------------------


def _parse(
    text: str, source: str, fmt: str, current_state: CurrentState, name: str | None
) -> GR1Spec:
    reader = _Reader(source, fmt)
    formulas: list[tuple[Section, int, int, str]] = []
    for section, line, col, body in _section_lines(text, reader):
        if section in ("INPUT", "OUTPUT"):
            if fmt == "structuredslugs":
                _declare_structured(reader, section, line, col, body)
            else:
                _declare_slugsin(reader, section, line, col, body)
        else:
            formulas.append((section, line, col, body))
    # slugs declares all variables before reading formulas (it reads INPUT/OUTPUT lines as
    # they come, but its compiler collects them first); a formula may precede [OUTPUT].
    for section, line, col, body in formulas:
        try:
            if fmt == "slugsin" or _is_prefix_line(body, reader):
                formula = _Prefix(reader, section, body, col).parse()
            else:
                formula = _parse_infix(reader, section, body, col)
        except _LineError as err:
            reader.error(line, err.column, err.message, err.fix, err.code, section)
            continue
        _store(reader, section, formula, line, col, body, current_state)
    return _finish(reader, name, current_state)


def parse_structuredslugs(
    text: str,
    source: str = "<structuredslugs>",
    *,
    current_state: CurrentState = "exact",
    name: str | None = None,
) -> GR1Spec:
    """Parse slugs' structured format. Raises :class:`InputError` listing every problem
    (file, line, column, and a fix)."""
    return _parse(text, source, "structuredslugs", current_state, name)


def parse_slugsin(
    text: str,
    source: str = "<slugsin>",
    *,
    current_state: CurrentState = "exact",
    name: str | None = None,
) -> GR1Spec:
    """Parse slugs' internal prefix format. Raises :class:`InputError`."""
    return _parse(text, source, "slugsin", current_state, name)


def load_slugs(
    path: str | Path, *, current_state: CurrentState = "exact", name: str | None = None
) -> GR1Spec:
    """Read a ``.structuredslugs`` or ``.slugsin`` file (chosen by extension)."""
    file = Path(path)
    fmt = FORMATS.get(file.suffix.lower())
    if fmt is None:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(file)),
                    f"unknown slugs file extension {file.suffix!r}",
                    "name the file *.structuredslugs (infix) or *.slugsin (prefix)",
                    "unknown-format",
                )
            ]
        )
    text = read_text(file, "slugs", MAX_SLUGS_BYTES, fix="slugs files are UTF-8 (ASCII) text")
    return _parse(text, str(file), fmt, current_state, name)
