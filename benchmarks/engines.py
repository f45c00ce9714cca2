"""The two engines the runner times, behind one interface.

``run_engine(name, spec)`` returns a dict with ``realizable``, ``solve_s`` (GR1Spec to
the realizability answer, BDD construction included) and ``strategy_s`` (strategy
construction after solving, or None), plus engine details. Both engines run in the same
kind of fresh worker process, so their times and peak memory compare.
"""

from __future__ import annotations

import importlib
import inspect
import time
from typing import Any

from playcall.spec.model import GR1Spec

ENGINES = ("playcall", "omega")


def playcall_unavailable() -> str | None:
    """Why the playcall engine cannot be timed (None if it can)."""
    try:
        synthesis = importlib.import_module("playcall.synthesis")
    except Exception as exc:  # the engine is being written concurrently
        return f"playcall.synthesis does not import: {exc}"
    if not callable(getattr(synthesis, "solve", None)):
        return "playcall.synthesis.solve is not available yet"
    return None


def _strategy_function(synthesis: Any) -> Any:
    for name in ("extract_strategy", "strategy", "synthesize_strategy", "make_strategy"):
        fn = getattr(synthesis, name, None)
        if callable(fn):
            return fn
    return None


def run_playcall(spec: GR1Spec) -> dict[str, Any]:
    synthesis = importlib.import_module("playcall.synthesis")
    solve = synthesis.solve
    kwargs: dict[str, Any] = {}
    if "semantics" in inspect.signature(solve).parameters:
        kwargs["semantics"] = "slugs"
    t0 = time.perf_counter()
    solution = solve(spec, **kwargs)
    t1 = time.perf_counter()
    realizable = bool(solution.realizable)
    strategy_s: float | None = None
    extract = _strategy_function(synthesis)
    if realizable:
        if extract is not None:
            extract(solution)
            strategy_s = time.perf_counter() - t1
        elif callable(getattr(solution, "strategy", None)):
            solution.strategy()
            strategy_s = time.perf_counter() - t1
    return {"realizable": realizable, "solve_s": t1 - t0, "strategy_s": strategy_s}


def run_omega(spec: GR1Spec) -> dict[str, Any]:
    from benchmarks.omega_bridge import solve_with_omega

    result = solve_with_omega(spec)
    return {
        "realizable": result.realizable,
        "solve_s": result.build_s + result.solve_s,
        "build_s": result.build_s,
        "fixpoint_s": result.solve_s,
        "strategy_s": result.transducer_s,
        "bdd_nodes": result.bdd_nodes,
    }


def run_engine(name: str, spec: GR1Spec) -> dict[str, Any]:
    if name == "playcall":
        return run_playcall(spec)
    if name == "omega":
        return run_omega(spec)
    raise ValueError(f"unknown engine {name!r}; known: {', '.join(ENGINES)}")
