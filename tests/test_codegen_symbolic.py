"""The symbolic mode from a symbolic controller (BDDs only, no explicit machine): the
generated C and Python against :class:`SymbolicExecutor`, step by step (values, goal
counter, events; the state field is 0 under the controller and -1 in fallback), on
thousands of random steps with assumption violations, fallback and resynchronisation;
the chosen moves equal :meth:`MoveChooser.choose`, relation by relation; deterministic
output; the table mode's need for an explicit machine."""

from __future__ import annotations

import functools
import importlib.util
import random
import re
import subprocess
import sys
import time
from pathlib import Path
from types import ModuleType

import pytest

from playcall.codegen import TARGETS, CodegenError, Program, generate, render
from playcall.codegen.c import render_driver
from playcall.codegen.plan import make_plan
from playcall.codegen.symbolic import build_symbolic_table, chosen_functions
from playcall.controller.jsonio import controller_from_json, controller_to_json
from playcall.controller.symbolic import SymbolicController
from playcall.ltl.ast import Compare, Implies, IntConst, IntVar, Next, Not, Or, Var
from playcall.pipeline import load_spec, synthesize
from playcall.playbook import parse_playbook
from playcall.runtime.executor import (
    AssumptionBroken,
    Fallback,
    Resynchronized,
    StepResult,
    UnsafeFallback,
)
from playcall.runtime.symbolic import SymbolicExecutor
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import GR1Spec, SpecFormula, Variable
from playcall.symbolic.backend import Node

from .support.randspec import random_spec
from .test_codegen_differential import (
    CFLAGS,
    GCC,
    SPEC_SEEDS,
    STRICT,
    needs_gcc,
    random_playbook_yaml,
)

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"

Record = tuple[int, int, int, tuple[int, ...], tuple[str, ...]]
Script = list[tuple[str, tuple[int, ...]]]

# --- controllers ---------------------------------------------------------------------


def _symbolic(spec: GR1Spec, semantics: str = "slugs") -> SymbolicController | None:
    try:
        # random specs are often vacuous (the vehicle can make the environment break its
        # assumptions); their controllers are still controllers to generate code from
        result = synthesize(spec, semantics=semantics, explicit=False, allow_vacuous=True)
    except Exception:
        return None
    if not result.realizable or not isinstance(result.controller, SymbolicController):
        return None
    return result.controller


def _example(name: str) -> SymbolicController:
    controller = _symbolic(load_spec(EXAMPLES / name / "playbook.yaml").spec)
    assert controller is not None and controller.explicit is None
    return controller


def _playbooks(count: int) -> list[SymbolicController]:
    found: list[SymbolicController] = []
    seed = 0
    while len(found) < count and seed < 200:
        seed += 1
        try:
            spec = compile_playbook(parse_playbook(random_playbook_yaml(seed), f"<r{seed}>"))
        except Exception:
            continue
        controller = _symbolic(spec)
        if controller is not None and controller.goal_count >= 2:
            found.append(controller)
    assert len(found) == count
    return found


def _f(formula: object, label: str) -> SpecFormula:
    return SpecFormula(formula, (), label)  # type: ignore[arg-type]


def env_output_spec() -> GR1Spec:
    """Environment safety over next outputs (rule 2 of the preferences: keep ρe true
    when some move does) and an integer output with a goal over it."""
    a = Variable("a", "env")
    y = Variable("y", "sys", "int", 0, 3)
    z = Variable("z", "sys")
    return GR1Spec(
        "env-outputs",
        (a, y, z),
        env_safety=(
            _f(Implies(Compare("=", IntVar("y", True), IntConst(3)), Not(Next(Var("a")))), "e"),
        ),
        sys_safety=(_f(Implies(Next(Var("a")), Next(Var("z"))), "z-on-a"),),
        sys_liveness=(
            _f(Compare("=", IntVar("y"), IntConst(3)), "y3"),
            _f(Or((Compare("=", IntVar("y"), IntConst(0)), Var("a"))), "y0"),
        ),
    )


# seeds of tests/support/randspec.py with goals over next values (step goals), alone
# (5, 35, 75) or with goals over current values (28, 97)
STEP_GOAL_SEEDS = (5, 28, 35, 75, 97)
ROBOTICS_SEED = 3  # realizable under "robotics" semantics, two goals, two env assumptions


@functools.cache
def controllers() -> dict[str, SymbolicController]:
    out = {"isr": _example("isr"), "harbor": _example("harbor")}
    for k, c in enumerate(_playbooks(2)):
        out[f"playbook{k}"] = c
    for k, seed in enumerate(SPEC_SEEDS[:2]):
        spec_controller = _symbolic(random_spec(seed))
        assert spec_controller is not None
        out[f"spec{k}"] = spec_controller
    for k, seed in enumerate(STEP_GOAL_SEEDS):
        step_controller = _symbolic(random_spec(seed, liveness_next=True))
        assert step_controller is not None and any(step_controller.goal_has_next)
        out[f"step{k}"] = step_controller
    robotics = _symbolic(random_spec(ROBOTICS_SEED), semantics="robotics")
    assert robotics is not None
    out["robotics"] = robotics
    env = _symbolic(env_output_spec())
    assert env is not None and env.chooser.env_mentions_outputs
    out["env-outputs"] = env
    return out


NAMES = [
    "isr",
    "harbor",
    "playbook0",
    "playbook1",
    "spec0",
    "spec1",
    "step0",
    "step1",
    "step2",
    "step3",
    "step4",
    "robotics",
    "env-outputs",
]

# --- random input sequences ----------------------------------------------------------


class _Inputs:
    """Random admissible next inputs of a symbolic controller, from its BDDs."""

    def __init__(self, controller: SymbolicController) -> None:
        self.c = controller
        self.names = [v.name for v in controller.spec.inputs]

    def _random(self, rng: random.Random, domain: Node, *, next: bool) -> tuple[int, ...] | None:
        """A random valuation of the inputs in ``domain`` (bit by bit, each bit random
        among the values that keep ``domain`` satisfiable)."""
        ctx = self.c.context
        u = domain & ctx.ranges(self.names, next=next)
        if u == ctx.false:
            return None
        assignment: dict[str, bool] = {}
        for bit in ctx.bits_of(self.names, next=next):
            value = rng.random() < 0.5
            fixed = ctx.restrict(u, ctx.literal(bit, value))
            if fixed == ctx.false:
                value = not value
                fixed = ctx.restrict(u, ctx.literal(bit, value))
            assignment[bit] = value
            u = fixed
        values = ctx.decode(assignment, self.names, next=next)
        return tuple(values[n] for n in self.names)

    def admissible(
        self, rng: random.Random, values: dict[str, int], goal: int
    ) -> tuple[int, ...] | None:
        c = self.c
        ctx = c.context
        domain = ctx.exist(ctx.sys_next_bits, ctx.restrict(c.moves[goal], ctx.minterm(values)))
        return self._random(rng, domain, next=True)

    def initial(self, rng: random.Random) -> tuple[int, ...] | None:
        ctx = self.c.context
        return self._random(rng, ctx.exist(ctx.sys_bits, self.c.initial), next=False)


_CODES = {AssumptionBroken: 1, Fallback: 2, UnsafeFallback: 4, Resynchronized: 8}


def _record(controller: SymbolicController, cmd: str, result: StepResult) -> Record:
    code = 0
    violated: tuple[str, ...] = ()
    for event in result.events:
        code |= _CODES[type(event)]
        if isinstance(event, AssumptionBroken) and cmd == "s":
            violated = event.labels
    state = -1 if result.state is None else 0  # the symbolic mode has no state ids
    goal = -1 if result.goal is None else result.goal
    full = tuple(result.values[v.name] for v in controller.spec.variables)
    return (code, state, goal, full, violated)


def random_script(
    rng: random.Random,
    controller: SymbolicController,
    inputs: _Inputs,
    length: int,
    admissible_share: float = 0.75,
    fallback_steps: int | None = None,
) -> tuple[Script, list[Record]]:
    """Init, then steps that mostly take admissible inputs, with violations (two plays
    at once, an input changed, arbitrary inputs) and stretches that hold the inputs (so
    that the fallback resynchronises); the executor's records. ``fallback_steps``: end
    the script after that many steps in a row in fallback."""
    spec = controller.spec
    commands = [k for k, v in enumerate(spec.inputs) if v.role == "command"]
    names = inputs.names

    def arbitrary() -> tuple[int, ...]:
        return tuple(rng.randint(v.low, v.high) for v in spec.inputs)

    start = inputs.initial(rng)
    first = arbitrary() if start is None or rng.random() < 0.1 else start
    ex = SymbolicExecutor(controller)
    script: Script = [("i", first)]
    result = ex.reset(dict(zip(names, first, strict=True)))
    records = [_record(controller, "i", result)]
    last = first
    in_fallback = 0
    for _ in range(length):
        if fallback_steps is not None and in_fallback >= fallback_steps:
            break
        roll = rng.random()
        admissible = None
        if result.goal is not None and roll < admissible_share:
            admissible = inputs.admissible(rng, dict(result.values), result.goal)
        if admissible is not None:
            nxt = admissible
        elif roll < admissible_share + 0.05 and len(commands) >= 2:
            values = list(last)
            for k in rng.sample(commands, 2):
                values[k] = 1
            nxt = tuple(values)
        elif roll < admissible_share + 0.13 and last:
            values = list(last)
            k = rng.randrange(len(values))
            values[k] = rng.randint(spec.inputs[k].low, spec.inputs[k].high)
            nxt = tuple(values)
        elif roll < admissible_share + 0.2:
            nxt = last
        else:
            nxt = arbitrary()
        script.append(("s", nxt))
        result = ex.step(dict(zip(names, nxt, strict=True)))
        records.append(_record(controller, "s", result))
        in_fallback = in_fallback + 1 if result.state is None else 0
        last = nxt
    return script, records


@functools.cache
def batch(name: str, count: int) -> tuple[list[Script], list[list[Record]]]:
    controller = controllers()[name]
    rng = random.Random(sum(map(ord, name)) * 7919 + count)
    inputs = _Inputs(controller)
    scripts, expected = [], []
    for _ in range(count):
        script, records = random_script(rng, controller, inputs, rng.randint(1, 24))
        scripts.append(script)
        expected.append(records)
    return scripts, expected


# --- generated code runners -----------------------------------------------------------


@functools.cache
def rendered(name: str, lang: str) -> dict[str, str]:
    return render(controllers()[name], lang, mode="bdd", prefix="gen")  # type: ignore[arg-type]


def load_python(text: str, tmp: Path) -> ModuleType:
    path = tmp / "gen.py"
    path.write_text(text)
    module_name = f"playcall_symgen_{abs(hash(str(tmp)))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module


def run_python(module: ModuleType, controller: SymbolicController, script: Script) -> list[Record]:
    machine = module.Machine()
    names = [v.name for v in controller.spec.inputs]
    out: list[Record] = []
    for cmd, values in script:
        given = dict(zip(names, values, strict=True))
        code, outputs = machine.init(given) if cmd == "i" else machine.step(given)
        assert outputs == {
            v.name: machine.values[i]
            for i, v in enumerate(controller.spec.variables)
            if v.owner == "sys"
        }
        violated = tuple(machine.violated) if cmd == "s" else ()
        out.append((code, machine.state, machine.goal, tuple(machine.values), violated))
    return out


def build_c(name: str, tmp: Path) -> Path:
    assert GCC is not None
    controller = controllers()[name]
    for file, text in rendered(name, "c").items():
        (tmp / file).write_text(text)
    (tmp / "driver.c").write_text(render_driver(make_plan(controller, mode="bdd"), "gen"))
    exe = tmp / "driver"
    subprocess.run(
        [GCC, *CFLAGS, *STRICT, "-o", str(exe), str(tmp / "gen.c"), str(tmp / "driver.c")],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


def run_c(exe: Path, controller: SymbolicController, scripts: list[Script]) -> list[list[Record]]:
    lines = [" ".join([cmd, *map(str, values)]) for script in scripts for cmd, values in script]
    done = subprocess.run(
        [str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True
    )
    labels = [f.label for f in controller.spec.env_safety]
    positions = [k for k, v in enumerate(controller.spec.variables) if v.owner == "sys"]
    rows = iter(done.stdout.splitlines())
    results: list[list[Record]] = []
    for script in scripts:
        records: list[Record] = []
        for cmd, _ in script:
            head, values, flags, outs = next(rows).split("|")
            code, state, goal = map(int, head.split())
            full = tuple(map(int, values.split()))
            assert tuple(map(int, outs.split())) == tuple(full[p] for p in positions)
            bits = list(map(int, flags.split()))
            violated = (
                tuple(lab for lab, b in zip(labels, bits, strict=False) if b) if cmd == "s" else ()
            )
            records.append((code, state, goal, full, violated))
        results.append(records)
    return results


# --- the tests ------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_the_functions_choose_the_movechoosers_moves(name: str) -> None:
    """Goal by goal, the chosen relation read off the output functions is
    ``MoveChooser.choose(moves[j], j)``, node for node."""
    from dd import cudd

    controller = controllers()[name]
    functions = chosen_functions(controller)
    for j in range(controller.goal_count):
        want = cudd.copy_bdd(controller.chooser.choose(controller.moves[j], j), functions.bdd)
        assert functions.relation(j) == want, j


@pytest.mark.parametrize("name", NAMES)
def test_python_matches_the_symbolic_executor(name: str, tmp_path: Path) -> None:
    controller = controllers()[name]
    scripts, expected = batch(name, 500)
    module = load_python(rendered(name, "python")["gen.py"], tmp_path)
    assert module.SYMBOLIC and module.MODE == "bdd"
    assert SymbolicExecutor(controller).default_initial_inputs() == module.DEFAULT_INPUTS
    for script, want in zip(scripts, expected, strict=True):
        assert run_python(module, controller, script) == want, script


@needs_gcc
@pytest.mark.parametrize("name", NAMES)
def test_c_matches_the_symbolic_executor(name: str, tmp_path: Path) -> None:
    controller = controllers()[name]
    scripts, expected = batch(name, 500)
    got = run_c(build_c(name, tmp_path), controller, scripts)
    for script, have, want in zip(scripts, got, expected, strict=True):
        assert have == want, script


def test_the_sequences_cover_every_kind_of_step() -> None:
    """OK, violation + fallback, fallback alone, unsafe fallback, resynchronisation, and
    initial inputs outside the initial condition; over 5 000 steps per controller."""
    codes: set[int] = set()
    for name in NAMES:
        _, expected = batch(name, 500)
        assert sum(len(r) for r in expected) > 5000
        codes |= {r[0] for records in expected for r in records}
    assert {0, 1 | 2, 2, 8} <= codes, codes
    assert 4 & functools.reduce(int.__or__, codes), codes  # some unsafe fallback
    _, isr = batch("isr", 500)
    seen = {r[0] for records in isr for r in records}
    assert {0, 1 | 2, 8} <= seen


def test_a_controller_file_round_trip_gives_the_same_bytes() -> None:
    """Deterministic: the same controller, and the same controller read back from its
    version 2 file (a fresh manager), give the same bytes."""
    controller = controllers()["harbor"]
    again = controller_from_json(controller_to_json(controller))
    assert isinstance(again, SymbolicController) and again.explicit is None
    for lang in ("c", "python"):
        first = render(controller, lang, mode="bdd")  # type: ignore[arg-type]
        assert render(controller, lang, mode="bdd") == first  # type: ignore[arg-type]
        assert render(again, lang, mode="bdd") == first  # type: ignore[arg-type]


def test_the_table_mode_needs_the_explicit_machine(tmp_path: Path) -> None:
    controller = controllers()["isr"]
    with pytest.raises(CodegenError, match=r"--explicit.*--mode bdd"):
        generate(controller, "c", tmp_path)
    full = synthesize(controller.spec, explicit=True).controller
    assert isinstance(full, SymbolicController) and full.explicit is not None
    assert render(full, "c") == render(full.explicit, "c")
    # the bdd mode of a symbolic controller uses its BDDs even when it has the machine
    assert render(full, "c", mode="bdd") == render(controller, "c", mode="bdd")


def test_the_symbolic_mode_has_no_state_tables() -> None:
    controller = controllers()["isr"]
    files = rendered("isr", "c")
    header, source = files["gen.h"], files["gen.c"]
    assert "#define GEN_NUM_STATES 1" in header
    assert "#define GEN_SYMBOLIC 1" in header
    assert f"#define GEN_NUM_GOALS {controller.goal_count}" in header
    assert "state_values" not in source and "vkey" not in source
    table = build_symbolic_table(controller)
    assert table.goal_count == controller.goal_count
    assert table.bit_count == 13 + 1 + 2 + 7  # region has 2 bits, the goal counter 2
    assert table.node_count < 200
    python = rendered("isr", "python")["gen.py"]
    assert "STATE_VALUES" not in python and "SYMBOLIC = True" in python


def test_progress_notes() -> None:
    notes: list[str] = []
    render(controllers()["harbor"], "python", mode="bdd", progress=notes.append)
    assert notes[0] == "codegen: choosing moves for goal 1 of 7"
    assert "codegen: the goal counter" in notes


def _grid(tmp: Path) -> SymbolicController:
    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks.generators import grid_playbook_yaml
    finally:
        sys.path.remove(str(ROOT))
    path = tmp / "grid.yaml"
    path.write_text(grid_playbook_yaml(10, 10, 32, seed=0))
    controller = _symbolic(load_spec(path).spec)
    assert controller is not None
    return controller


def test_a_10x10_grid_with_32_plays_in_seconds(tmp_path: Path) -> None:
    """The scaled grid (34 goals, 99 variables, 160 bits): the symbolic mode is built in
    a few seconds, and its Python and C equal the executor on random walks."""
    controller = _grid(tmp_path)
    start = time.perf_counter()
    table = build_symbolic_table(controller)
    seconds = time.perf_counter() - start
    assert seconds < 30, seconds  # about 2.5 s on a 2-core machine
    assert table.bit_count == 160 and table.goal_count == 34
    plan = make_plan(controller, mode="bdd")
    program = Program(plan, table, "gen")  # the table built once, for both targets
    module = load_python(TARGETS["python"].render(program)["gen.py"], tmp_path)
    rng = random.Random(5)
    inputs = _Inputs(controller)
    scripts, expected = [], []
    for _ in range(12):
        # mostly admissible, and short stretches of fallback: the executor's fallback
        # (up to 4096 candidates, each checked against every safety formula in Python)
        # takes about a second per step on 50 outputs
        script, want = random_script(
            rng, controller, inputs, 40, admissible_share=0.95, fallback_steps=2
        )
        assert run_python(module, controller, script) == want
        scripts.append(script)
        expected.append(want)
    if GCC is None:
        return
    for name, text in TARGETS["c"].render(program).items():
        (tmp_path / name).write_text(text)
    (tmp_path / "driver.c").write_text(render_driver(plan, "gen"))
    exe = tmp_path / "driver"
    subprocess.run(
        [GCC, *CFLAGS, "-o", str(exe), str(tmp_path / "gen.c"), str(tmp_path / "driver.c")],
        check=True,
        capture_output=True,
        text=True,
    )
    assert run_c(exe, controller, scripts) == expected


def test_symbolic_c_has_no_heap_no_float_no_recursion_and_const_tables(tmp_path: Path) -> None:
    from .test_codegen import _functions

    files = render(controllers()["harbor"], "c", mode="bdd")
    source = files["playcall.c"]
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
    done: set[str] = set()
    for _ in range(len(calls)):
        done |= {n for n, callees in calls.items() if n not in done and callees <= done}
    assert done == set(calls), set(calls) - done
    for header in re.findall(r"\bfor \(([^)]*)\)", code):
        assert re.search(r"< (\d+u?|[A-Z_]+|cnt)\b|<= \d+|>= 0", header), header
    if GCC is not None:
        for name, text in files.items():
            (tmp_path / name).write_text(text)
        subprocess.run(
            [GCC, *CFLAGS, *STRICT, "-fstack-usage", "-c", "playcall.c"], cwd=tmp_path, check=True
        )
        usage = (tmp_path / "playcall.su").read_text()
        assert "dynamic" not in usage and "static" in usage


@needs_gcc
def test_symbolic_c_api(tmp_path: Path) -> None:
    """The API and result codes of the symbolic mode (the explicit mode's test program):
    state 0 under the controller, -1 in fallback, resynchronisation."""
    assert GCC is not None
    generate(controllers()["isr"], "c", tmp_path, mode="bdd")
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
    printf("%d %d %d\n", rc, (int)s.state, (int)s.goal);
    in.TrackTargetBC = 1;
    rc = playcall_step(&s, &in, &out);
    printf("%d %d %d\n", rc, out.region == PLAYCALL_region_R_BC, out.SearchArea);
    in.SearchForest = 1;
    rc = playcall_step(&s, &in, &out);
    printf("%d %d %d %d %d\n", rc, (int)s.state, (int)s.goal, s.violated[0], s.violated[1]);
    in.Fuel = 3;
    rc = playcall_step(&s, &in, &out);
    printf("%d %u\n", rc, (unsigned)s.step);  /* nothing changed */
    in.Fuel = 1;
    in.SearchForest = 0;
    rc = playcall_step(&s, &in, &out);
    printf("%d %d %u\n", rc, (int)s.state, (unsigned)s.step);
    printf("%d %d %d\n", PLAYCALL_NUM_STATES, PLAYCALL_NUM_GOALS, PLAYCALL_SYMBOLIC);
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
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    assert lines.splitlines() == [
        "-3",
        "-1",
        "-2",
        "0 0 0",
        "0 1 1",
        "3 -1 -1 1 1",
        "-2 2",
        "8 0 3",
        "1 4 1",
    ]


def test_symbolic_step_latency_reports_the_symbolic_implementations() -> None:
    from playcall.codegen.bench import symbolic_input_walk, symbolic_step_latency

    controller = controllers()["isr"]
    walk = symbolic_input_walk(controller, 50, seed=1)
    assert len(walk) == 51 and walk == symbolic_input_walk(controller, 50, seed=1)
    result = symbolic_step_latency(controller, 300)
    assert set(result) == {"executor", "python_bdd"} | ({"c_bdd"} if GCC else set())
    assert all(v > 0 for v in result.values())
    if GCC:
        assert result["c_bdd"] < result["executor"]
