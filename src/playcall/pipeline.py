"""The pipeline as a library: load an input, compile it, synthesize, verify.

This is the glue the CLI, the demo and the benchmarks share. Each step returns the typed
value of its stage; nothing here prints.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from playcall.controller.model import Controller
from playcall.controller.symbolic import SymbolicController
from playcall.errors import PlaycallError, VacuousSpecification, VerificationFailed
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec

__all__ = [
    "ControllerMismatch",
    "LoadedController",
    "LoadedSpec",
    "Synthesis",
    "VacuousSpecification",
    "VerificationFailed",
    "check_vehicle",
    "controller_for",
    "is_controller_path",
    "load_spec",
    "synthesize",
    "synthesized_controller",
]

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


Progress = Callable[[str], None]

AUTO_EXPLICIT_STATES = 2_000
"""``synthesize(explicit=None)`` enumerates the explicit machine when it surely has at
most this many states (:func:`~playcall.controller.extract.reachable_bound`)."""


@dataclass(frozen=True)
class Synthesis:
    """The result of synthesizing a specification.

    ``controller`` is the symbolic controller (the product); ``explicit`` its explicit
    machine when it was enumerated; ``verification`` the symbolic verifier's result and
    ``explicit_verification`` the explicit checker's (for the explicit machine).
    ``vacuous``: realizable only because the assumptions can never hold (only with
    ``synthesize(allow_vacuous=True)``; otherwise that raises)."""

    spec: GR1Spec
    realizable: bool
    controller: SymbolicController | None
    timings: tuple[tuple[str, float], ...]
    stats: tuple[tuple[str, str], ...]
    solution: Any  # the engine's Solution (symbolic winning region, rings)
    verification: Any = None  # playcall.verify.symbolic.SymbolicVerificationResult
    explicit: Controller | None = None
    explicit_verification: Any = None  # playcall.verify.checker.VerificationResult
    vacuous: bool = False


def synthesize(
    spec: GR1Spec,
    *,
    semantics: str = "slugs",
    vehicles: tuple[str, ...] = (),
    explicit: bool | None = None,
    max_states: int = 200_000,
    auto_explicit_states: int = AUTO_EXPLICIT_STATES,
    verify: bool = True,
    verify_explicit: bool = False,
    allow_vacuous: bool = False,
    progress: Progress | None = None,
) -> Synthesis:
    """Solve the GR(1) game; when realizable, build the symbolic controller and (unless
    ``verify=False``) prove it with the independent symbolic verifier.

    ``explicit``: ``True`` also enumerates the explicit machine (at most ``max_states``
    states, else :class:`~playcall.controller.extract.StateLimitExceeded`) and checks it
    with the explicit verifier; ``None`` (default) does so only when the machine is small
    (:func:`~playcall.controller.extract.reachable_bound` at most
    ``auto_explicit_states``); ``False`` never. ``verify_explicit`` also checks the
    explicit machine with the explicit-state verifier (it is the verified symbolic
    controller's reachable part, so this is a cross-check; its cost grows with states ×
    input valuations). A
    controller that fails verification is a bug in playcall: :class:`VerificationFailed`
    is raised.

    A realizable specification is then checked for vacuity (a few controllable
    predecessors, :mod:`playcall.verify.vacuity`): when the vehicle wins without its goals
    because the assumptions can never hold, :class:`VacuousSpecification` is raised (with
    why and a minimal core of the conflicting parts), unless ``allow_vacuous`` (then the
    result has ``vacuous=True``)."""
    from playcall.controller.build import symbolic_controller
    from playcall.synthesis import solve

    timings: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    solution = solve(spec, semantics=semantics, progress=progress)  # type: ignore[arg-type]
    timings.append(("realizability", time.perf_counter() - t0))
    stats: list[tuple[str, str]] = [("semantics", semantics)]
    if not solution.realizable:
        return Synthesis(spec, False, None, tuple(timings), tuple(stats), solution)
    from playcall.verify.vacuity import find_vacuity, is_vacuous

    t0 = time.perf_counter()
    vacuous = is_vacuous(solution)
    timings.append(("vacuity", time.perf_counter() - t0))
    if vacuous and not allow_vacuous:
        found = find_vacuity(spec, semantics, solution=solution)
        assert found is not None
        raise VacuousSpecification(found)
    t0 = time.perf_counter()
    controller = symbolic_controller(
        solution, vehicles=vehicles, metadata=(("semantics", semantics),), progress=progress
    )
    timings.append(("strategy", time.perf_counter() - t0))
    verification = None
    if verify:
        from playcall.verify.symbolic import verify_symbolic

        t0 = time.perf_counter()
        verification = verify_symbolic(controller)
        timings.append(("verify", time.perf_counter() - t0))
        if not verification.ok:
            raise VerificationFailed(verification)
    machine = None
    explicit_verification = None
    if explicit is None:
        from playcall.controller.extract import reachable_bound

        explicit = auto_explicit_states > 0 and reachable_bound(controller) <= auto_explicit_states
    if explicit:
        from playcall.controller.extract import explicit_controller

        t0 = time.perf_counter()
        machine = explicit_controller(controller, max_states=max_states, progress=progress)
        timings.append(("explicit", time.perf_counter() - t0))
        controller = replace(controller, explicit=machine)
        if verify and verify_explicit:
            from playcall.verify.checker import verify_controller

            t0 = time.perf_counter()
            explicit_verification = verify_controller(machine)
            timings.append(("verify explicit", time.perf_counter() - t0))
            if not explicit_verification.ok:
                raise VerificationFailed(explicit_verification)
    return Synthesis(
        spec,
        True,
        controller,
        tuple(timings),
        tuple(stats),
        solution,
        verification,
        machine,
        explicit_verification,
        vacuous,
    )


def synthesized_controller(
    spec: GR1Spec,
    *,
    semantics: str = "slugs",
    vehicles: tuple[str, ...] = (),
    cache: bool = True,
    allow_vacuous: bool = False,
    progress: Progress | None = None,
) -> SymbolicController:
    """The verified symbolic controller of ``spec``, from the controller cache
    (:mod:`playcall.controller.cache`) when it holds this spec's, else synthesized (and
    stored). Raises :class:`~playcall.errors.UnrealizableError` when unrealizable and
    :class:`VacuousSpecification` when vacuous (unless ``allow_vacuous``; a vacuous
    controller is never stored in the cache)."""
    from playcall.controller import cache as controller_cache
    from playcall.errors import UnrealizableError

    key = controller_cache.cache_key(spec, semantics, vehicles)
    if cache:
        found = controller_cache.load_cached(key)
        if isinstance(found, SymbolicController):
            return found
    result = synthesize(
        spec,
        semantics=semantics,
        vehicles=vehicles,
        allow_vacuous=allow_vacuous,
        progress=progress,
    )
    if result.controller is None:
        raise UnrealizableError(f"{spec.name} is unrealizable")
    if cache and not result.vacuous:
        controller_cache.store(key, result.controller)
    return result.controller


class ControllerMismatch(PlaycallError):
    """A controller was given for a vehicle that it does not list (exit code 2)."""


@dataclass(frozen=True, slots=True)
class LoadedController:
    """What :func:`controller_for` found: the controller, and the playbook it was
    synthesized from (``None`` for a controller file or a slugs file)."""

    controller: SymbolicController | Controller
    playbook: Playbook | None
    source: str


def is_controller_path(path: str | Path) -> bool:
    """A controller file (JSON) rather than a playbook or slugs file: by its name, or, for
    other names, by its first non-blank character."""
    name = str(path)
    if name.endswith(".json"):
        return True
    if name.endswith((".yaml", ".yml", *SLUGS_SUFFIXES)):
        return False
    try:
        with open(path, "rb") as handle:
            head = handle.read(256).lstrip()
    except OSError:
        return False
    return head.startswith(b"{")


def check_vehicle(controller: SymbolicController | Controller, vehicle: str, source: str) -> None:
    """Refuse (:class:`ControllerMismatch`) a controller that does not list ``vehicle``."""
    if vehicle not in controller.vehicles:
        listed = ", ".join(controller.vehicles) or "no vehicle at all"
        raise ControllerMismatch(
            f"the controller {source} ({controller.name}) is not for vehicle {vehicle}: it "
            f"lists {listed}. Synthesize one from a playbook whose `vehicles:` include "
            f"{vehicle}"
        )


def controller_for(
    source: str | Path | Playbook,
    *,
    vehicle: str | None = None,
    semantics: str = "slugs",
    cache: bool = True,
    progress: Progress | None = None,
) -> LoadedController:
    """The controller of ``source``, the one way every command and the fleet get one:

    * a controller file (:func:`is_controller_path`) is loaded (either format version);
    * a playbook or slugs file is loaded and compiled, and its verified symbolic
      controller is taken from the controller cache or synthesized (and stored);
    * a :class:`~playcall.playbook.model.Playbook` already loaded, likewise.

    With ``vehicle``, the controller must list it (:class:`ControllerMismatch`).
    Raises :class:`~playcall.errors.UnrealizableError` (naming the source and `playcall
    explain`) when the specification is unrealizable, :class:`VacuousSpecification` when
    it is vacuous, :class:`~playcall.errors.InputError` for bad input."""
    from playcall.errors import UnrealizableError

    playbook: Playbook | None
    if isinstance(source, Playbook):
        from playcall.spec.compiler import compile_playbook

        shown = str(source.source)
        spec, playbook = compile_playbook(source), source
    elif is_controller_path(source):
        from playcall.controller.jsonio import load_controller

        shown = str(source)
        found = LoadedController(load_controller(source), None, shown)
        if vehicle is not None:
            check_vehicle(found.controller, vehicle, shown)
        return found
    else:
        shown = str(source)
        loaded = load_spec(source)
        spec, playbook = loaded.spec, loaded.playbook
    vehicles = playbook.vehicles if playbook is not None else ()
    try:
        controller = synthesized_controller(
            spec, semantics=semantics, vehicles=vehicles, cache=cache, progress=progress
        )
    except UnrealizableError:
        raise UnrealizableError(
            f"{spec.name} ({shown}) is unrealizable; run `playcall explain {shown}` to see why"
        ) from None
    if vehicle is not None:
        check_vehicle(controller, vehicle, shown)
    return LoadedController(controller, playbook, shown)
