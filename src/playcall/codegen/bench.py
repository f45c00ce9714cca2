"""Step latency of the executor and of the generated code (for the benchmark runner).

:func:`step_latency` walks the controller along random admissible successors (seeded,
so every implementation steps the same inputs), then times ``n_steps`` steps of

* ``executor``: :class:`playcall.runtime.executor.Executor`;
* ``python`` / ``python_bdd``: the generated Python module, table and symbolic mode;
* ``c`` / ``c_bdd``: the generated C, compiled with ``gcc -O2`` into a driver that reads
  the input sequence first, then times the steps with ``clock_gettime`` (best of a few
  repetitions); left out when gcc is not installed.

Every figure is nanoseconds per step, including the input conversion each API does
(dicts for Python, structs for C).

:func:`symbolic_step_latency` does the same for a symbolic controller without its
explicit machine: the walk takes random admissible inputs read off its BDDs, and it times
:class:`playcall.runtime.symbolic.SymbolicExecutor` (``executor``) and the symbolic mode
(``python_bdd``, ``c_bdd``).
"""

from __future__ import annotations

import importlib.util
import random
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from playcall.codegen import render
from playcall.codegen.c import CNames
from playcall.codegen.plan import make_plan
from playcall.controller.model import Controller
from playcall.controller.symbolic import AnyController, SymbolicController
from playcall.runtime.executor import Executor
from playcall.runtime.symbolic import SymbolicExecutor
from playcall.symbolic.backend import Node


def input_walk(controller: Controller, n_steps: int, seed: int = 0) -> list[tuple[int, ...]]:
    """``n_steps + 1`` input vectors (the first for init): a random admissible walk."""
    rng = random.Random(seed)
    positions = controller.input_positions
    state = controller.initial[0]
    walk = [tuple(controller.states[state].values[p] for p in positions)]
    for _ in range(n_steps):
        succ = controller.successors[state]
        state = rng.choice(succ) if succ else state
        walk.append(tuple(controller.states[state].values[p] for p in positions))
    return walk


def _load(path: Path) -> ModuleType:
    name = f"playcall_bench_{path.stem}_{abs(hash(str(path)))}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def symbolic_input_walk(
    controller: SymbolicController, n_steps: int, seed: int = 0
) -> list[tuple[int, ...]]:
    """``n_steps + 1`` input vectors (the first for init): a walk of
    :class:`SymbolicExecutor` along random admissible inputs (each input bit random
    among the values that keep the inputs admissible)."""
    rng = random.Random(seed)
    ctx = controller.context
    names = [v.name for v in controller.spec.inputs]

    def pick(domain: Node, next: bool) -> tuple[int, ...]:
        u = domain & ctx.ranges(names, next=next)
        assignment: dict[str, bool] = {}
        for bit in ctx.bits_of(names, next=next):
            value = rng.random() < 0.5
            fixed = ctx.restrict(u, ctx.literal(bit, value))
            if fixed == ctx.false:
                value = not value
                fixed = ctx.restrict(u, ctx.literal(bit, value))
            assignment[bit] = value
            u = fixed
        values = ctx.decode(assignment, names, next=next)
        return tuple(values[n] for n in names)

    executor = SymbolicExecutor(controller)
    first = tuple(executor.default_initial_inputs()[n] for n in names)
    walk = [first]
    result = executor.reset(dict(zip(names, first, strict=True)))
    for _ in range(n_steps):
        if result.goal is None:  # pragma: no cover - the walk stays admissible
            walk.append(walk[-1])
            result = executor.step(dict(zip(names, walk[-1], strict=True)))
            continue
        here = ctx.restrict(controller.moves[result.goal], ctx.minterm(dict(result.values)))
        domain = ctx.exist(ctx.sys_next_bits, here)
        walk.append(walk[-1] if domain == ctx.false else pick(domain, True))
        result = executor.step(dict(zip(names, walk[-1], strict=True)))
    return walk


def _driver(controller: AnyController, prefix: str) -> str:
    plan = make_plan(controller, mode="bdd", layout="sparse")  # names and inputs only
    names = CNames.make(plan, prefix)
    fields = [names.fields[v.position] for v in plan.inputs]
    p = prefix
    reads = "\n".join(
        f'        if (scanf("%ld", &v) != 1) return 2;\n        seq[k].{f} = v;' for f in fields
    )
    return f"""#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{p}.h"

int main(int argc, char **argv) {{
    long n = 0, k, v;
    int rep, reps = argc > 1 ? atoi(argv[1]) : 5;
    double best = -1.0;
    volatile long sink = 0;
    {p}_inputs_t *seq;
    {p}_state_t s;
    {p}_outputs_t out;
    if (scanf("%ld", &n) != 1 || n < 1) return 2;
    seq = calloc((size_t)(n + 1), sizeof *seq);
    if (seq == NULL) return 3;
    for (k = 0; k <= n; k++) {{
{reads}
    }}
    for (rep = 0; rep < reps; rep++) {{
        struct timespec t0, t1;
        double ns;
        long acc = 0;
        {p}_init(&s, &seq[0], &out);
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (k = 1; k <= n; k++) {{
            acc += {p}_step(&s, &seq[k], &out);
        }}
        clock_gettime(CLOCK_MONOTONIC, &t1);
        sink += acc + s.state;
        ns = (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
        if (best < 0.0 || ns < best) best = ns;
    }}
    printf("%.3f %ld\\n", best / (double)n, (long)sink);
    free(seq);
    return 0;
}}
"""


def _time_python(step: object, inputs: list[dict[str, int]]) -> float:
    call = step.__call__  # type: ignore[operator]
    start = time.perf_counter_ns()
    for given in inputs:
        call(given)
    return (time.perf_counter_ns() - start) / max(len(inputs), 1)


def _time_c(
    controller: AnyController, walk: list[tuple[int, ...]], modes: list[tuple[str, str]], root: Path
) -> dict[str, float]:
    gcc = shutil.which("gcc")
    if gcc is None:
        return {}
    n_steps = len(walk) - 1
    result: dict[str, float] = {}
    text = f"{n_steps}\n" + "\n".join(" ".join(map(str, w)) for w in walk) + "\n"
    for mode, key in modes:
        build = root / f"c_{mode}"
        build.mkdir()
        for name, source in render(controller, "c", mode=mode, prefix="bench").items():  # type: ignore[arg-type]
            (build / name).write_text(source)
        (build / "driver.c").write_text(_driver(controller, "bench"))
        exe = build / "bench"
        subprocess.run(
            [
                gcc,
                "-std=c99",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-o",
                str(exe),
                str(build / "bench.c"),
                str(build / "driver.c"),
            ],
            check=True,
            capture_output=True,
            text=True,
        )
        done = subprocess.run(
            [str(exe), "5"], input=text, capture_output=True, text=True, check=True
        )
        result[key] = float(done.stdout.split()[0])
    return result


def _walk(
    controller: Any, make: Callable[[Any, int, int], list[tuple[int, ...]]], n_steps: int, seed: int
) -> tuple[list[tuple[int, ...]], list[dict[str, int]]]:
    """The input walk of ``n_steps`` steps, as value tuples and as input dictionaries."""
    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    walk = make(controller, n_steps, seed)
    names = [v.name for v in controller.spec.inputs]
    return walk, [dict(zip(names, w, strict=True)) for w in walk]


def symbolic_step_latency(
    controller: SymbolicController, n_steps: int, *, seed: int = 0
) -> dict[str, float]:
    """Nanoseconds per step of a symbolic controller: ``executor``
    (:class:`SymbolicExecutor`), ``python_bdd`` and, with gcc, ``c_bdd`` (the symbolic
    mode from its BDDs)."""
    walk, dicts = _walk(controller, symbolic_input_walk, n_steps, seed)
    result: dict[str, float] = {}
    executor = SymbolicExecutor(controller)
    executor.reset(dicts[0])
    result["executor"] = _time_python(executor.step, dicts[1:])
    with tempfile.TemporaryDirectory(prefix="playcall-bench-") as tmp:
        root = Path(tmp)
        path = root / "bench_bdd.py"
        path.write_text(render(controller, "python", mode="bdd", prefix="bench")["bench.py"])
        machine = _load(path).Machine()
        machine.init(dicts[0])
        result["python_bdd"] = _time_python(machine.step, dicts[1:])
        result.update(_time_c(controller, walk, [("bdd", "c_bdd")], root))
    return result


def step_latency(controller: Controller, n_steps: int, *, seed: int = 0) -> dict[str, float]:
    """Nanoseconds per step: ``executor``, ``python``, ``python_bdd``, and, with gcc,
    ``c`` and ``c_bdd``. The Python figures come from one pass over the walk, the C ones
    from the best of five."""
    walk, dicts = _walk(controller, input_walk, n_steps, seed)
    result: dict[str, float] = {}
    executor = Executor(controller)
    executor.reset(dicts[0])
    executor.step(dicts[1])  # warm up: builds the controller's successor index once
    executor.reset(dicts[0])
    result["executor"] = _time_python(executor.step, dicts[1:])
    with tempfile.TemporaryDirectory(prefix="playcall-bench-") as tmp:
        root = Path(tmp)
        for mode, key in (("table", "python"), ("bdd", "python_bdd")):
            path = root / f"bench_{mode}.py"
            path.write_text(render(controller, "python", mode=mode, prefix="bench")["bench.py"])  # type: ignore[arg-type]
            machine = _load(path).Machine()
            machine.init(dicts[0])
            result[key] = _time_python(machine.step, dicts[1:])
        result.update(_time_c(controller, walk, [("table", "c"), ("bdd", "c_bdd")], root))
    return result
