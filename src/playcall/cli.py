"""The ``playcall`` command: the only module that prints.

Exit codes: 0 success (realizable), 1 unrealizable, 2 invalid input or usage, 3 internal
error (a bug: please report it). Set ``PLAYCALL_DEBUG=1`` to see tracebacks.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from playcall import __version__
from playcall.errors import (
    Diagnostic,
    InputError,
    PlaycallError,
    SourceLocation,
    UnrealizableError,
    VerificationFailed,
)

F = TypeVar("F", bound=Callable[..., Any])

EXIT_OK = 0
EXIT_UNREALIZABLE = 1
EXIT_INVALID = 2
EXIT_INTERNAL = 3


def _fail(message: str, code: int) -> None:
    click.echo(message, err=True)
    sys.exit(code)


def handle_errors(func: F) -> F:
    """Turn typed errors into messages and exit codes; never show a traceback."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except InputError as error:
            count = len(error.diagnostics)
            _fail(error.render() + f"\n{count} error{'s' if count != 1 else ''}", EXIT_INVALID)
        except VerificationFailed as error:
            _print_violations(error.result)
            _fail(f"internal error: {error} (a bug in playcall; please report it)", EXIT_INTERNAL)
        except UnrealizableError as error:
            _fail(f"unrealizable: {error}", EXIT_UNREALIZABLE)
        except PlaycallError as error:
            _fail(f"error: {error}", EXIT_INVALID)
        except KeyboardInterrupt:
            _fail("interrupted", 130)
        except (click.exceptions.Exit, click.ClickException, SystemExit):
            raise
        except Exception as error:  # a bug: say so plainly
            if os.environ.get("PLAYCALL_DEBUG"):
                traceback.print_exc()
            _fail(
                f"internal error: {type(error).__name__}: {error}\n"
                "This is a bug in playcall; please report it "
                "(run with PLAYCALL_DEBUG=1 for a traceback).",
                EXIT_INTERNAL,
            )
        return None

    return wrapper  # type: ignore[return-value]


def write_atomic(path: Path, text: str) -> None:
    """Write a file so that readers never see half of it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _emit(text: str, output: str | None) -> None:
    if output:
        write_atomic(Path(output), text)
    else:
        click.echo(text, nl=False)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="playcall")
def main() -> None:
    """playcall: from Playbooks to correct-by-construction vehicle controllers.

    A Playbook (YAML) is validated, translated into a GR(1) specification with the
    templates of Apker, Johnson and Humphrey, synthesized into a finite-state controller,
    verified, and run. Exit codes: 0 ok/realizable, 1 unrealizable, 2 invalid input,
    3 internal error.
    """


SPEC_FORMATS = ["text", "latex", "json", "structuredslugs", "slugsin", "spectra", "tlsf", "ltlmop"]


@main.command("spec")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(SPEC_FORMATS),
    default="text",
    show_default=True,
    help="text: grouped by part with provenance; latex: the paper's notation; "
    "json: the stable structure of docs/spec-json.md; structuredslugs, slugsin, spectra, "
    "tlsf, ltlmop: the other tools' formats (docs/export.md).",
)
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write to a file.")
@click.option(
    "--paper-literal",
    is_flag=True,
    help="Undo fixes 2 and 3 of docs/semantics.md (unmerged behaviors, printed "
    "contingency (7)).",
)
@handle_errors
def spec_command(playbook: str, fmt: str, output: str | None, paper_literal: bool) -> None:
    """Print the GR(1) specification of PLAYBOOK.

    Deliberate deviations from the printed paper, numbered and explained in
    docs/semantics.md: exactly-one region instead of a parity (⊻) chain (fix 1); all
    uses of a behavior merged into one biconditional (fix 2); contingency (7) triggered
    by the failed health sensors (fix 3). Options merge_behaviors: false and
    contingency: paper, or --paper-literal, restore the paper's forms.
    """
    from playcall.pipeline import load_spec
    from playcall.spec.render import render_json, render_latex, render_text

    loaded = load_spec(playbook, paper_literal=paper_literal)
    spec = loaded.spec
    renderers = {"text": render_text, "latex": render_latex, "json": render_json}
    if fmt in renderers:
        _emit(renderers[fmt](spec), output)
        return
    from playcall.export import export_spec

    _emit(export_spec(spec, fmt, playbook=loaded.playbook), output)


@main.command("schema")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write to a file.")
@handle_errors
def schema_command(output: str | None) -> None:
    """Print the JSON Schema of the Playbook format (for editors)."""
    from playcall.playbook import playbook_json_schema

    _emit(json.dumps(playbook_json_schema(), indent=2) + "\n", output)


def _load(path: str) -> Any:
    from playcall.pipeline import load_spec

    return load_spec(path)


def _print_warnings(loaded: Any) -> None:
    playbook = loaded.playbook
    if playbook is None:
        return
    from playcall.playbook import render_warning

    for warning in getattr(playbook, "warnings", ()):
        click.echo(render_warning(warning), err=True)


def _print_vacuity(name: str, playbook: str, vacuity: Any, *, err: bool = False) -> None:
    """The headline and core of a vacuous playbook (check, synth, explain)."""
    click.echo(f"{name} ({playbook}): VACUOUS: {vacuity.headline}", err=err)
    click.echo(
        "  every guarantee holds trivially, so a controller would prove nothing about the "
        "playbook's goals",
        err=err,
    )
    what = {
        "forced": "assumptions the vehicle can always make fail (with its own rules)",
        "no-initial-state": "parts whose initial conditions conflict",
    }.get(vacuity.kind, "conflicting assumptions")
    qualifier = "a minimal set" if vacuity.minimal else "a set (not minimized)"
    click.echo(f"  {what}, {qualifier}:", err=err)
    for element in vacuity.core:
        click.echo(f"    - {element.render()}", err=err)
    click.echo(
        "  fix: remove or weaken one of them; --allow-vacuous synthesizes anyway", err=err
    )


@main.command("check")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "--semantics",
    type=click.Choice(["slugs", "robotics"]),
    default="slugs",
    show_default=True,
    help="slugs: for every admissible initial input there is an initial output; "
    "robotics: every initial state allowed by both initial conditions must be winning.",
)
@click.option("--no-verify", is_flag=True, help="Skip the independent verification.")
@click.option(
    "--explicit",
    is_flag=True,
    help="Also enumerate the explicit machine (state and transition counts) and check it "
    "with the explicit-state verifier.",
)
@click.option(
    "--max-states",
    type=click.IntRange(min=1),
    default=200_000,
    show_default=True,
    help="With --explicit: stop when the explicit machine would have more states.",
)
@click.option(
    "--realizability-only",
    is_flag=True,
    help="Only decide realizability (no controller, no verification): the fastest answer.",
)
@click.option(
    "--allow-vacuous",
    is_flag=True,
    help="Report a playbook whose assumptions can never hold as REALIZABLE (exit 0), as "
    "before, instead of failing with exit code 1.",
)
@handle_errors
def check_command(
    playbook: str,
    semantics: str,
    no_verify: bool,
    explicit: bool,
    max_states: int,
    realizability_only: bool,
    allow_vacuous: bool,
) -> None:
    """Validate, synthesize and verify PLAYBOOK; print a one-screen summary.

    The controller is symbolic (BDDs) and is verified symbolically; its sizes are BDD
    node counts. PLAYBOOK may also be a slugs file (.structuredslugs, .slugsin). Exit code
    0 when realizable, 1 when unrealizable or vacuous (realizable only because the
    assumptions can never hold; see --allow-vacuous), 2 when the input is invalid.
    """
    t0 = time.perf_counter()
    loaded = _load(playbook)
    load_seconds = time.perf_counter() - t0
    _print_warnings(loaded)
    spec = loaded.spec
    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    if realizability_only:
        from playcall.synthesis import SolverOptions, solve

        t0 = time.perf_counter()
        with _progress("deciding realizability") as progress:
            solution = solve(
                spec,
                semantics=semantics,  # type: ignore[arg-type]
                options=SolverOptions(realizability_only=True),
                progress=progress,
            )
        seconds = time.perf_counter() - t0
        if solution.realizable and not allow_vacuous:
            from playcall.verify.vacuity import find_vacuity

            vacuity = find_vacuity(spec, semantics, solution=solution)
            if vacuity is not None:
                _print_vacuity(spec.name, playbook, vacuity)
                sys.exit(EXIT_UNREALIZABLE)
        verdict = "REALIZABLE" if solution.realizable else "UNREALIZABLE"
        click.echo(f"{spec.name} ({playbook}): {verdict}")
        click.echo(_variables_line(spec))
        click.echo(f"  time: load+compile {_ms(load_seconds)}, realizability {_ms(seconds)}")
        if not solution.realizable:
            sys.exit(EXIT_UNREALIZABLE)
        return
    from playcall.pipeline import VacuousSpecification, synthesize

    try:
        with _progress("synthesizing") as progress:
            result = synthesize(
                spec,
                semantics=semantics,
                vehicles=vehicles,
                verify=not no_verify,
                explicit=explicit,
                verify_explicit=explicit,
                max_states=max_states,
                allow_vacuous=allow_vacuous,
                progress=progress,
            )
    except VacuousSpecification as error:
        _print_vacuity(spec.name, playbook, error.vacuity)
        sys.exit(EXIT_UNREALIZABLE)
    verdict = "REALIZABLE" if result.realizable else "UNREALIZABLE"
    click.echo(f"{spec.name} ({playbook}): {verdict}")
    click.echo(_variables_line(spec))
    counts = [len(spec.part(p)) for p in ("env_init", "env_safety", "env_liveness")]
    gcounts = [len(spec.part(p)) for p in ("sys_init", "sys_safety", "sys_liveness")]
    click.echo(
        f"  formulas: assumptions {counts[0]} init, {counts[1]} safety, {counts[2]} liveness; "
        f"guarantees {gcounts[0]} init, {gcounts[1]} safety, {gcounts[2]} liveness"
    )
    phases = [("load+compile", load_seconds), *result.timings]
    click.echo("  time: " + ", ".join(f"{n} {_ms(s)}" for n, s in phases))
    if result.controller is not None:
        c = result.controller
        click.echo(
            f"  controller: symbolic, {c.node_count:,} BDD nodes (moves {c.move_nodes:,}), "
            f"{c.goal_count} goal{'s' if c.goal_count != 1 else ''}, winning region "
            f"{len(c.winning):,} BDD node{'s' if len(c.winning) != 1 else ''}"
        )
        if result.explicit is not None:
            m = result.explicit
            click.echo(f"  explicit: {len(m.states):,} states, {m.transition_count:,} transitions")
        _print_suspicious(c, loaded.playbook)
    if result.verification is not None:
        click.echo(f"  {result.verification.summary()}")
    if result.explicit_verification is not None:
        click.echo(f"  {result.explicit_verification.summary()}")
    if not result.realizable:
        from playcall.verify.explain import minimal_core

        # a core within about the time realizability took (explain finds a minimal one)
        budget = max(0.3, dict(result.timings).get("realizability", 0.0))
        core, minimal, _checks = minimal_core(spec, semantics, budget_seconds=budget)
        if core:
            label = "unrealizable core" if minimal else "unrealizable subset (not minimized)"
            click.echo(f"  {label}: " + "; ".join(e.description for e in core))
        click.echo(
            f"  semantics: {semantics}. Run `playcall explain {playbook}` for a "
            "counter-play and suggestions."
        )
        sys.exit(EXIT_UNREALIZABLE)


@main.command("synth")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False),
    required=True,
    help="The controller file to write (JSON, docs/controller-format.md).",
)
@click.option(
    "--dot",
    "dot_file",
    type=click.Path(dir_okay=False),
    help="Also write the explicit machine as Graphviz DOT (and SVG when dot is installed); "
    "implies --explicit.",
)
@click.option(
    "--semantics", type=click.Choice(["slugs", "robotics"]), default="slugs", show_default=True
)
@click.option("--no-verify", is_flag=True, help="Skip the independent verification.")
@click.option(
    "--aut",
    "aut_file",
    type=click.Path(dir_okay=False),
    help="Also write the explicit machine in LTLMoP's .aut format; implies --explicit.",
)
@click.option(
    "--explicit",
    is_flag=True,
    help="Also enumerate the explicit machine and store it in the file (for the table "
    "mode of codegen, DOT, .aut).",
)
@click.option(
    "--explicit-below",
    type=click.IntRange(min=0),
    default=2_000,
    show_default=True,
    help="Without --explicit: enumerate it anyway when it surely has at most this many "
    "states (winning states x goals); 0 never.",
)
@click.option(
    "--max-states",
    type=click.IntRange(min=1),
    default=200_000,
    show_default=True,
    help="With --explicit: stop when the explicit machine would have more states.",
)
@click.option(
    "--verify-explicit",
    is_flag=True,
    help="Also check the explicit machine with the explicit-state verifier (a cross-check: "
    "it is the verified symbolic controller's reachable part).",
)
@click.option(
    "--allow-vacuous",
    is_flag=True,
    help="Write the controller even when the playbook's assumptions can never hold (it "
    "then proves nothing), as before, instead of failing with exit code 1.",
)
@handle_errors
def synth_command(
    playbook: str,
    output: str,
    dot_file: str | None,
    semantics: str,
    no_verify: bool,
    aut_file: str | None,
    explicit: bool,
    explicit_below: int,
    max_states: int,
    verify_explicit: bool,
    allow_vacuous: bool,
) -> None:
    """Synthesize PLAYBOOK's controller and write it to a file.

    The file holds the symbolic controller (BDDs, format version 2) and, when it was
    enumerated, the explicit machine. Exit code 1 (and no file written) when the playbook
    is unrealizable, or vacuous: realizable only because its assumptions can never hold
    (see --allow-vacuous).
    """
    from playcall.controller.dot import render_dot, to_dot
    from playcall.controller.jsonio import save_controller
    from playcall.pipeline import VacuousSpecification, synthesize

    loaded = _load(playbook)
    _print_warnings(loaded)
    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    want_explicit: bool | None = True if (explicit or dot_file or aut_file) else None
    try:
        with _progress("synthesizing") as progress:
            result = synthesize(
                loaded.spec,
                semantics=semantics,
                vehicles=vehicles,
                verify=not no_verify,
                explicit=want_explicit,
                auto_explicit_states=explicit_below,
                max_states=max_states,
                verify_explicit=verify_explicit,
                allow_vacuous=allow_vacuous,
                progress=progress,
            )
    except VacuousSpecification as error:
        _print_vacuity(loaded.spec.name, playbook, error.vacuity, err=True)
        click.echo("  no controller written", err=True)
        sys.exit(EXIT_UNREALIZABLE)
    if result.controller is None:
        click.echo(
            f"{loaded.spec.name}: UNREALIZABLE, no controller written. "
            f"Run `playcall explain {playbook}` to see why.",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    controller = result.controller
    _print_suspicious(controller, loaded.playbook)
    path = save_controller(controller, output)
    size = f"symbolic, {controller.node_count:,} BDD nodes"
    if result.explicit is not None:
        size += (
            f"; explicit, {len(result.explicit.states):,} states, "
            f"{result.explicit.transition_count:,} transitions"
        )
    click.echo(f"wrote {path}: {size}")
    machine = result.explicit
    if aut_file and machine is not None:
        from playcall.export.aut import to_aut

        write_atomic(Path(aut_file), to_aut(machine))
        click.echo(f"wrote {aut_file}")
    if dot_file and machine is not None:
        dot_path = Path(dot_file)
        text = to_dot(machine)
        write_atomic(dot_path, text)
        click.echo(f"wrote {dot_path}")
        for fmt in ("svg", "png"):
            rendered = render_dot(text, dot_path, fmt)
            if rendered is not None:
                click.echo(f"wrote {rendered}")


@main.command("verify")
@click.argument("controller", type=click.Path(dir_okay=False))
@click.argument("playbook", type=click.Path(dir_okay=False), required=False)
@handle_errors
def verify_command(controller: str, playbook: str | None) -> None:
    """Independently verify a CONTROLLER file (against PLAYBOOK's spec if given, else the
    spec embedded in the file). A symbolic controller is verified symbolically, its
    explicit machine (when the file has one) also with the explicit-state checker. Exit
    code 0 when it is correct, 1 when not."""
    from dataclasses import replace

    from playcall.controller.jsonio import load_controller
    from playcall.controller.symbolic import SymbolicController
    from playcall.verify.checker import verify_controller

    loaded = load_controller(controller)
    if playbook is not None:
        spec = _load(playbook).spec
        embedded = [v.name for v in loaded.spec.variables]
        if [v.name for v in spec.variables] != embedded:
            raise InputError(
                [
                    Diagnostic(
                        SourceLocation(controller),
                        "the controller's variables differ from the playbook's",
                        "synthesize the controller from this playbook",
                        "controller-mismatch",
                    )
                ]
            )
        if isinstance(loaded, SymbolicController):
            explicit = loaded.explicit
            loaded = replace(
                loaded,
                spec=spec,
                explicit=replace(explicit, spec=spec) if explicit is not None else None,
            )
        else:
            loaded = replace(loaded, spec=spec)
    results: list[Any] = []
    if isinstance(loaded, SymbolicController):
        from playcall.verify.symbolic import verify_symbolic

        results.append(verify_symbolic(loaded))
        if loaded.explicit is not None:
            results.append(verify_controller(loaded.explicit))
    else:
        results.append(verify_controller(loaded))
    failed = False
    for result in results:
        click.echo(result.summary())
        for warning in getattr(result, "warnings", ())[:5]:
            click.echo(f"  warning: {warning}")
        if not result.ok:
            _print_violations(result)
            failed = True
    if failed:
        sys.exit(EXIT_UNREALIZABLE)


def _print_suspicious(controller: Any, playbook: Any) -> None:
    from playcall.playbook import render_warning
    from playcall.verify.warnings import warnings_for

    for warning in warnings_for(controller, playbook):
        click.echo(render_warning(warning), err=True)


def _view_line(view: Any) -> str:
    on = [s for s, v in view.sensors if v]
    return (
        f"play={view.play or '-'}  sensors={','.join(on) or '-'}  region={view.region}  "
        f"behaviors={','.join(view.behaviors) or '-'}"
    )


def _print_violations(result: Any) -> None:
    for violation in result.violations[:10]:
        click.echo(f"  {violation.kind}: {violation.message}", err=True)
        for formula in violation.formulas:
            click.echo(f"      broken: {formula}", err=True)
        witness = getattr(violation, "witness", None)
        if witness is not None:
            if witness.view is not None:
                goal = f" (goal {witness.goal})" if witness.goal is not None else ""
                click.echo(f"      state{goal}: {_view_line(witness.view)}", err=True)
            if witness.next_view is not None:
                click.echo(f"      next:  {_view_line(witness.next_view)}", err=True)
            elif witness.inputs:
                inputs = ", ".join(f"{k}={v}" for k, v in witness.inputs)
                click.echo(f"      next inputs: {inputs}", err=True)
        ce = getattr(violation, "counterexample", None)
        if ce is not None and ce.views:
            click.echo("      counterexample:", err=True)
            n = len(ce.prefix)
            for index, view in enumerate(ce.views):
                mark = "loop " if index >= n else "     "
                click.echo(f"      {mark}{index:>3}  {_view_line(view)}", err=True)


@main.command("simulate")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.argument("scenario", type=click.Path(dir_okay=False))
@click.option(
    "--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True
)
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False),
    help="Directory for the timeline and map pictures (PNG and SVG).",
)
@handle_errors
def simulate_command(playbook: str, scenario: str, fmt: str, output: str | None) -> None:
    """Run PLAYBOOK's controller through SCENARIO and print the trace.

    PLAYBOOK may also be a controller file (.json) written by `playcall synth`.
    """
    from playcall.sim.discrete import simulate
    from playcall.sim.scenario import load_scenario

    controller, book = _controller_for(playbook)
    commands = tuple(v.name for v in controller.spec.variables if v.role == "command")
    sensors = tuple(v.name for v in controller.spec.variables if v.role in ("mission", "health"))
    scen = load_scenario(scenario, commands=commands, sensors=sensors)
    trace, initial = simulate(controller, scen)
    if fmt == "json":
        click.echo(json.dumps(trace.to_json(), indent=1))
    else:
        click.echo(f"{trace.title}")
        click.echo(
            f"initial: region {initial.region}, no play, "
            f"behaviors {', '.join(initial.behaviors) or '-'}"
        )
        click.echo(f"{'step':>4}  {'play':<24} {'sensors on':<22} {'region':<8} behaviors")
        for step in trace.steps:
            on = ",".join(n for n, v in step.sensors if v) or "-"
            events = f"  [{', '.join(step.events)}]" if step.events else ""
            click.echo(
                f"{step.step:>4}  {step.play or '-':<24} {on:<22} {step.region:<8} "
                f"{', '.join(step.behaviors) or '-'}{events}"
            )
            for event in step.details:
                for line in event.lines():
                    click.echo(f"{'':>6}{line}")
    if output:
        from playcall.sim.plots import plot_map, plot_timeline

        out = Path(output)
        name = Path(scenario).stem
        written = list(plot_timeline(trace, out / f"{name}-timeline"))
        if book is not None:
            written.extend(plot_map(book, trace, out / f"{name}-map"))
        for path in written:
            click.echo(f"wrote {path}", err=True)


def _controller_for(path: str) -> tuple[Any, Any]:
    """A controller from a controller file, or from a playbook (the controller cache, or
    synthesized)."""
    if path.endswith(".json"):
        from playcall.controller.jsonio import load_controller

        return load_controller(path), None
    from playcall.errors import UnrealizableError
    from playcall.pipeline import synthesized_controller

    loaded = _load(path)
    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    try:
        with _progress("synthesizing") as progress:
            controller = synthesized_controller(
                loaded.spec, vehicles=vehicles, progress=progress
            )
    except UnrealizableError:
        click.echo(
            f"{loaded.spec.name}: UNREALIZABLE; nothing to simulate. "
            f"Run `playcall explain {path}` to see why.",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    return controller, loaded.playbook


@main.command("explain")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True
)
@click.option(
    "--semantics", type=click.Choice(["slugs", "robotics"]), default="slugs", show_default=True
)
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False),
    help="Directory for the counter-play's timeline picture.",
)
@handle_errors
def explain_command(playbook: str, fmt: str, semantics: str, output: str | None) -> None:
    """Explain why PLAYBOOK is unrealizable, in its own terms.

    Prints a minimal unrealizable core (removing any of its elements makes the playbook
    realizable), a counter-play (how the environment defeats the vehicle, step by step)
    and suggestions. For a playbook realizable only because its assumptions can never
    hold (vacuous), why, and a minimal set of the conflicting assumptions. Exit code 0
    when realizable, 1 when unrealizable or vacuous.
    """
    from playcall.verify.explain import explain

    loaded = _load(playbook)
    _print_warnings(loaded)
    with _progress("explaining"):
        result = explain(loaded.spec, loaded.playbook, semantics=semantics)
    if fmt == "json":
        click.echo(json.dumps(result.to_json(), indent=1))
    elif result.vacuity is not None:
        _print_vacuity(result.spec.name, playbook, result.vacuity)
    else:
        _print_explanation(result, playbook)
    if output and result.counterplay is not None:
        from playcall.sim.plots import plot_timeline
        from playcall.sim.trace import Trace, TraceStep

        spec = result.spec
        lanes = _lanes(spec)
        steps = tuple(
            TraceStep(s.step, s.view.play, s.view.sensors, s.view.region or "", s.view.behaviors)
            for s in result.counterplay.steps
        )
        trace = Trace(f"counter-play: {result.counterplay.summary}", lanes, steps)
        for path in plot_timeline(trace, Path(output) / "counterplay-timeline"):
            click.echo(f"wrote {path}", err=True)
    if not result.realizable or result.vacuity is not None:
        sys.exit(EXIT_UNREALIZABLE)


def _lanes(spec: Any) -> Any:
    from playcall.sim.trace import Lanes

    behaviors: list[str] = []
    regions: tuple[str, ...] = ()
    for var in spec.variables:
        if var.role == "behavior":
            behaviors.extend(var.values[1:] if var.kind == "enum" else (var.name,))
        elif var.role == "region" and var.kind == "enum":
            regions = var.values
    return Lanes(
        tuple(v.name for v in spec.variables if v.role == "command"),
        tuple(v.name for v in spec.variables if v.role == "mission"),
        tuple(v.name for v in spec.variables if v.role == "health"),
        tuple(behaviors),
        regions,
    )


def _sensor_text(sensors: Any, health: set[str]) -> str:
    """True mission sensors, and failed health sensors as !Name."""
    shown = [n for n, v in sensors if v and n not in health]
    shown += [f"!{n}" for n, v in sensors if not v and n in health]
    return ",".join(shown) or "-"


def _print_explanation(result: Any, playbook: str) -> None:
    if result.realizable:
        click.echo(f"{result.spec.name} ({playbook}): REALIZABLE, nothing to explain")
        return
    click.echo(f"{result.spec.name} ({playbook}): UNREALIZABLE")
    click.echo("")
    qualifier = "minimal " if result.minimal else ""
    click.echo(
        f"A {qualifier}unrealizable core ({len(result.core)} of {len(result.elements)} "
        f"parts; removing any one of them makes the playbook realizable):"
    )
    for element in result.core:
        click.echo(f"  - {element.render()}")
    cp = result.counterplay
    if cp is not None:
        click.echo("")
        click.echo(f"Counter-play: {cp.summary}")
        if cp.steps:
            click.echo(
                "  (every move keeps the map and all formulas; [core]: the core's parts in the "
                "vehicle's way)"
            )
        if cp.initial_core:
            click.echo(
                "  [core] no initial state: " + "; ".join(e.description for e in cp.initial_core)
            )
        health = {v.name for v in result.spec.variables if v.role == "health"}
        for step in cp.steps:
            on = _sensor_text(step.view.sensors, health)
            note = f"   <- {step.note}" if step.note else ""
            click.echo(
                f"  {step.step:>3}  play={step.view.play or '-':<22} sensors={on:<20} "
                f"region={step.view.region or '-':<6} "
                f"behaviors={','.join(step.view.behaviors) or '-'}{note}"
            )
            if step.core:
                last = step.step == len(cp.steps) - 1 and cp.reason == "deadlock"
                what = "no move at all" if last else "no move to the goal"
                click.echo(
                    f"         [core] {what}: " + "; ".join(e.description for e in step.core)
                )
        if cp.reason == "liveness" and cp.loop_start is not None:
            click.echo(f"  ... steps {cp.loop_start}-{len(cp.steps) - 1} repeat forever")
    if result.suggestions:
        click.echo("")
        click.echo("Suggestions:")
        for suggestion in result.suggestions:
            where = f"{suggestion.location}: " if suggestion.location else ""
            click.echo(f"  - {where}{suggestion.message}")
            click.echo(f"    fix: {suggestion.fix}")


@main.command("codegen")
@click.argument("controller", type=click.Path(dir_okay=False))
@click.option("--lang", type=click.Choice(["c", "python"]), required=True)
@click.option("-o", "--output", "outdir", required=True, type=click.Path(file_okay=False))
@click.option(
    "--mode",
    type=click.Choice(["table", "bdd"]),
    default="table",
    show_default=True,
    help="table: the explicit machine as const tables; bdd: the transition function as a "
    "decision diagram walked by a bounded loop, built from the symbolic controller's BDDs "
    "(needs no explicit machine; for large controllers).",
)
@click.option(
    "--prefix",
    default="playcall",
    show_default=True,
    help="Prefix of every generated C identifier.",
)
@handle_errors
def codegen_command(controller: str, lang: str, outdir: str, mode: str, prefix: str) -> None:
    """Generate C99 (header + source, no heap) or dependency-free Python from a
    CONTROLLER file (docs/codegen.md)."""
    from playcall.codegen import generate
    from playcall.controller.jsonio import load_controller
    from playcall.controller.symbolic import SymbolicController

    loaded = load_controller(controller)
    if mode == "table" and isinstance(loaded, SymbolicController) and loaded.explicit is None:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(controller),
                    "this controller file holds only the symbolic controller; the table "
                    "mode needs its explicit machine",
                    "synthesize it with `playcall synth --explicit`, or use `--mode bdd`",
                    "no-explicit-machine",
                )
            ]
        )
    with _progress("generating code") as note:
        paths = generate(loaded, lang, outdir, mode=mode, prefix=prefix, progress=note)  # type: ignore[arg-type]
    for path in paths:
        click.echo(f"wrote {path}")


@main.command("demo")
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False),
    default="demo-out",
    show_default=True,
    help="Directory for every file the demo writes.",
)
@click.option(
    "--playbook",
    type=click.Path(dir_okay=False),
    help="Another playbook with a scenarios/ directory beside it.",
)
@handle_errors
def demo_command(output: str, playbook: str | None) -> None:
    """The paper's demonstration (section V), end to end.

    Compiles examples/isr/playbook.yaml, synthesizes and verifies the controller, runs
    the scenarios of Figures 2-5 (examples/isr/scenarios/), and writes the spec (text,
    LaTeX, JSON), the controller (JSON, DOT), the pictures and report.md.
    """
    from playcall.demo import run_demo

    with _progress("running the demonstration"):
        result = run_demo(Path(output), Path(playbook) if playbook else None)
    synthesis = result.synthesis
    controller = synthesis.controller
    machine = synthesis.explicit
    assert controller is not None and machine is not None
    click.echo(f"playcall demo: {result.playbook}")
    click.echo(f"  spec: {_variables_line(synthesis.spec).strip()}")
    click.echo(
        f"  realizable: yes; controller symbolic, {controller.node_count:,} BDD nodes; "
        f"explicit {len(machine.states)} states, {machine.transition_count} transitions"
    )
    if synthesis.verification is not None:
        click.echo(f"  {synthesis.verification.summary()}")
    if result.verification is not None:
        click.echo(f"  {result.verification.summary()}")
    for run in result.scenarios:
        click.echo(f"  {run.name}: {' -> '.join(run.trace.regions_visited)}")
    click.echo(
        "  time: "
        + ", ".join(f"{n} {_ms(s)}" for n, s in result.timings)
        + f"; total {_ms(result.seconds)}"
    )
    click.echo(f"  {len(result.files)} files in {result.output}/ (open {result.output}/report.md)")
    if result.verification is not None and not result.verification.ok:
        _print_violations(result.verification)
        sys.exit(EXIT_INTERNAL)


def _variables_line(spec: Any) -> str:
    import math

    def bits(v: Any) -> int:
        return max(1, math.ceil(math.log2(v.domain_size))) if v.domain_size > 1 else 1

    ins = [v for v in spec.variables if v.owner == "env"]
    outs = [v for v in spec.variables if v.owner == "sys"]
    return (
        f"  variables: {len(ins)} inputs ({sum(bits(v) for v in ins)} bits), "
        f"{len(outs)} outputs ({sum(bits(v) for v in outs)} bits)"
    )


def _ms(seconds: float) -> str:
    return f"{seconds * 1000:.0f} ms" if seconds < 10 else f"{seconds:.1f} s"


class _progress:
    """Progress on stderr for phases longer than a second, when stderr is a terminal.

    Used as ``with _progress("synthesizing") as note: library_call(progress=note)``: the
    library reports what it is doing (fixpoint passes, goals, states) through ``note``;
    after a second a ticker thread shows the latest report on one line, refreshed every
    half second, and clears it at the end. When stderr is not a terminal ``note`` is
    ``None`` and nothing is shown."""

    def __init__(self, label: str) -> None:
        self.label = label
        try:  # after how many seconds to show it (PLAYCALL_PROGRESS_AFTER, default 1)
            self._after = float(os.environ.get("PLAYCALL_PROGRESS_AFTER", "1"))
        except ValueError:
            self._after = 1.0
        self._latest = ""
        self._stop: Any = None
        self._thread: Any = None
        self._shown = False
        self._started = 0.0

    def _note(self, text: str) -> None:
        self._latest = text

    def _run(self) -> None:
        width = 0
        while not self._stop.wait(min(0.5, max(self._after, 0.05))):
            if time.perf_counter() - self._started < self._after:
                continue
            elapsed = time.perf_counter() - self._started
            line = f"{self.label}: {self._latest or '...'} ({elapsed:.0f} s)"
            width = max(width, len(line))
            sys.stderr.write("\r" + line.ljust(width))
            sys.stderr.flush()
            self._shown = True
        if self._shown:
            sys.stderr.write("\r" + " " * width + "\r")
            sys.stderr.flush()

    def __enter__(self) -> Callable[[str], None] | None:
        import threading

        if not sys.stderr.isatty():
            return None
        self._started = time.perf_counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self._note

    def __exit__(self, *exc: object) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()


def _register_fleet_commands() -> None:
    from playcall.fleet.commands import FLEET_COMMANDS

    for command in FLEET_COMMANDS:  # vehicle, call, status, fleet, replay
        main.add_command(command)
    from playcall.console.commands import console_command

    main.add_command(console_command)


_register_fleet_commands()

if __name__ == "__main__":  # pragma: no cover
    main()
