"""The two engines the runner times, behind one interface.

``run_engine(name, spec)`` returns a dict with ``realizable``, ``realizability_s``
(GR1Spec to the realizability answer, BDD construction included) and ``strategy_s``
(GR1Spec to a runnable strategy: playcall's symbolic strategy, omega's transducer; None
when unrealizable), plus engine details. Both engines run in the same kind of fresh
worker process, so their times and peak memory compare.

slugs, the yardstick of the engine table's ``--slugs`` column, is timed as a whole process
(``run_slugs``) on a ``.slugsin`` of the same spec (``write_slugsin``).
"""

from __future__ import annotations

import importlib
import signal
import time
from pathlib import Path
from typing import Any

from playcall.spec.model import GR1Spec

ENGINES = ("playcall", "omega")


def playcall_unavailable() -> str | None:
    """Why the playcall engine cannot be timed (None if it can)."""
    try:
        synthesis = importlib.import_module("playcall.synthesis")
    except Exception as exc:  # the engine is written concurrently
        return f"playcall.synthesis does not import: {exc}"
    if not callable(getattr(synthesis, "solve", None)):
        return "playcall.synthesis.solve is not available yet"
    return None


def peak_rss_mb() -> float:
    """This process's peak resident memory so far (``getrusage``; CUDD included)."""
    import resource
    import sys

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024  # bytes / KiB


class _OutOfTime(Exception):
    pass


def _explicit(strategy: Any, max_states: int, budget_s: float) -> dict[str, Any]:
    """Time ``explicit_machine`` up to ``max_states`` states and ``budget_s`` seconds (a
    single state of a wide spec can have 2^inputs successors, so a state bound alone does
    not bound the time)."""
    from playcall.synthesis import StateLimitExceeded, explicit_machine

    def out_of_time(signum: int, frame: Any) -> None:
        raise _OutOfTime

    use_alarm = budget_s > 0 and hasattr(signal, "setitimer")
    if use_alarm:
        previous = signal.signal(signal.SIGALRM, out_of_time)
        signal.setitimer(signal.ITIMER_REAL, budget_s)
    t0 = time.perf_counter()
    try:
        states: int | str = len(explicit_machine(strategy, max_states=max_states))
    except StateLimitExceeded:
        states = f"> {max_states}"
    except _OutOfTime:
        states = f"> {budget_s:g} s"
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    return {"explicit_states": states, "explicit_s": time.perf_counter() - t0}


def run_playcall(
    spec: GR1Spec, *, explicit_states: int = 0, explicit_budget_s: float = 10.0
) -> dict[str, Any]:
    """playcall's engine: ``solve(spec, semantics="slugs")``.

    * ``realizability_s``: ``solve`` with ``SolverOptions(realizability_only=True)`` (the
      fixpoint may stop as soon as an initial state is lost; no rings kept);
    * ``strategy_s``: spec to a runnable strategy: ``solve`` keeping the rings, then
      ``SymbolicStrategy(solution)`` (the symbolic strategy, stepped lazily);
    * ``explicit_s`` / ``explicit_states``: enumerating the explicit controller
      (``explicit_machine``) up to ``explicit_states`` states and ``explicit_budget_s``
      seconds (skipped when ``explicit_states`` is 0).
    """
    from playcall.synthesis import SolverOptions, SymbolicStrategy, solve

    t0 = time.perf_counter()
    quick = solve(spec, semantics="slugs", options=SolverOptions(realizability_only=True))
    t1 = time.perf_counter()
    solution = solve(spec, semantics="slugs")
    strategy = SymbolicStrategy(solution) if solution.realizable else None
    t2 = time.perf_counter()
    out: dict[str, Any] = {
        "realizable": bool(solution.realizable),
        "realizability_s": t1 - t0,
        "strategy_s": t2 - t1 if strategy is not None else None,
        "stats": solution.stats.as_dict(),
    }
    if bool(quick.realizable) != bool(solution.realizable):
        out["note"] = "realizability_only and the full solve disagree"
    out["strategy_peak_mb"] = peak_rss_mb()  # before the explicit controller's own memory
    if strategy is not None and explicit_states > 0:
        out.update(_explicit(strategy, explicit_states, explicit_budget_s))
    return out


def run_omega(
    spec: GR1Spec, *, explicit_states: int = 0, explicit_budget_s: float = 0.0
) -> dict[str, Any]:
    """omega: ``realizability_s`` is GR1Spec → BDDs → Streett(1) fixpoint → initial check;
    ``strategy_s`` adds ``make_streett_transducer`` (spec to a runnable strategy)."""
    from benchmarks.omega_bridge import solve_with_omega

    del explicit_states, explicit_budget_s  # omega has no explicit controller
    result = solve_with_omega(spec)
    realizability = result.build_s + result.solve_s
    return {
        "realizable": result.realizable,
        "realizability_s": realizability,
        "strategy_s": None if result.transducer_s is None else realizability + result.transducer_s,
        "build_s": result.build_s,
        "fixpoint_s": result.solve_s,
        "transducer_s": result.transducer_s,
        "bdd_nodes": result.bdd_nodes,
    }


def _tiny_spec() -> GR1Spec:
    from playcall.ltl.ast import Iff, Next, Var
    from playcall.spec.model import SpecFormula, Variable

    return GR1Spec(
        "warm-up",
        (Variable("r", "env"), Variable("g", "sys")),
        sys_safety=(SpecFormula(Iff(Next(Var("g")), Next(Var("r")))),),
        env_liveness=(SpecFormula(Var("r")),),
        sys_liveness=(SpecFormula(Var("g")),),
    )


def warm_up(name: str) -> None:
    """Solve a two-variable spec once, untimed, so that one-time costs (lazy imports,
    parser tables, the first CUDD manager) are not charged to the first row."""
    run_engine(name, _tiny_spec())


def run_engine(
    name: str, spec: GR1Spec, *, explicit_states: int = 0, explicit_budget_s: float = 10.0
) -> dict[str, Any]:
    if name == "playcall":
        return run_playcall(
            spec, explicit_states=explicit_states, explicit_budget_s=explicit_budget_s
        )
    if name == "omega":
        return run_omega(spec)
    raise ValueError(f"unknown engine {name!r}; known: {', '.join(ENGINES)}")


# --- slugs, the yardstick: a whole process on the row's .slugsin ------------------------------

SLUGS_WARM_UP = "[INPUT]\nr\n\n[OUTPUT]\ng\n\n[SYS_TRANS]\n| ! r' g'\n\n[SYS_LIVENESS]\ng\n"


def write_slugsin(
    spec: GR1Spec | None, target: Path, *, structured: Path | None, compiler: Path | None
) -> str:
    """Write the row's ``.slugsin`` for slugs (untimed) and say how it was made: slugs' own
    compiler on the row's ``.structuredslugs`` file when both exist, otherwise playcall's
    exporter (``to_slugsin``) on the GR1Spec that playcall solves."""
    if structured is not None and compiler is not None:
        from benchmarks.commands import compile_structuredslugs

        error = compile_structuredslugs(compiler, structured, target)
        if error is None:
            return "slugs' compiler"
    if spec is None:
        raise ValueError("no spec to export and no structuredslugs file to compile")
    from playcall.export.slugsin import to_slugsin

    target.write_text(to_slugsin(spec), encoding="utf-8")
    return "playcall's exporter"


def run_slugs(binary: Path, slugsin: Path, timeout: float) -> dict[str, Any]:
    """One slugs cell: ``slugs FILE.slugsin`` as a whole process (start to exit, wall
    clock), its verdict from the ``RESULT:`` line; ``realizability_s`` is the wall clock."""
    from benchmarks.commands import interpret, time_process

    raw = time_process([str(binary), str(slugsin)], timeout)
    cell = interpret("slugs", raw)
    if cell["status"] == "ok":
        cell["realizability_s"] = cell["wall_s"]
    return cell
