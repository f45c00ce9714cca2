"""Generated C and Python against the executor: the same outputs, state ids, goal counters,
violated assumptions, fallback and resynchronisation at every step, on thousands of
random input sequences (admissible moves, two plays at once, sensors changed against an
assumption, arbitrary inputs, initial inputs outside the initial condition)."""

from __future__ import annotations

import functools
import importlib.util
import itertools
import random
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from playcall.codegen import render
from playcall.codegen.c import render_driver
from playcall.codegen.plan import make_plan
from playcall.controller.model import Controller
from playcall.pipeline import load_spec, synthesize
from playcall.playbook import parse_playbook
from playcall.runtime.executor import (
    AssumptionBroken,
    Executor,
    Fallback,
    Resynchronized,
    StepResult,
    UnsafeFallback,
)
from playcall.spec.compiler import compile_playbook

from .support.randspec import random_spec

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
GCC = shutil.which("gcc")
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc is not installed: the C tests need it")
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1"]
STRICT = [
    "-Wshadow",
    "-Wconversion",
    "-Wsign-conversion",
    "-Wstrict-prototypes",
    "-Wmissing-prototypes",
    "-Wcast-qual",
    "-Wundef",
    "-Wvla",
]

Record = tuple[int, int, int, tuple[int, ...], tuple[str, ...]]
Script = list[tuple[str, tuple[int, ...]]]

# --- controllers ---------------------------------------------------------------------


@functools.cache
def isr_controller() -> Controller:
    result = synthesize(load_spec(ISR).spec, explicit=True)
    assert result.explicit is not None
    return result.explicit


def random_playbook_yaml(seed: int) -> str:
    """A small random playbook: 2-4 regions (star or explicit chain), 2-4 behaviors,
    sensors with shorthands, 1-3 plays, maybe a contingency and exclusive behaviors."""
    rng = random.Random(seed)
    regions = [f"R{k}" for k in range(rng.randint(2, 4))]
    behaviors = [f"B{k}" for k in range(rng.randint(2, 4))]
    missions = [f"M{k}" for k in range(rng.randint(0, 2))]
    healths = [f"H{k}" for k in range(rng.randint(0, 2))]
    plays = [f"P{k}" for k in range(rng.randint(1, 3))]
    lines = [f"playbook: random-{seed}", "vehicles: [v1]", f"hub: {regions[0]}", "regions:"]
    for k, r in enumerate(regions):
        lines.append(f"  {r}: {{polygon: [[{k}, 0], [{k + 1}, 0], [{k + 1}, 1], [{k}, 1]]}}")
    if rng.random() < 0.5:
        lines.append("adjacency: star")
    else:
        lines.append("adjacency:")
        for a, b in itertools.pairwise(regions):
            lines.append(f"  {a}: [{b}]")
    lines.append("behaviors:")
    tasks = ["AreaSearchTask", "LineSearchTask", "PointSearchTask", "LoiterTask"]
    for b in behaviors:
        lines.append(f"  {b}: {{task: {rng.choice(tasks)}}}")
    if missions or healths:
        lines.append("sensors:")
        for m in missions:
            extra = f", holds_until: {rng.choice(behaviors)}" if rng.random() < 0.4 else ""
            lines.append(f"  {m}: {{kind: mission{extra}}}")
        for h in healths:
            lines.append(f"  {h}: {{kind: health}}")
    lines.append("plays:")
    for p in plays:
        parts = [f"behavior_1: {rng.choice(behaviors)}", f"region_1: {rng.choice(regions)}"]
        if missions and rng.random() < 0.6:
            parts.append(f"mission_sensor: {rng.choice(missions)}")
            parts.append(f"behavior_2: {rng.choice(behaviors)}")
            parts.append(f"region_2: {rng.choice(regions)}")
        health = rng.sample(healths, rng.randint(0, len(healths)))
        parts.append(f"health: [{', '.join(health)}]")
        lines.append(f"  {p}: {{{', '.join(parts)}}}")
    if healths and rng.random() < 0.6:
        lines.append("contingencies:")
        lines.append(
            f"  - {{health_false: [{healths[0]}], behavior: {rng.choice(behaviors)}, "
            f"region: {regions[0]}}}"
        )
    if rng.random() < 0.4:
        lines.append("options: {exclusive_behaviors: true}")
    return "\n".join(lines) + "\n"


def _realizable(spec: Any) -> Controller | None:
    # vacuous specifications too: their environments break the assumptions, which is the
    # point of some of the random specs (the executor's fallbacks)
    try:
        result = synthesize(spec, max_states=5000, explicit=True, allow_vacuous=True)
    except Exception:
        return None
    if not result.realizable or result.explicit is None:
        return None
    return result.explicit


@functools.cache
def random_playbook_controllers() -> tuple[Controller, ...]:
    found: list[Controller] = []
    seed = 0
    while len(found) < 3 and seed < 200:
        seed += 1
        try:
            playbook = parse_playbook(random_playbook_yaml(seed), f"<random-{seed}>")
            spec = compile_playbook(playbook)
        except Exception:
            continue
        controller = _realizable(spec)
        if controller is not None and len(controller.states) > 3:
            found.append(controller)
    assert len(found) == 3
    return tuple(found)


# seeds of tests/support/randspec.py whose random sequences reach every kind of step:
# fallback without violation nor resynchronisation (90), unsafe fallback with (54, 159)
# and without (101) a violation
SPEC_SEEDS = (54, 90, 101, 159)


@functools.cache
def random_spec_controllers() -> tuple[Controller, ...]:
    found = [_realizable(random_spec(seed)) for seed in SPEC_SEEDS]
    assert all(c is not None for c in found)
    return tuple(c for c in found if c is not None)


def all_controllers() -> list[tuple[str, Controller]]:
    out = [("isr", isr_controller())]
    out += [(f"playbook{k}", c) for k, c in enumerate(random_playbook_controllers())]
    out += [(f"spec{k}", c) for k, c in enumerate(random_spec_controllers())]
    return out


CONTROLLER_IDS = ["isr", "playbook0", "playbook1", "playbook2", "spec0", "spec1", "spec2", "spec3"]


def controller_by_id(name: str) -> Controller:
    return dict(all_controllers())[name]


# --- random input sequences ----------------------------------------------------------


def random_inputs(rng: random.Random, controller: Controller) -> tuple[int, ...]:
    return tuple(rng.randint(v.low, v.high) for v in controller.spec.inputs)


def _inputs_of(controller: Controller, state: int) -> tuple[int, ...]:
    values = controller.states[state].values
    return tuple(values[p] for p in controller.input_positions)


def random_script(
    rng: random.Random, controller: Controller, length: int
) -> tuple[Script, list[Record]]:
    """One sequence and the executor's records for it: init, then steps that mostly
    follow admissible successors, with violations (two plays at once, an input changed
    against the assumptions, arbitrary inputs) and stretches that hold the inputs (so
    that the fallback resynchronises)."""
    spec = controller.spec
    positions = list(controller.input_positions)
    commands = [k for k, p in enumerate(positions) if spec.variables[p].role == "command"]
    if rng.random() < 0.1:
        first = random_inputs(rng, controller)
    else:
        first = _inputs_of(controller, rng.choice(controller.initial))
    script: Script = [("i", first)]
    ex = Executor(controller)
    records = [_record(controller, "i", ex.reset(_named(controller, first)))]
    last = first
    for _ in range(length):
        roll = rng.random()
        state = ex.state
        if state is not None and roll < 0.75 and controller.successors[state]:
            nxt = _inputs_of(controller, rng.choice(controller.successors[state]))
        elif roll < 0.8 and len(commands) >= 2:
            values = list(last)
            for k in rng.sample(commands, 2):
                values[k] = 1  # two plays at once
            nxt = tuple(values)
        elif roll < 0.88:
            values = list(last)
            k = rng.randrange(len(values))
            var = spec.variables[positions[k]]
            values[k] = rng.randint(var.low, var.high)  # one input changed
            nxt = tuple(values)
        elif roll < 0.95:
            nxt = last  # hold: lets the fallback resynchronise
        else:
            nxt = random_inputs(rng, controller)
        script.append(("s", nxt))
        records.append(_record(controller, "s", ex.step(_named(controller, nxt))))
        last = nxt
    return script, records


def _named(controller: Controller, values: tuple[int, ...]) -> dict[str, int]:
    return {v.name: x for v, x in zip(controller.spec.inputs, values, strict=True)}


_CODES = {AssumptionBroken: 1, Fallback: 2, UnsafeFallback: 4, Resynchronized: 8}


def _record(controller: Controller, cmd: str, result: StepResult) -> Record:
    code = 0
    violated: tuple[str, ...] = ()
    for event in result.events:
        code |= _CODES[type(event)]
        if isinstance(event, AssumptionBroken) and cmd == "s":
            violated = event.labels
    state = result.state if result.state is not None else -1
    goal = result.goal if result.goal is not None else -1
    full = tuple(result.values[v.name] for v in controller.spec.variables)
    return (code, state, goal, full, violated)


def run_executor(controller: Controller, script: Script) -> list[Record]:
    ex = Executor(controller)
    out: list[Record] = []
    for cmd, values in script:
        given = _named(controller, values)
        out.append(_record(controller, cmd, ex.reset(given) if cmd == "i" else ex.step(given)))
    return out


def scripts(
    controller: Controller, count: int, seed: int
) -> tuple[list[Script], list[list[Record]]]:
    rng = random.Random(seed)
    batch, expected = [], []
    for _ in range(count):
        script, records = random_script(rng, controller, rng.randint(1, 24))
        batch.append(script)
        expected.append(records)
    return batch, expected


# --- generated code runners -----------------------------------------------------------


def load_python(controller: Controller, mode: str, tmp: Path, layout: str = "auto") -> ModuleType:
    files = render(controller, "python", mode=mode, prefix="gen", layout=layout)  # type: ignore[arg-type]
    path = tmp / "gen.py"
    path.write_text(files["gen.py"])
    name = f"playcall_gen_{abs(hash((str(tmp), mode, layout)))}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def run_python(module: ModuleType, controller: Controller, script: Script) -> list[Record]:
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


def build_c(controller: Controller, mode: str, tmp: Path, layout: str = "auto") -> Path:
    assert GCC is not None
    files = render(controller, "c", mode=mode, prefix="gen", layout=layout)  # type: ignore[arg-type]
    for name, text in files.items():
        (tmp / name).write_text(text)
    (tmp / "driver.c").write_text(render_driver(make_plan(controller), "gen"))
    exe = tmp / "driver"
    subprocess.run(
        [GCC, *CFLAGS, *STRICT, "-o", str(exe), str(tmp / "gen.c"), str(tmp / "driver.c")],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


def run_c(exe: Path, controller: Controller, batch: list[Script]) -> list[list[Record]]:
    lines = []
    for script in batch:
        for cmd, values in script:
            lines.append(" ".join([cmd, *map(str, values)]))
    done = subprocess.run(
        [str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True
    )
    labels = [f.label for f in controller.spec.env_safety]
    output_positions = controller.output_positions
    rows = iter(done.stdout.splitlines())
    results: list[list[Record]] = []
    for script in batch:
        records: list[Record] = []
        for cmd, _ in script:
            head, values, flags, outs = next(rows).split("|")
            code, state, goal = map(int, head.split())
            full = tuple(map(int, values.split()))
            assert tuple(map(int, outs.split())) == tuple(full[p] for p in output_positions)
            bits = list(map(int, flags.split()))
            violated = (
                tuple(lab for lab, b in zip(labels, bits, strict=False) if b) if cmd == "s" else ()
            )
            records.append((code, state, goal, full, violated))
        results.append(records)
    return results


# --- the tests ------------------------------------------------------------------------


def test_random_controllers_are_varied() -> None:
    controllers = dict(all_controllers())
    assert len(controllers) == 8
    # the random playbooks exercise regions and behaviors, the random specs ints/enums
    assert any(
        any(v.role == "region" for v in c.spec.variables) for c in random_playbook_controllers()
    )
    assert any(any(v.kind == "int" for v in c.spec.variables) for c in random_spec_controllers())


@functools.cache
def cached_batch(name: str, count: int) -> tuple[list[Script], list[list[Record]]]:
    seed = sum(map(ord, name)) * 7919 + count
    return scripts(controller_by_id(name), count, seed)


def _coverage(expected: list[list[Record]]) -> set[int]:
    return {r[0] for records in expected for r in records}


@pytest.mark.parametrize("mode", ["table", "bdd"])
@pytest.mark.parametrize("name", CONTROLLER_IDS)
def test_python_matches_executor(name: str, mode: str, tmp_path: Path) -> None:
    controller = controller_by_id(name)
    batch, expected = cached_batch(name, 1000)
    module = load_python(controller, mode, tmp_path)
    for script, want in zip(batch, expected, strict=True):
        assert run_python(module, controller, script) == want, script


@needs_gcc
@pytest.mark.parametrize("mode", ["table", "bdd"])
@pytest.mark.parametrize("name", CONTROLLER_IDS)
def test_c_matches_executor(name: str, mode: str, tmp_path: Path) -> None:
    controller = controller_by_id(name)
    batch, expected = cached_batch(name, 1000)
    exe = build_c(controller, mode, tmp_path)
    got = run_c(exe, controller, batch)
    for script, have, want in zip(batch, got, expected, strict=True):
        assert have == want, script


@needs_gcc
@pytest.mark.parametrize("layout", ["dense", "sparse"])
def test_both_table_layouts_match(layout: str, tmp_path: Path) -> None:
    controller = isr_controller()
    batch, expected = cached_batch("isr", 1000)
    exe = build_c(controller, "table", tmp_path, layout=layout)
    assert run_c(exe, controller, batch[:300]) == expected[:300]
    module = load_python(controller, "table", tmp_path, layout=layout)
    for script, want in zip(batch[:300], expected[:300], strict=True):
        assert run_python(module, controller, script) == want


def test_the_sequences_cover_every_kind_of_step() -> None:
    """OK, violation + fallback, fallback alone, unsafe fallback with and without a
    violation, resynchronisation; over 10 000 steps per controller."""
    codes: set[int] = set()
    for name in CONTROLLER_IDS:
        _, expected = cached_batch(name, 1000)
        assert sum(len(r) for r in expected) > 10_000
        codes |= _coverage(expected)
    assert {0, 1 | 2, 2, 2 | 4, 1 | 2 | 4, 8} <= codes, codes
    _, isr = cached_batch("isr", 1000)
    assert {0, 1 | 2, 8} <= _coverage(isr)
