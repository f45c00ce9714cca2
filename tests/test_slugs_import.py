"""Importing slugs specifications: every reference benchmark, the syntax, the slugsin
format with memory buffers, the current-state TRANS semantics, and the error messages."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import pytest

from playcall.errors import InputError
from playcall.export import load_slugs, parse_slugsin, parse_structuredslugs
from playcall.export.slugs_import import pre_state, strip_pre_state
from playcall.ltl.ast import (
    FALSE,
    TRUE,
    And,
    Arith,
    Compare,
    Const,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Var,
)
from playcall.spec.model import GR1Spec, Variable

ROOT = Path(__file__).resolve().parent.parent
_REFERENCE_DIR = ROOT / "benchmarks" / "reference"
REFERENCE = _REFERENCE_DIR if _REFERENCE_DIR.is_dir() else None
needs_reference = pytest.mark.skipif(REFERENCE is None, reason="no reference benchmark files")


def reference_files() -> list[Path]:
    return sorted(REFERENCE.glob("*.structuredslugs")) if REFERENCE is not None else []


def v(name: str) -> Formula:
    return Var(name)


def x(name: str) -> Formula:
    return Next(Var(name))


def section_line_counts(text: str) -> dict[str, int]:
    """Content lines per section, counted naively (the independent oracle)."""
    counts: dict[str, int] = {}
    section = ""
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("["):
            section = line.strip("[]")
            counts.setdefault(section, 0)
        else:
            counts[section] += 1
    return counts


PART_OF = {
    "ENV_INIT": "env_init",
    "SYS_INIT": "sys_init",
    "ENV_TRANS": "env_safety",
    "SYS_TRANS": "sys_safety",
    "ENV_LIVENESS": "env_liveness",
    "SYS_LIVENESS": "sys_liveness",
}


# --- the reference benchmarks ----------------------------------------------------------------


@needs_reference
@pytest.mark.parametrize("path", reference_files(), ids=lambda p: p.stem)
def test_every_reference_file_imports(path: Path) -> None:
    spec = load_slugs(path)
    counts = section_line_counts(path.read_text())
    assert len(spec.inputs) == counts["INPUT"]
    assert len(spec.outputs) == counts["OUTPUT"]
    for section, part in PART_OF.items():
        assert len(spec.part(part)) == counts.get(section, 0), section  # type: ignore[arg-type]
    family, n = path.stem.split("_")
    size = int(n)
    expected = {
        "arbiter": (size, size),
        "amba": (2 * size + 3, 2 * size + 10 + max(1, (size - 1).bit_length())),
        "genbuf": (size + 4, size + 7 + max(1, (size - 1).bit_length())),
    }[family]
    assert (len(spec.inputs), len(spec.outputs)) == expected
    assert spec.name == path.stem
    assert all(var.kind == "bool" for var in spec.variables)


@needs_reference
def test_arbiter_2_by_hand() -> None:
    assert REFERENCE is not None
    spec = load_slugs(REFERENCE / "arbiter_2.structuredslugs")
    assert spec.variables == (
        Variable("r1", "env"),
        Variable("r2", "env"),
        Variable("g1", "sys"),
        Variable("g2", "sys"),
    )
    assert [f.formula for f in spec.env_init] == [Not(v("r1")), Not(v("r2"))]
    assert [f.formula for f in spec.sys_init] == [Not(v("g1")), Not(v("g2"))]
    # (((r1 & !(g1)) | (!(r1) & g1)) -> ((r1' & r1) | (!(r1') & !(r1))))
    assert spec.env_safety[0].formula == Implies(
        Or((And((v("r1"), Not(v("g1")))), And((Not(v("r1")), v("g1"))))),
        Or((And((x("r1"), v("r1"))), And((Not(x("r1")), Not(v("r1")))))),
    )
    assert spec.sys_safety[0].formula == Or((Not(x("g1")), Not(x("g2"))))
    assert spec.sys_safety[2].formula == Implies(
        Or((And((v("r2"), v("g2"))), And((Not(v("r2")), Not(v("g2")))))),
        Or((And((v("g2"), x("g2"))), And((Not(v("g2")), Not(x("g2")))))),
    )
    assert [f.formula for f in spec.env_liveness] == [
        Not(And((v("r1"), v("g1")))),
        Not(And((v("r2"), v("g2")))),
    ]
    assert spec.sys_liveness[1].formula == Or(
        (And((v("r2"), v("g2"))), And((Not(v("r2")), Not(v("g2")))))
    )
    # provenance: section, line, column and the original text
    prov = spec.env_safety[1].provenance[0]
    assert prov.kind == "imported" and prov.name == "ENV_TRANS"
    assert prov.location is not None and (prov.location.line, prov.location.column) == (19, 1)
    assert prov.detail.startswith("(((r2 & !(g2))")
    assert spec.env_safety[1].label == "slugs:ENV_TRANS:19"
    assert spec.source.endswith("arbiter_2.structuredslugs")
    assert ("format", "structuredslugs") in spec.options


@needs_reference
def test_amba_current_state_lines() -> None:
    assert REFERENCE is not None
    exact = load_slugs(REFERENCE / "amba_1.structuredslugs")
    hlock = Implies(v("hlock0"), v("hbusreq0"))
    assert exact.env_safety[0].formula == pre_state(hlock)
    invariant = load_slugs(REFERENCE / "amba_1.structuredslugs", current_state="invariant")
    assert invariant.env_safety[0].formula == hlock
    # (!(hmaster0) -> (!(hbusreq0) <-> !(busreq))): over current values only
    body = Implies(Not(v("hmaster0")), Iff(Not(v("hbusreq0")), Not(v("busreq"))))
    assert exact.sys_safety[0].formula == pre_state(body)
    assert invariant.sys_safety[0].formula == body
    # lines with primes are the same under both readings
    assert exact.sys_safety[1].formula == invariant.sys_safety[1].formula


def test_pre_state_round_trip() -> None:
    body = Or((v("a"), Not(v("b"))))
    assert strip_pre_state(pre_state(body)) == (body, True)
    assert strip_pre_state(body) == (body, False)
    wide = And((v("a"), v("b")))
    assert strip_pre_state(pre_state(wide)) == (wide, True)


# --- syntax ----------------------------------------------------------------------------------


def one(
    body: str, decls: str = "[INPUT]\na\nb\nc\n[OUTPUT]\nd\n", section: str = "SYS_TRANS"
) -> Formula:
    spec = parse_structuredslugs(f"{decls}[{section}]\n{body}\n", current_state="invariant")
    part = PART_OF[section]
    (item,) = spec.part(part)  # type: ignore[arg-type]
    return item.formula


def test_precedence_and_left_grouping() -> None:
    a, b, c = v("a"), v("b"), v("c")
    assert one("a -> b -> c") == Implies(Implies(a, b), c)  # slugs groups to the left
    assert one("a | b & c") == Or((a, And((b, c))))
    assert one("a ^ b | c") == Not(Iff(a, Or((b, c))))
    assert one("a <-> b -> c") == Iff(a, Implies(b, c))
    assert one("!a & b") == And((Not(a), b))
    assert one("!a'") == Not(x("a"))
    assert one("X (a & b')".replace("b'", "b")) == Next(And((a, b)))
    assert one("next(a) | () b") == Or((x("a"), x("b")))
    assert one("a && b || c") == Or((And((a, b)), c))
    assert one("a /\\ b \\/ ~c") == Or((And((a, b)), Not(c)))
    assert one("a --> b <--> c") == Iff(Implies(a, b), c)
    assert one("c & [a | b]") == And((c, Or((a, b))))
    assert one("TRUE & !FALSE") == Not(FALSE)  # conj drops TRUE
    assert one("a & TRUE") == a
    assert one("!(1) | a && 0") == Or((Not(Const(True)), And((a, Const(False)))))
    assert one("((a & b) & c)") == And((a, b, c))  # conjunctions are flattened
    assert one("a   &b # a comment") == And((a, b))


def test_prefix_lines_are_accepted_in_structuredslugs() -> None:
    assert one("| ! a b'") == Or((Not(v("a")), x("b")))
    assert one("& a 1") == v("a")  # conj drops TRUE


def test_integers() -> None:
    decls = "[INPUT]\nx:0...7\n[OUTPUT]\ny:2...5\nz\n"
    spec = parse_structuredslugs(
        decls + "[SYS_TRANS]\nx' = x + 1\n(x + 1) = y' | z\n!(x < 3) -> y != 4\n"
        "[SYS_LIVENESS]\ny >= x - 1\n",
        current_state="invariant",
    )
    assert spec.variables == (
        Variable("x", "env", "int", 0, 7),
        Variable("y", "sys", "int", 2, 5),
        Variable("z", "sys"),
    )
    xs, ys = spec.sys_safety, spec.sys_liveness
    assert xs[0].formula == Compare("=", IntVar("x", True), Arith("+", IntVar("x"), IntConst(1)))
    assert xs[1].formula == Or(
        (Compare("=", Arith("+", IntVar("x"), IntConst(1)), IntVar("y", True)), v("z"))
    )
    assert xs[2].formula == Implies(
        Not(Compare("<", IntVar("x"), IntConst(3))), Compare("!=", IntVar("y"), IntConst(4))
    )
    assert ys[0].formula == Compare(">=", IntVar("y"), Arith("-", IntVar("x"), IntConst(1)))
    assert one("X (x = 2)", decls) == Next(Compare("=", IntVar("x"), IntConst(2)))
    assert one("x + 1 + 2 <= 3", decls) == Compare(
        "<=", Arith("+", Arith("+", IntVar("x"), IntConst(1)), IntConst(2)), IntConst(3)
    )


# --- slugsin ---------------------------------------------------------------------------------


def evaluate(f: Formula, now: dict[str, bool], nxt: dict[str, bool], primed: bool = False) -> bool:
    if isinstance(f, Const):
        return f.value
    if isinstance(f, Var):
        return (nxt if primed else now)[f.name]
    if isinstance(f, Not):
        return not evaluate(f.arg, now, nxt, primed)
    if isinstance(f, And):
        return all(evaluate(a, now, nxt, primed) for a in f.args)
    if isinstance(f, Or):
        return any(evaluate(a, now, nxt, primed) for a in f.args)
    if isinstance(f, Iff):
        return evaluate(f.left, now, nxt, primed) == evaluate(f.right, now, nxt, primed)
    if isinstance(f, Implies):
        return (not evaluate(f.left, now, nxt, primed)) or evaluate(f.right, now, nxt, primed)
    if isinstance(f, Next):
        return evaluate(f.arg, now, nxt, True)
    raise AssertionError(f)


SLUGSIN = """\
# a two-bit counter x = x0 + 2 x1, in slugs' internal format
[INPUT]
x0
x1

[OUTPUT]
y

[ENV_INIT]
& ! x0 ! x1

[SYS_INIT]
! y

[ENV_TRANS]
# x' = x + 1, as a ripple-carry adder in a memory buffer (f0..f4, value f4)
$ 5 ^ x0 1 & x0 1 ^ x1 ? 1 & x1 ? 1 & ! ? 3 & ! ^ x0' ? 0 ! ^ x1' ? 2

[SYS_TRANS]
| ! y' x1'
$ 2 x0 $ 2 y & ? 0 ? 0

[ENV_LIVENESS]
1

[SYS_LIVENESS]
^ y x0
"""


def test_slugsin_with_memory_buffers() -> None:
    spec = parse_slugsin(SLUGSIN, "counter.slugsin")
    assert [var.name for var in spec.inputs] == ["x0", "x1"]
    assert [var.name for var in spec.outputs] == ["y"]
    assert spec.env_init[0].formula == And((Not(v("x0")), Not(v("x1"))))
    increment = spec.env_safety[0].formula
    for bits in itertools.product([False, True], repeat=4):
        now = {"x0": bits[0], "x1": bits[1]}
        nxt = {"x0": bits[2], "x1": bits[3]}
        value, after = bits[0] + 2 * bits[1], bits[2] + 2 * bits[3]
        assert evaluate(increment, now, nxt) == (after == value + 1), bits
    assert spec.sys_safety[0].formula == Or((Not(x("y")), x("x1")))
    # '? 0' refers to the innermost buffer: y, not x0; and the line is current-state only
    assert spec.sys_safety[1].formula == pre_state(And((v("y"), v("y"))))
    assert spec.env_liveness[0].formula == TRUE
    assert spec.sys_liveness[0].formula == Not(Iff(v("y"), v("x0")))
    assert ("format", "slugsin") in spec.options


def test_load_slugsin_file(tmp_path: Path) -> None:
    path = tmp_path / "counter.slugsin"
    path.write_text(SLUGSIN)
    spec = load_slugs(path)
    assert spec.name == "counter"
    assert len(spec.env_safety) == 1


@pytest.mark.parametrize(
    ("line", "message", "column"),
    [
        ("& x0", "the line ends where an operand is expected", 5),
        ("x0 x1", "unexpected 'x1' after a complete formula", 4),
        ("$ 2 x0 ? 2", "'? 2' refers to a formula that is not defined yet", 8),
        ("? 0", "outside a memory buffer", 1),
        ("$ x x0", "'$' must be followed by a number", 3),
        ("| x0 q", "unknown variable 'q'", 6),
        ("| x0 y'", "cannot mention the next value of output 'y'", 6),
    ],
)
def test_slugsin_errors(line: str, message: str, column: int) -> None:
    text = "[INPUT]\nx0\nx1\n[OUTPUT]\ny\n[ENV_TRANS]\n" + line + "\n"
    with pytest.raises(InputError) as info:
        parse_slugsin(text, "bad.slugsin")
    (diag,) = info.value.diagnostics
    assert message in diag.message
    assert (diag.location.file, diag.location.line, diag.location.column) == (
        "bad.slugsin",
        7,
        column,
    )


# --- errors ----------------------------------------------------------------------------------


def errors(text: str) -> list[str]:
    with pytest.raises(InputError) as info:
        parse_structuredslugs(text, "spec.structuredslugs")
    return [d.render() for d in info.value.diagnostics]


def test_unknown_variable_has_location_and_suggestion() -> None:
    (msg,) = errors("[INPUT]\nrequest\n[OUTPUT]\ngrant\n[SYS_TRANS]\nrequest -> grnt'\n")
    assert msg.startswith("spec.structuredslugs:6:12: error [SYS_TRANS]: unknown variable 'grnt'")
    assert "did you mean 'grant'?" in msg


@pytest.mark.parametrize(
    ("decl", "needle"),
    [
        ("x:0..7", "bad range '0..7'"),
        ("x:7...0", "empty range 7...0"),
        ("x:a...3", "are not integers"),
        ("x:0...3...5", "bad range"),
        ("x'", "not a valid variable name"),
        ("G", "keyword"),
    ],
)
def test_bad_declarations(decl: str, needle: str) -> None:
    (msg,) = errors(f"[INPUT]\n{decl}\n")
    assert msg.startswith("spec.structuredslugs:2:")
    assert needle in msg
    assert "fix:" in msg


def test_syntax_error_has_line_and_column() -> None:
    (msg,) = errors("[INPUT]\na\nb\n\n[ENV_TRANS]\na -> b\n(a & ) | b\n")
    assert msg.startswith("spec.structuredslugs:7:6: error [ENV_TRANS]: unexpected ')'")
    assert "expected" in msg
    (msg,) = errors("[INPUT]\na\n[ENV_INIT]\n(a &\n")
    assert msg.startswith("spec.structuredslugs:4:5:")
    assert "ends too early" in msg


def test_unknown_section_and_stray_lines() -> None:
    msgs = errors("a\n[INPUT]\na\n[SYS_LIVENES]\na\n!a\n[SYS_INIT]\nb\n")
    assert msgs[0].startswith("spec.structuredslugs:1:1:") and "not inside a section" in msgs[0]
    assert (
        msgs[1].startswith("spec.structuredslugs:4:1:")
        and "unknown section [SYS_LIVENES]" in msgs[1]
    )
    assert "did you mean [SYS_LIVENESS]?" in msgs[1]
    assert "unknown variable 'b'" in msgs[2]  # the lines of the unknown section are skipped
    assert len(msgs) == 3
    (msg,) = errors("[INPUT]\na\n[SYS_TRANS]\n[a] | a\n")
    assert "a line that starts with '[' is a section header" in msg


@pytest.mark.parametrize(
    ("section", "body", "needle"),
    [
        ("ENV_INIT", "a'", "cannot mention the next value"),
        ("SYS_INIT", "X d", "cannot mention the next value"),
        ("ENV_INIT", "d", "may only mention inputs"),
        ("ENV_TRANS", "a -> d'", "cannot mention the next value of output 'd'"),
        ("SYS_TRANS", "G a", "LTL operator 'G'"),
        ("SYS_TRANS", "a & [] b", "LTL operator '[]'"),
        ("SYS_LIVENESS", "a U b", "LTL operator 'U'"),
        ("SYS_TRANS", "X a'", "primed inside a next operator"),
        ("SYS_TRANS", "X (a & X b)", "nested next"),
        ("SYS_TRANS", "TRUE'", "cannot be primed"),
        ("SYS_TRANS", "a = 1", "comparisons need integer variables"),
        ("SYS_TRANS", "n & a", "integer variable"),
        ("SYS_TRANS", "n + 1", "integer expression is used where a formula is expected"),
        ("SYS_TRANS", "(n)", "integer variable 'n' is used where a formula"),
        ("SYS_TRANS", "n * 2 = 4", "multiplication is not supported"),
        ("SYS_TRANS", "n / 2 = 4", "division is not supported"),
        ("SYS_TRANS", "a $ b", "unexpected character '$'"),
    ],
)
def test_semantic_errors(section: str, body: str, needle: str) -> None:
    (msg,) = errors(f"[INPUT]\na\nb\nn:0...3\n[OUTPUT]\nd\n[{section}]\n{body}\n")
    assert msg.startswith("spec.structuredslugs:8:")
    assert needle in msg
    assert "fix:" in msg


ENV_GOAL_OVER_NEXT_OUTPUT = """[INPUT]
a
[OUTPUT]
d
[ENV_LIVENESS]
a' & d'
[SYS_LIVENESS]
FALSE
"""


def test_env_liveness_over_next_outputs_is_a_goal_on_the_step() -> None:
    """As in slugs, [ENV_LIVENESS] may mention next outputs: the goal a' & d' is kept or
    broken by the step, whose d' the system picks, so the system wins the impossible goal
    FALSE by never setting d (the assumption fails), unless its safety forces d on."""
    from playcall.pipeline import synthesize
    from playcall.synthesis import solve

    spec = parse_structuredslugs(ENV_GOAL_OVER_NEXT_OUTPUT, "<step goal>")
    (goal,) = spec.env_liveness
    assert goal.formula == And((x("a"), x("d")))
    solution = solve(spec)
    assert solution.realizable and solution.stats.form == "combined"
    # realizable only by breaking the assumption: vacuous, and the controller (which
    # keeps d off) is proved by the independent verifier
    result = synthesize(spec, allow_vacuous=True)
    assert result.vacuous and result.verification is not None and result.verification.ok
    forced = parse_structuredslugs(
        ENV_GOAL_OVER_NEXT_OUTPUT + "[SYS_TRANS]\nd'\n", "<step goal, d forced>"
    )
    assert not solve(forced).realizable
    assert not solve(forced, semantics="robotics").realizable


def test_all_problems_are_reported_at_once() -> None:
    msgs = errors("[INPUT]\na\na\n[SYS_TRANS]\nq\na &\n[FOO]\n")
    assert len(msgs) == 4
    assert "declared twice" in msgs[0]
    assert "unknown section [FOO]" in msgs[1]
    assert "unknown variable 'q'" in msgs[2]
    assert "ends too early" in msgs[3]


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown slugs file extension"):
        load_slugs(tmp_path / "spec.txt")
    with pytest.raises(InputError, match="slugs file not found"):
        load_slugs(tmp_path / "missing.structuredslugs")
    bad = tmp_path / "bad.structuredslugs"
    bad.write_bytes(b"[INPUT]\n\xff\n")
    with pytest.raises(InputError, match="not UTF-8 text") as info:
        load_slugs(bad)
    assert info.value.diagnostics[0].location.line == 2


def test_empty_spec() -> None:
    spec = parse_structuredslugs("# nothing\n")
    assert spec == GR1Spec(
        "structuredslugs",
        (),
        options=(("format", "structuredslugs"), ("current_state", "exact")),
        source="<structuredslugs>",
    )


# --- semantics: the faithful reading of current-state TRANS lines -----------------------------

DEADLOCK = """\
# The environment may not move once y holds (an assumption over a current output); the
# system may leave only states where !y holds; its goal is FALSE. In slugs the system wins
# by setting y: the environment is then stuck. As an invariant, !y would forbid y outright.
[INPUT]
e
[OUTPUT]
y
[SYS_INIT]
!y
[ENV_TRANS]
!y
[SYS_TRANS]
!y
[SYS_LIVENESS]
FALSE
"""


def omega_realizable(spec: GR1Spec) -> bool:
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks.omega_bridge import solve_with_omega
    finally:
        sys.path.remove(str(ROOT))
    return solve_with_omega(spec, transducer=False).realizable


def test_exact_and_invariant_readings_differ_only_at_deadlocks() -> None:
    pytest.importorskip("omega")
    exact = parse_structuredslugs(DEADLOCK)
    invariant = parse_structuredslugs(DEADLOCK, current_state="invariant")
    # the assumption over a current output has no invariant reading: kept exact in both
    assert exact.env_safety[0].formula == invariant.env_safety[0].formula == pre_state(Not(v("y")))
    assert exact.sys_safety[0].formula == pre_state(Not(v("y")))
    assert invariant.sys_safety[0].formula == Not(v("y"))
    assert omega_realizable(exact) is True  # slugs' answer
    assert omega_realizable(invariant) is False


@needs_reference
@pytest.mark.parametrize("name", ["amba_1", "genbuf_2", "arbiter_3"])
def test_both_readings_agree_on_the_benchmarks(name: str) -> None:
    pytest.importorskip("omega")
    assert REFERENCE is not None
    path = REFERENCE / f"{name}.structuredslugs"
    assert omega_realizable(load_slugs(path)) is True
    assert omega_realizable(load_slugs(path, current_state="invariant")) is True


def test_the_playcall_engine_reads_them_as_slugs_does() -> None:
    try:
        from playcall.synthesis import solve
    except ImportError as exc:  # the engine is written concurrently
        pytest.skip(f"playcall.synthesis.solve not available: {exc}")
    assert solve(parse_structuredslugs(DEADLOCK), semantics="slugs").realizable is True
    invariant = parse_structuredslugs(DEADLOCK, current_state="invariant")
    assert solve(invariant, semantics="slugs").realizable is False
