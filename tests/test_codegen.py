"""Code generation: files and API, error codes, name escaping, the fallback's candidate
bound and order, the symbolic mode, and the C code's restrictions (no heap, no floating
point, no recursion, bounded loops, const tables)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from playcall.codegen import TARGETS, CodegenError, generate, render
from playcall.codegen.bdd import build_bdd_table
from playcall.codegen.c import ctype, render_driver
from playcall.codegen.names import c_comment, c_string, escape_all, prefix_for
from playcall.codegen.plan import make_plan
from playcall.codegen.target import make_program
from playcall.controller.model import Controller, ControllerState
from playcall.ltl.ast import (
    Compare,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Var,
    conj,
)
from playcall.pipeline import synthesize
from playcall.runtime.executor import FALLBACK_CANDIDATES
from playcall.spec.model import GR1Spec, SpecFormula, Variable

from .test_codegen_differential import (
    CFLAGS,
    GCC,
    STRICT,
    Script,
    build_c,
    isr_controller,
    load_python,
    needs_gcc,
    run_c,
    run_executor,
    run_python,
    scripts,
)


def _f(formula: object, label: str) -> SpecFormula:
    return SpecFormula(formula, (), label)  # type: ignore[arg-type]


def _controller(spec: GR1Spec) -> Controller:
    result = synthesize(spec, explicit=True)
    assert result.realizable and result.explicit is not None
    return result.explicit


# --- hand-made controllers ------------------------------------------------------------


def cap_controller() -> Controller:
    """13 boolean behaviors: sum_{k<=6} C(13, k) = 4096, so when a1 breaks its assumption
    the first safe candidate (x7..x12 on) is the 4096th, the last one tried; when a2
    does, it (x0..x6 on) is the 4097th, beyond the bound: an unsafe fallback."""
    bools = [Variable(f"x{k}", "sys", role="behavior") for k in range(13)]

    def on(ks: range) -> object:
        return conj([Next(Var(f"x{k}")) if k in ks else Not(Next(Var(f"x{k}"))) for k in range(13)])

    spec = GR1Spec(
        "cap",
        (Variable("a1", "env"), Variable("a2", "env"), *bools),
        env_init=(_f(conj([Not(Var("a1")), Not(Var("a2"))]), "init"),),
        env_safety=(_f(Not(Next(Var("a1"))), "never-a1"), _f(Not(Next(Var("a2"))), "never-a2")),
        sys_safety=(
            _f(Implies(Next(Var("a1")), on(range(7, 13))), "the-4096th"),
            _f(Implies(Next(Var("a2")), on(range(7))), "the-4097th"),
        ),
    )
    return _controller(spec)


def region_controller() -> Controller:
    """Two region variables (an enum and an int), a boolean behavior, an enum behavior and
    an int output: when ``a`` breaks its assumption the fallback must leave both regions
    and set the others, which exercises the candidate order of every kind of output."""
    r = Variable("r", "sys", "enum", 0, 3, ("R0", "R1", "R2", "R3"), role="region")
    q = Variable("q", "sys", "int", -1, 1, role="region")
    x = Variable("x", "sys", role="behavior")
    e = Variable("e", "sys", "enum", 0, 2, ("Idle", "E1", "E2"), role="behavior")
    k = Variable("k", "sys", "int", 0, 2)
    a = Variable("a", "env")
    b = Variable("b", "env", "int", 0, 2)
    moved = conj(
        [
            Compare("!=", IntVar("r", True), IntVar("r")),
            Compare("!=", IntVar("q", True), IntVar("q")),
            Next(Var("x")),
            Next(Var("E2")),
            Compare("=", IntVar("k", True), IntConst(1)),
        ]
    )
    spec = GR1Spec(
        "regions",
        (a, b, r, q, x, e, k),
        env_init=(_f(Not(Var("a")), "init"),),
        env_safety=(
            _f(Not(Next(Var("a"))), "never-a"),
            _f(Compare("<=", IntVar("b", True), IntVar("b")), "b-never-grows"),
        ),
        sys_safety=(
            _f(Implies(Next(Var("a")), moved), "move-on-a"),
            _f(Or((Not(Next(Var("R3"))), Compare("=", IntVar("b", True), IntConst(0)))), "r3"),
            _f(
                Iff(
                    Next(Var("x")),
                    Or((Next(Var("a")), Compare(">", IntVar("b", True), IntConst(1)))),
                ),
                "x",
            ),
        ),
    )
    return _controller(spec)


def awkward_names_controller() -> Controller:
    """Names that are C or Python keywords, not identifiers, or collide once escaped."""
    v = (
        Variable("int", "env"),
        Variable("class", "env"),
        Variable("a.b", "env"),
        Variable("a_b", "env"),
        Variable("2fast", "sys"),
        Variable("_Reserved", "sys", "enum", 0, 2, ("if", "x-y", "x_y")),
        Variable("lambda", "sys", "int", -2, 1),
    )
    spec = GR1Spec(
        'awkward names: ünïcode "quoted" */',
        v,
        env_safety=(_f(Not(conj([Next(Var("int")), Next(Var("class"))])), "not both */ ??/"),),
        sys_safety=(
            _f(Iff(Next(Var("2fast")), Next(Var("a.b"))), "fast"),
            _f(Implies(Next(Var("a_b")), Next(Var("x-y"))), "xy"),
            _f(Compare(">=", IntVar("lambda", True), IntConst(-1)), "lambda"),
        ),
    )
    return _controller(spec)


def _mixed_scripts(controller: Controller, count: int, seed: int) -> list[Script]:
    batch, _ = scripts(controller, count, seed)
    return batch


def _check_all(controller: Controller, batch: list[Script], tmp_path: Path) -> None:
    expected = [run_executor(controller, s) for s in batch]
    for mode in ("table", "bdd"):
        module = load_python(controller, mode, tmp_path / f"py-{mode}")
        for script, want in zip(batch, expected, strict=True):
            assert run_python(module, controller, script) == want, (mode, script)
        if GCC is not None:
            exe = build_c(controller, mode, tmp_path / f"c-{mode}")
            assert run_c(exe, controller, batch) == expected, mode


@pytest.fixture()
def dirs(tmp_path: Path) -> Path:
    for sub in ("py-table", "py-bdd", "c-table", "c-bdd"):
        (tmp_path / sub).mkdir()
    return tmp_path


def test_the_candidate_bound_is_the_executors(dirs: Path) -> None:
    assert FALLBACK_CANDIDATES == 4096
    controller = cap_controller()
    first = (0, 0)
    script: Script = [
        ("i", first),
        ("s", (1, 0)),  # the 4096th candidate is safe
        ("s", (1, 0)),
        ("s", (0, 0)),  # resynchronise
        ("s", (0, 1)),  # the 4097th would be: unsafe fallback
        ("s", (1, 1)),
        ("s", (0, 0)),
    ]
    expected = run_executor(controller, script)
    codes = [r[0] for r in expected]
    assert codes == [0, 3, 3, 8, 7, 7, 8]
    on = expected[1][3][2:]
    assert on == (0,) * 7 + (1,) * 6
    _check_all(controller, [script], dirs)


def test_fallback_moves_every_kind_of_output_in_the_executors_order(dirs: Path) -> None:
    controller = region_controller()
    batch = _mixed_scripts(controller, 300, 5)
    expected = [run_executor(controller, s) for s in batch]
    codes = {r[0] for records in expected for r in records}
    assert {0, 3, 8} <= codes
    _check_all(controller, batch, dirs)


def test_awkward_names_are_escaped_consistently(dirs: Path) -> None:
    controller = awkward_names_controller()
    batch = _mixed_scripts(controller, 200, 11)
    _check_all(controller, batch, dirs)
    header = render(controller, "c")["playcall.h"]
    for field in ("int_", "class", "a_b", "a_b_2", "v_2fast", "_Reserved_", "lambda"):
        assert re.search(rf"\b{field};", header), field
    assert "PLAYCALL__Reserved__if_ 0" in header
    assert "PLAYCALL__Reserved__x_y 1" in header and "PLAYCALL__Reserved__x_y_2 2" in header
    python = render(controller, "python")["playcall.py"]
    compile(python, "playcall.py", "exec")


def test_escaping_rules() -> None:
    assert escape_all(["int", "x.y", "x_y", "9a", "_Bad", "ok"], language="c") == [
        "int_",
        "x_y",
        "x_y_2",
        "v_9a",
        "_Bad_",
        "ok",
    ]
    assert escape_all(["class", "match", "x"], language="python") == ["class_", "match_", "x"]
    assert prefix_for("isr-demo") == "isr_demo"
    assert prefix_for("9 lives") == "pc_9_lives"
    assert c_string('a"b\\c?ü') == '"a\\"b\\\\c\\077\\303\\274"'
    assert "*/" not in c_comment("x */ y /* z") and "??" not in c_comment("??/")
    assert ctype(0, 255) == "uint8_t" and ctype(-1, 1) == "int8_t" and ctype(0, 70000) == "uint32_t"


# --- files, API, errors --------------------------------------------------------------------


def test_generate_writes_the_files(tmp_path: Path) -> None:
    controller = isr_controller()
    c_files = generate(controller, "c", tmp_path / "out")
    assert [p.name for p in c_files] == ["playcall.h", "playcall.c"]
    py_files = generate(controller, "python", tmp_path / "out", mode="bdd", prefix="isr")
    assert [p.name for p in py_files] == ["isr.py"]
    assert all(p.is_file() for p in (*c_files, *py_files))
    header = c_files[0].read_text()
    for name in (
        "playcall_inputs_t",
        "playcall_outputs_t",
        "playcall_state_t",
        "int playcall_init(",
        "int playcall_step(",
        "PLAYCALL_ASSUMPTION_VIOLATION",
        "PLAYCALL_RESYNCHRONIZED",
        "uint8_t TrackTargetBC;",
        "uint8_t region;",
        "PLAYCALL_region_R_BC 2",
    ):
        assert name in header, name


def test_every_target_renders_the_same_program() -> None:
    """The languages are Targets of one registry, each rendering one Program (the plan and
    the bdd mode's table, computed once); render() is that registry's entry."""
    controller = isr_controller()
    assert sorted(TARGETS) == ["c", "python"]
    for mode in ("table", "bdd"):
        program = make_program(controller, mode=mode, prefix="isr", layout="auto")  # type: ignore[arg-type]
        assert (program.table is None) == (mode == "table")
        for name, target in TARGETS.items():
            files = target.render(program)
            assert files == render(controller, name, mode=mode, prefix="isr")  # type: ignore[arg-type]
        assert list(TARGETS["c"].render(program)) == ["isr.h", "isr.c"]
        assert list(TARGETS["python"].render(program)) == ["isr.py"]


def test_generation_is_deterministic() -> None:
    controller = isr_controller()
    for mode in ("table", "bdd"):
        assert render(controller, "c", mode=mode) == render(controller, "c", mode=mode)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lang": "rust"}, "unknown language"),
        ({"mode": "fast"}, "unknown code generation mode"),
        ({"layout": "diagonal"}, "unknown table layout"),
        ({"prefix": "Bad-Prefix"}, "not a valid prefix"),
    ],
)
def test_bad_arguments_are_typed_errors(
    kwargs: dict[str, str], message: str, tmp_path: Path
) -> None:
    args = {"lang": "c", **kwargs}
    lang = args.pop("lang")
    with pytest.raises(CodegenError, match=message):
        generate(isr_controller(), lang, tmp_path, **args)  # type: ignore[arg-type]


def test_bdd_mode_needs_states_told_apart_by_valuation_and_goal() -> None:
    controller = isr_controller()
    twin = ControllerState(
        len(controller.states), controller.states[0].values, controller.states[0].goal
    )
    doubled = Controller(
        controller.name,
        controller.spec,
        (*controller.states, twin),
        controller.initial,
        (*controller.successors, controller.successors[0]),
    )
    render(doubled, "c")  # the table mode does not care
    with pytest.raises(CodegenError, match="same valuation and goal"):
        render(doubled, "c", mode="bdd")


def test_the_bdd_is_much_smaller_than_the_transition_table() -> None:
    plan = make_plan(isr_controller(), mode="bdd")
    table = build_bdd_table(plan)
    assert table.node_count < plan.transition_count / 20
    assert table.bit_count == 13 + 1 + 2 + 7  # region has 2 bits, the goal counter 2


def test_python_module_is_dependency_free(tmp_path: Path) -> None:
    controller = isr_controller()
    for mode in ("table", "bdd"):
        path = generate(controller, "python", tmp_path / mode, mode=mode)[0]  # type: ignore[arg-type]
        imports = set(re.findall(r"^(?:from|import) (\w+)", path.read_text(), re.M))
        assert imports <= {"bisect", "itertools"}, imports
        program = (
            "import sys; sys.path.insert(0, sys.argv[1]); import playcall as p\n"
            "m = p.Machine()\n"
            "base = dict(p.DEFAULT_INPUTS); assert base['Fuel'] == 1 and base['Target'] == 0\n"
            "print(m.init(base)[0], m.step(dict(base, TrackTargetBC=1)))\n"
            "print(m.step(dict(base, TrackTargetBC=1, SearchForest=1))[0], m.violated)\n"
            "try:\n    m.step(dict(base, Bogus=1))\nexcept p.InputError as e:\n    print('E', e)\n"
            "try:\n    m.step(dict(base, Fuel=2))\nexcept ValueError as e:\n    print('E', e)\n"
        )
        done = subprocess.run(
            [sys.executable, "-I", "-S", "-c", program, str(path.parent)],
            capture_output=True,
            text=True,
            check=True,
        )
        lines = done.stdout.splitlines()
        assert lines[0].startswith("0 (0, {'region': 2, 'SearchArea': 1,")  # R_BC
        assert lines[1] == "3 ('mutex:TrackTargetBC', 'mutex:SearchForest')"
        assert lines[2].startswith("E unknown input(s) Bogus")
        assert lines[3].startswith("E input Fuel=2 is outside 0..1")


@needs_gcc
def test_c_error_codes_and_api(tmp_path: Path) -> None:
    assert GCC is not None
    generate(isr_controller(), "c", tmp_path)
    program = r"""
#include <stdio.h>
#include <string.h>
#include "playcall.h"
int main(void) {
    playcall_state_t s;
    playcall_inputs_t in;
    playcall_outputs_t out;
    int rc;
    memset(&s, 0, sizeof s);
    in = playcall_default_inputs;
    printf("%d\n", playcall_step(&s, &in, &out));           /* not initialised */
    printf("%d\n", playcall_init(NULL, &in, &out));          /* NULL */
    in.Fuel = 2;
    printf("%d\n", playcall_init(&s, &in, &out));            /* range */
    in.Fuel = 1;
    rc = playcall_init(&s, &in, &out);
    printf("%d %d\n", rc, (int)s.state);
    in.TrackTargetBC = 1;
    rc = playcall_step(&s, &in, &out);
    printf("%d %d %d\n", rc, out.region == PLAYCALL_region_R_BC, out.SearchArea);
    in.SearchForest = 1;
    rc = playcall_step(&s, &in, &out);
    printf("%d %d %d %d\n", rc, (int)s.state, s.violated[0], s.violated[1]);
    printf("%s %s\n", playcall_env_safety_labels[0], playcall_variable_names[PLAYCALL_VAR_region]);
    in.Fuel = 3;
    rc = playcall_step(&s, &in, &out);
    printf("%d %u\n", rc, (unsigned)s.step);  /* nothing changed */
    in.Fuel = 1;
    in.SearchForest = 0;
    rc = playcall_step(&s, &in, &out);
    printf("%d %u\n", rc, (unsigned)s.step);
    return 0;
}
"""
    (tmp_path / "api.c").write_text(program)
    exe = tmp_path / "api"
    subprocess.run(
        [GCC, *CFLAGS, "-o", str(exe), str(tmp_path / "playcall.c"), str(tmp_path / "api.c")],
        check=True,
        capture_output=True,
    )
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split(
        "\n"
    )
    assert lines[:9] == [
        "-3",
        "-1",
        "-2",
        "0 0",
        "0 1 1",
        "3 -1 1 1",
        "mutex:TrackTargetBC region",
        "-2 2",
        "8 3",
    ]


@needs_gcc
def test_two_controllers_link_into_one_program(tmp_path: Path) -> None:
    assert GCC is not None
    generate(isr_controller(), "c", tmp_path, prefix="isr")
    generate(cap_controller(), "c", tmp_path, prefix="cap", mode="bdd")
    main = (
        '#include "isr.h"\n#include "cap.h"\n'
        "int main(void) {\n    isr_state_t a; cap_state_t b; isr_inputs_t ia = {0}; "
        "cap_inputs_t ib = {0}; isr_outputs_t oa; cap_outputs_t ob;\n"
        "    ia.Fuel = 1; ia.Sensor = 1;\n"
        "    return isr_init(&a, &ia, &oa) + cap_init(&b, &ib, &ob) + ISR_OK + CAP_OK;\n}\n"
    )
    (tmp_path / "main.c").write_text(main)
    exe = tmp_path / "both"
    sources = [str(tmp_path / n) for n in ("isr.c", "cap.c", "main.c")]
    subprocess.run([GCC, *CFLAGS, *STRICT, "-o", str(exe), *sources], check=True)
    assert subprocess.run([str(exe)], check=False).returncode == 0


def _functions(source: str) -> dict[str, str]:
    """Function name -> body, for the generated code's simple layout."""
    out: dict[str, str] = {}
    pattern = re.compile(r"^(?:static )?[\w ]+?\b(\w+)\(([^;{]*)\) \{$", re.M)
    matches = list(pattern.finditer(source))
    for k, m in enumerate(matches):
        end = matches[k + 1].start() if k + 1 < len(matches) else len(source)
        out[m.group(1)] = source[m.end() : end]
    return out


@pytest.mark.parametrize("mode", ["table", "bdd"])
def test_c_has_no_heap_no_float_no_recursion_and_const_tables(mode: str, tmp_path: Path) -> None:
    source = render(isr_controller(), "c", mode=mode)["playcall.c"]  # type: ignore[arg-type]
    code = re.sub(r"/\*.*?\*/", "", source, flags=re.S)
    code = re.sub(r'"(?:[^"\\]|\\.)*"', '""', code)
    for word in ("malloc", "calloc", "realloc", "free", "float", "double", "alloca", "while"):
        assert not re.search(rf"\b{word}\b", code), word
    for line in code.splitlines():
        if re.match(r"^(static )?(const )?\w+ \w+\[", line):
            assert "const" in line, line
    functions = _functions(code)
    assert {"playcall_init", "playcall_step", "playcall_choose", "playcall_resync"} <= set(
        functions
    )
    calls = {
        name: {c for c in re.findall(r"\b(\w+)\(", body) if c in functions}
        for name, body in functions.items()
    }
    # the call graph is acyclic: no recursion
    done: set[str] = set()
    for _ in range(len(calls)):
        ready = {n for n, callees in calls.items() if n not in done and callees <= done}
        done |= ready
    assert done == set(calls), set(calls) - done
    # every loop is a for loop with a constant bound (or the binary search's 64)
    for header in re.findall(r"\bfor \(([^)]*)\)", code):
        assert re.search(r"< (\d+u|[A-Z_]+|cnt)\b|<= \d+|>= 0", header), header
    if GCC is not None:
        (tmp_path / "playcall.h").write_text(render(isr_controller(), "c", mode=mode)["playcall.h"])  # type: ignore[arg-type]
        (tmp_path / "playcall.c").write_text(source)
        subprocess.run(
            [GCC, *CFLAGS, *STRICT, "-fstack-usage", "-c", "playcall.c"],
            cwd=tmp_path,
            check=True,
        )
        usage = (tmp_path / "playcall.su").read_text()
        assert "dynamic" not in usage and "static" in usage


def test_driver_reads_every_input(tmp_path: Path) -> None:
    plan = make_plan(isr_controller())
    driver = render_driver(plan, "playcall")
    assert driver.count('scanf("%ld"') == len(plan.inputs)


def test_random_walks_reach_far_states() -> None:
    """The differential sequences reach many different controller states."""
    controller = isr_controller()
    _, expected = scripts(controller, 300, 3)
    seen = {r[1] for records in expected for r in records}
    assert len(seen) > 100


def test_step_latency_reports_every_implementation() -> None:
    from playcall.codegen.bench import input_walk, step_latency

    controller = isr_controller()
    walk = input_walk(controller, 50, seed=1)
    assert len(walk) == 51 and walk == input_walk(controller, 50, seed=1)
    result = step_latency(controller, 300)
    keys = {"executor", "python", "python_bdd"} | ({"c", "c_bdd"} if GCC else set())
    assert set(result) == keys
    assert all(v > 0 for v in result.values())
    if GCC:
        assert result["c"] < result["executor"]
