"""``playcall check`` and ``playcall synth``: realizability, the symbolic controller
and its verification; the controller file."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from playcall.cli._common import (
    EXIT_UNREALIZABLE,
    SEMANTICS_OPTION,
    check_output,
    guarded,
    load_input,
    ms,
    print_suspicious,
    print_vacuity,
    print_warnings,
    progress_reporter,
    synthesize_or_exit,
    variables_line,
    write_atomic,
)
from playcall.errors import (
    Diagnostic,
    InputError,
    SourceLocation,
    plural,
)

MAX_STATES_OPTION = click.option(
    "--max-states",
    type=click.IntRange(min=1),
    default=200_000,
    show_default=True,
    help="With --explicit: stop when the explicit machine would have more states.",
)


@click.command("check")
@click.argument("playbook", type=click.Path(dir_okay=False))
@SEMANTICS_OPTION
@click.option("--no-verify", is_flag=True, help="Skip the independent verification.")
@click.option(
    "--explicit",
    is_flag=True,
    help="Also enumerate the explicit machine (state and transition counts) and check it "
    "with the explicit-state verifier.",
)
@MAX_STATES_OPTION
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
@click.option(
    "--watch",
    is_flag=True,
    help="Check again every time PLAYBOOK is saved (Ctrl-C stops); each check prints its "
    "summary and diagnostics.",
)
def check_command(
    playbook: str,
    semantics: str,
    no_verify: bool,
    explicit: bool,
    max_states: int,
    realizability_only: bool,
    allow_vacuous: bool,
    watch: bool,
) -> None:
    """Validate, synthesize and verify PLAYBOOK; print a one-screen summary.

    The controller is symbolic (BDDs) and is verified symbolically; its sizes are BDD
    node counts. PLAYBOOK may also be a slugs file (.structuredslugs, .slugsin). Exit code
    0 when realizable, 1 when unrealizable or vacuous (realizable only because the
    assumptions can never hold; see --allow-vacuous), 2 when the input is invalid. With
    --watch, it checks again on every save of PLAYBOOK until Ctrl-C (then exit code 0).
    """
    options = (semantics, no_verify, explicit, max_states, realizability_only, allow_vacuous)
    if watch:
        _watch(playbook, lambda: _check(playbook, *options))
        return
    _check(playbook, *options)


def _watch(path: str, run: Callable[[], None]) -> None:
    """Run ``run`` (a check that prints and may exit), then again whenever the file at
    ``path`` changes (editors that save by replacing the file included), until Ctrl-C.
    Errors are shown as the plain command shows them; the loop goes on."""
    import datetime

    import watchfiles

    target = Path(path).resolve()
    if not target.is_file():
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(path),
                    "no such file to watch",
                    "give the path of an existing playbook",
                    "file-not-found",
                )
            ]
        )
    count = 0

    def once() -> None:
        nonlocal count
        count += 1
        if sys.stdout.isatty():
            click.clear()
        stamp = datetime.datetime.now().strftime("%H:%M:%S")
        click.echo(f"-- check {count} of {path} at {stamp} (watching; Ctrl-C stops) --")
        t0 = time.perf_counter()
        code: Any = 0
        try:
            guarded(run)
        except SystemExit as stop:
            if stop.code == 130:  # Ctrl-C during the check: stop watching
                raise KeyboardInterrupt from None
            code = stop.code
        click.echo(f"-- exit code {code}, {ms(time.perf_counter() - t0)} --")
        sys.stdout.flush()
        sys.stderr.flush()

    def same_file(_change: Any, changed: str) -> bool:
        return Path(changed).resolve() == target

    try:
        once()
        for _changes in watchfiles.watch(
            target.parent, watch_filter=same_file, debounce=100, step=20, raise_interrupt=True
        ):
            if target.is_file():  # mid-save, an editor may have removed it for a moment
                once()
    except KeyboardInterrupt:
        click.echo("stopped watching")


def _check(
    playbook: str,
    semantics: str,
    no_verify: bool,
    explicit: bool,
    max_states: int,
    realizability_only: bool,
    allow_vacuous: bool,
) -> None:
    """One check: what ``playcall check`` prints, exiting 1 when unrealizable."""
    t0 = time.perf_counter()
    loaded = load_input(playbook)
    load_seconds = time.perf_counter() - t0
    print_warnings(loaded)
    spec = loaded.spec
    if realizability_only:
        from playcall.synthesis import SolverOptions, solve

        t0 = time.perf_counter()
        with progress_reporter("deciding realizability") as progress:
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
                print_vacuity(spec.name, playbook, vacuity)
                sys.exit(EXIT_UNREALIZABLE)
        verdict = "REALIZABLE" if solution.realizable else "UNREALIZABLE"
        click.echo(f"{spec.name} ({playbook}): {verdict}")
        click.echo(variables_line(spec))
        click.echo(f"  time: load+compile {ms(load_seconds)}, realizability {ms(seconds)}")
        if not solution.realizable:
            sys.exit(EXIT_UNREALIZABLE)
        return
    result = synthesize_or_exit(
        loaded,
        playbook,
        semantics=semantics,
        verify=not no_verify,
        explicit=explicit,
        verify_explicit=explicit,
        max_states=max_states,
        allow_vacuous=allow_vacuous,
    )
    verdict = "REALIZABLE" if result.realizable else "UNREALIZABLE"
    click.echo(f"{spec.name} ({playbook}): {verdict}")
    click.echo(variables_line(spec))
    counts = [len(spec.part(p)) for p in ("env_init", "env_safety", "env_liveness")]
    gcounts = [len(spec.part(p)) for p in ("sys_init", "sys_safety", "sys_liveness")]
    click.echo(
        f"  formulas: assumptions {counts[0]} init, {counts[1]} safety, {counts[2]} liveness; "
        f"guarantees {gcounts[0]} init, {gcounts[1]} safety, {gcounts[2]} liveness"
    )
    phases = [("load+compile", load_seconds), *result.timings]
    click.echo("  time: " + ", ".join(f"{n} {ms(s)}" for n, s in phases))
    if result.controller is not None:
        c = result.controller
        click.echo(
            f"  controller: symbolic, {c.node_count:,} BDD nodes (moves {c.move_nodes:,}), "
            f"{c.goal_count} goal{'s' if c.goal_count != 1 else ''}, winning region "
            f"{len(c.winning):,} BDD node{'s' if len(c.winning) != 1 else ''}"
        )
        if result.explicit is not None:
            m = result.explicit
            click.echo(
                f"  explicit: {plural(len(m.states), 'state', grouped=True)}, "
                f"{plural(m.transition_count, 'transition', grouped=True)}"
            )
        print_suspicious(c, loaded.playbook)
    if result.verification is not None:
        click.echo(f"  {result.verification.summary()}")
    if result.explicit_verification is not None:
        click.echo(f"  {result.explicit_verification.summary()}")
    if not result.realizable:
        from playcall.verify.explain import minimal_core

        # a core within about the time realizability took, and at least 2 s, so that small
        # playbooks always get their minimal core (explain minimizes any playbook fully)
        budget = max(2.0, dict(result.timings).get("realizability", 0.0))
        core, minimal, _checks = minimal_core(spec, semantics, budget_seconds=budget)
        if core:
            label = "unrealizable core" if minimal else "unrealizable subset (not minimized)"
            click.echo(f"  {label}: " + "; ".join(e.description for e in core))
        click.echo(
            f"  semantics: {semantics}. Run `playcall explain {playbook}` for a "
            "counter-play and suggestions."
        )
        sys.exit(EXIT_UNREALIZABLE)


@click.command("synth")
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
@SEMANTICS_OPTION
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
@MAX_STATES_OPTION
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

    for path in (output, dot_file, aut_file):
        check_output(path)  # before the synthesis, not after it
    loaded = load_input(playbook)
    print_warnings(loaded)
    want_explicit: bool | None = True if (explicit or dot_file or aut_file) else None
    result = synthesize_or_exit(
        loaded,
        playbook,
        err=True,
        note="  no controller written",
        semantics=semantics,
        verify=not no_verify,
        explicit=want_explicit,
        auto_explicit_states=explicit_below,
        max_states=max_states,
        verify_explicit=verify_explicit,
        allow_vacuous=allow_vacuous,
    )
    if result.controller is None:
        click.echo(
            f"{loaded.spec.name}: UNREALIZABLE, no controller written. "
            f"Run `playcall explain {playbook}` to see why.",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    controller = result.controller
    print_suspicious(controller, loaded.playbook)
    written = save_controller(controller, output)
    size = f"symbolic, {controller.node_count:,} BDD nodes"
    if result.explicit is not None:
        size += (
            f"; explicit, {plural(len(result.explicit.states), 'state', grouped=True)}, "
            f"{plural(result.explicit.transition_count, 'transition', grouped=True)}"
        )
    click.echo(f"wrote {written}: {size}")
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
