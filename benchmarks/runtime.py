"""Runtime benchmark rows: controller step latency and fleet messaging.

    ./run bench --runtime          (or: python benchmarks/runtime.py [--quick])

Prints two Markdown tables:

* step latency (ns per step) of the executor, the generated Python and the generated C,
  on the ISR controller and on a grid playbook (``playcall.codegen.bench.step_latency``),
  and of the symbolic executor (the symbolic controller, BDD operations per step) on the
  same input walk;
* call → first state change latency (median, p99) over the embedded bus and over Zenoh
  on loopback, and the largest simulated fleet one machine sustains at 10 state updates
  per second per vehicle with every message logged (``playcall.fleet.bench``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from generators import grid_playbook_yaml  # noqa: E402

from playcall.codegen.bench import step_latency  # noqa: E402
from playcall.pipeline import load_spec, synthesize  # noqa: E402
from playcall.playbook import parse_playbook  # noqa: E402
from playcall.spec.compiler import compile_playbook  # noqa: E402


def _explicit(result: object) -> object:
    """The explicit machine of a synthesis result: ``synthesize`` returns a symbolic
    controller that carries it as ``.explicit`` when asked (``explicit=True``); older
    versions returned the explicit controller itself."""
    controller = result.controller  # type: ignore[attr-defined]
    return getattr(controller, "explicit", None) or controller


def _controllers(quick: bool) -> list[tuple[str, object, object]]:
    out: list[tuple[str, object, object]] = []
    isr_spec = load_spec(HERE.parent / "examples" / "isr" / "playbook.yaml").spec
    result = synthesize(isr_spec, explicit=True)
    out.append(("ISR demo", _explicit(result), result.controller))
    width, plays = (3, 3) if quick else (5, 7)
    grid = compile_playbook(parse_playbook(grid_playbook_yaml(width, width, plays, seed=1)))
    result = synthesize(grid, explicit=True, max_states=500_000)
    out.append((f"grid {width}x{width}/{plays}", _explicit(result), result.controller))
    return out


def _symbolic_ns(machine: object, symbolic: object, steps: int) -> float:
    """ns per step of :class:`SymbolicExecutor` on the benchmark's input walk."""
    import time
    from dataclasses import replace

    from playcall.codegen.bench import input_walk
    from playcall.runtime.symbolic import SymbolicExecutor

    names = [machine.spec.variables[p].name for p in machine.input_positions]  # type: ignore[attr-defined]
    walk = [dict(zip(names, v, strict=True)) for v in input_walk(machine, steps)]  # type: ignore[arg-type]
    executor = SymbolicExecutor(replace(symbolic, explicit=None))  # type: ignore[type-var]
    executor.reset(walk[0])
    start = time.perf_counter()
    for inputs in walk[1:]:
        executor.step(inputs)
    return (time.perf_counter() - start) / max(1, len(walk) - 1) * 1e9


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small rows, short runs")
    parser.add_argument("--no-fleet", action="store_true", help="skip the fleet rows")
    args = parser.parse_args(argv)
    steps = 5_000 if args.quick else 50_000
    print(
        "| controller | states | executor ns/step | symbolic executor ns/step "
        "| Python ns/step | C ns/step | C (BDD) ns/step |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, controller, symbolic in _controllers(args.quick):
        assert controller is not None
        ns = step_latency(controller, steps)  # type: ignore[arg-type]
        ns["symbolic"] = _symbolic_ns(controller, symbolic, min(steps, 2_000))
        states = len(controller.states)  # type: ignore[attr-defined]

        def cell(key: str, ns: dict[str, float] = ns) -> str:
            return f"{ns[key]:,.0f}" if key in ns else "n/a (no gcc)"

        print(
            f"| {name} | {states} | {cell('executor')} | {cell('symbolic')} | "
            f"{cell('python')} | {cell('c')} | {cell('c_bdd')} |"
        )
    if args.no_fleet:
        return 0
    from playcall.fleet.bench import call_latency, max_fleet

    print()
    print("| fleet measure | embedded bus | Zenoh (loopback) |")
    print("|---|---|---|")
    samples = 30 if args.quick else 200
    lat = {t: call_latency(samples=samples, transport=t) for t in ("embedded", "zenoh")}
    print(
        "| call → first state change, median / p99 (ms) | "
        f"{lat['embedded'].median_ms:.2f} / {lat['embedded'].p99_ms:.2f} | "
        f"{lat['zenoh'].median_ms:.2f} / {lat['zenoh'].p99_ms:.2f} |"
    )
    budget = 30.0 if args.quick else 120.0
    fleets = {t: max_fleet(transport=t, budget=budget) for t in ("embedded", "zenoh")}

    def size(result: object) -> str:
        # ``bounded``: the search stopped at its cap or its time budget: a lower bound
        n = result.max_vehicles  # type: ignore[attr-defined]
        return f"≥ {n}" if result.bounded else str(n)  # type: ignore[attr-defined]

    print(
        "| largest fleet at 10 updates/s/vehicle, all logged | "
        f"{size(fleets['embedded'])} | {size(fleets['zenoh'])} |"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
