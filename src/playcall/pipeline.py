"""The pipeline as a library: load an input, compile it, synthesize, verify.

This is the glue the CLI, the demo and the benchmarks share. Each step returns the typed
value of its stage; nothing here prints.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from playcall.controller.model import Controller
from playcall.errors import PlaycallError
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec

SLUGS_SUFFIXES = (".structuredslugs", ".slugsin")


@dataclass(frozen=True, slots=True)
class LoadedSpec:
    """A specification and, when it came from a playbook, the playbook."""

    spec: GR1Spec
    playbook: Playbook | None
    path: Path


def load_spec(path: str | Path, *, paper_literal: bool = False) -> LoadedSpec:
    """Load a playbook (YAML) or a slugs file and return its GR(1) specification."""
    file = Path(path)
    if file.suffix in SLUGS_SUFFIXES:
        from playcall.export.slugs_import import load_slugs

        return LoadedSpec(load_slugs(file), None, file)
    from playcall.playbook import load_playbook
    from playcall.spec.compiler import compile_playbook
    from playcall.spec.compiler import paper_literal as literal

    playbook = load_playbook(file)
    spec = literal(playbook) if paper_literal else compile_playbook(playbook)
    return LoadedSpec(spec, playbook, file)


@dataclass(frozen=True)
class Synthesis:
    """The result of synthesizing a specification."""

    spec: GR1Spec
    realizable: bool
    controller: Controller | None
    timings: tuple[tuple[str, float], ...]
    stats: tuple[tuple[str, str], ...]
    solution: Any  # the engine's Solution (symbolic winning region, rings, strategy)
    verification: Any = None  # playcall.verify.checker.VerificationResult, when verified


def synthesize(
    spec: GR1Spec,
    *,
    semantics: str = "slugs",
    vehicles: tuple[str, ...] = (),
    explicit: bool = True,
    max_states: int = 200_000,
    verify: bool = True,
) -> Synthesis:
    """Solve the GR(1) game; when realizable, extract the explicit controller and (unless
    ``verify=False``) check it with the independent verifier. A controller that fails
    verification is a bug in playcall: :class:`VerificationFailed` is raised."""
    from playcall.controller.build import controller_from_machine
    from playcall.synthesis import explicit_machine, solve

    timings: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    solution = solve(spec, semantics=semantics)  # type: ignore[arg-type]
    timings.append(("realizability", time.perf_counter() - t0))
    controller = None
    stats: list[tuple[str, str]] = [("semantics", semantics)]
    if solution.realizable and explicit:
        t0 = time.perf_counter()
        machine = explicit_machine(solution, max_states=max_states)
        timings.append(("strategy", time.perf_counter() - t0))
        controller = controller_from_machine(
            spec, machine, vehicles=vehicles, metadata=(("semantics", semantics),)
        )
    verification = None
    if controller is not None and verify:
        from playcall.verify.checker import verify_controller

        t0 = time.perf_counter()
        verification = verify_controller(controller)
        timings.append(("verify", time.perf_counter() - t0))
        if not verification.ok:
            raise VerificationFailed(verification)
    return Synthesis(
        spec,
        solution.realizable,
        controller,
        tuple(timings),
        tuple(stats),
        solution,
        verification,
    )


class VerificationFailed(PlaycallError):
    """The independent verifier rejected a synthesized controller (a bug: exit code 3)."""

    def __init__(self, result: Any) -> None:
        self.result = result
        super().__init__(result.summary())
