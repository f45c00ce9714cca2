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
from collections.abc import Callable, Sequence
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
    plural,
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
        except BrokenPipeError:  # the reader went away (`playcall ... | head`): stop quietly
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            sys.exit(141)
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
    """Write a file so that readers never see half of it: a temporary file beside it,
    renamed over it. On failure the temporary file is removed and the error is an
    InputError naming the path (exit code 2)."""
    from playcall.files import write_atomic as write_file

    try:
        write_file(path, text)
    except OSError as error:
        raise _output_error(str(path), f"cannot write {path}: {error.strerror or error}") from None


def _output_error(path: str, message: str) -> InputError:
    return InputError(
        [
            Diagnostic(
                SourceLocation(path),
                message,
                "choose another output path (its folder must be writable; missing folders "
                "are created)",
                "bad-output",
            )
        ]
    )


def check_output(path: str | None, *, directory: bool = False) -> None:
    """Refuse, before any work is done, an output path that cannot be written: a folder
    where a file should go or the reverse, a device or FIFO (which an atomic write would
    replace), or a place where a missing folder cannot be created (under a file, or in a
    folder without write permission). ``directory``: the path is a folder to write
    into. Raises InputError (exit code 2); ``None`` (no output) is fine."""
    if path is None:
        return
    target = Path(path)
    if target.exists():
        if directory and not target.is_dir():
            raise _output_error(path, f"the output folder {path} exists and is not a folder")
        if not directory and target.is_dir():
            raise _output_error(path, f"the output file {path} is a folder")
        if not directory and not target.is_file():
            raise _output_error(
                path, f"the output file {path} is not a regular file (a device or a FIFO?)"
            )
    folder = target if directory else target.parent
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise _output_error(path, f"cannot create the folder {folder}: {existing} is a file")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise _output_error(path, f"cannot write into the folder {existing}: permission denied")


def _emit(text: str, output: str | None) -> None:
    if output:
        write_atomic(Path(output), text)
    else:
        click.echo(text, nl=False)


# The top-level command list, in the order a play designer and an operator meet them, with
# one-line summaries that fit an 80-column terminal (click would cut the docstrings short).
COMMAND_SECTIONS: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (
    (
        "Design a playbook",
        (
            ("check", "Validate, synthesize and verify a playbook (the summary)"),
            ("explain", "Why a playbook is unrealizable or vacuous, in its own terms"),
            ("spec", "Print the GR(1) specification: text, LaTeX, JSON, slugs, Spectra"),
            ("simulate", "Run a controller through a scenario; check its expectations"),
            ("test", "Run every scenario beside the playbooks; pass/fail summary"),
            ("step", "Step the controller by hand; ask why, see the options"),
            ("derive", "Derive fuel thresholds by region from the vehicle model"),
            ("evaluate", "Simulated missions with erring sensors; the effect of confirm"),
            ("schema", "Print the playbook JSON Schema (for editors)"),
        ),
    ),
    (
        "Build a controller",
        (
            ("synth", "Synthesize the controller and write it to a file"),
            ("verify", "Independently verify a controller file"),
            ("codegen", "Generate C99 or Python from a controller"),
        ),
    ),
    (
        "Run a fleet",
        (
            ("fleet", "Run the whole fleet of a fleet file on this machine"),
            ("team", "Team constraints: joint synthesis, explain, simulate"),
            ("vehicle", "Run one vehicle's agent on the fleet's bus"),
            ("console", "Serve the web operator console"),
            ("call", "Call a play on a vehicle or a team"),
            ("status", "Show every vehicle's link, play, region and sensors"),
            ("replay", "Re-run logged missions and compare them"),
        ),
    ),
    ("Learn", (("demo", "The paper's demonstration, end to end"),)),
)


# Commands that live beside their packages, imported only when they run (or when --help
# or completion asks for their options): a command that needs none of them, which is every
# command of a play designer's loop, starts that much sooner.
LAZY_COMMANDS: dict[str, str] = {
    "vehicle": "playcall.fleet.commands:vehicle_command",
    "call": "playcall.fleet.commands:call_command",
    "status": "playcall.fleet.commands:status_command",
    "fleet": "playcall.fleet.commands:fleet_command",
    "replay": "playcall.fleet.commands:replay_command",
    "console": "playcall.console.commands:console_command",
    "team": "playcall.team.commands:team_command",
    "derive": "playcall.derive.commands:derive_command",
    "evaluate": "playcall.evaluate.commands:evaluate_command",
}


class WorkflowGroup(click.Group):
    """A command group that lists its commands in workflow sections (COMMAND_SECTIONS);
    commands not named there are listed last, with their own short help. The commands of
    LAZY_COMMANDS are imported on first use (click's lazy-group pattern); the command
    list itself needs only COMMAND_SECTIONS."""

    def _names(self) -> set[str]:
        return set(self.commands) | set(LAZY_COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        command = super().get_command(ctx, cmd_name)
        if command is None and cmd_name in LAZY_COMMANDS:
            import importlib

            module, _, attribute = LAZY_COMMANDS[cmd_name].partition(":")
            command = getattr(importlib.import_module(module), attribute)
            assert isinstance(command, click.Command) and command.name == cmd_name
            self.add_command(command)
        return command

    def list_commands(self, ctx: click.Context) -> list[str]:
        names = self._names()
        ordered = [name for _, rows in COMMAND_SECTIONS for name, _ in rows]
        known = [name for name in ordered if name in names]
        return known + sorted(name for name in names if name not in ordered)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        listed: set[str] = set()
        names = self._names()
        width = max((len(name) for name in names), default=0)
        for title, rows in COMMAND_SECTIONS:
            present = [(name.ljust(width), text) for name, text in rows if name in names]
            if present:
                with formatter.section(title):
                    formatter.write_dl(present)
                listed.update(name.strip() for name, _ in present)
        others = []
        for name in self.list_commands(ctx):
            if name in listed:
                continue
            command = self.get_command(ctx, name)
            if command is None or command.hidden:
                continue
            others.append((name.ljust(width), command.get_short_help_str(limit=60)))
        if others:
            with formatter.section("Other commands"):
                formatter.write_dl(others)


@click.group(cls=WorkflowGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="playcall")
def main() -> None:
    """playcall: from Playbooks to correct-by-construction vehicle controllers.

    A Playbook (YAML) is validated, translated into a GR(1) specification with the
    templates of Apker, Johnson and Humphrey, synthesized into a finite-state controller,
    verified, and run. Exit codes: 0 ok/realizable, 1 unrealizable, 2 invalid input,
    3 internal error. `playcall COMMAND --help` for a command's options; shell
    completion: see docs/cli.md.
    """


SEMANTICS_HELP = (
    "slugs: for every admissible initial input there is an initial output; robotics: "
    "every initial state allowed by both initial conditions must be winning "
    "(docs/semantics.md)."
)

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

    check_output(output)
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

    check_output(output)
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
    help=SEMANTICS_HELP,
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
@click.option(
    "--watch",
    is_flag=True,
    help="Check again every time PLAYBOOK is saved (Ctrl-C stops); each check prints its "
    "summary and diagnostics.",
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
    guarded = handle_errors(run)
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
            guarded()
        except SystemExit as stop:
            if stop.code == 130:  # Ctrl-C during the check: stop watching
                raise KeyboardInterrupt from None
            code = stop.code
        click.echo(f"-- exit code {code}, {_ms(time.perf_counter() - t0)} --")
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
            click.echo(
                f"  explicit: {plural(len(m.states), 'state', grouped=True)}, "
                f"{plural(m.transition_count, 'transition', grouped=True)}"
            )
        _print_suspicious(c, loaded.playbook)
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
    "--semantics",
    type=click.Choice(["slugs", "robotics"]),
    default="slugs",
    show_default=True,
    help=SEMANTICS_HELP,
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

    for path in (output, dot_file, aut_file):
        check_output(path)  # before the synthesis, not after it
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
@click.argument("files", metavar="[PLAYBOOK] SCENARIO", nargs=-1, type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "json"]),
    default="table",
    show_default=True,
    help="table: one line per step; json: every step's inputs, outputs and events.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False),
    help="Directory for the timeline and map pictures (PNG and SVG).",
)
@handle_errors
def simulate_command(files: tuple[str, ...], fmt: str, output: str | None) -> None:
    """Run PLAYBOOK's controller through SCENARIO, print the trace and check the
    scenario's expectations (exit code 1 when one fails; docs/testing.md).

    With one file it is the SCENARIO, run against the playbook its `playbook:` key names
    (relative to the scenario file). PLAYBOOK may also be a controller file (.json)
    written by `playcall synth`; given, it is used even when the scenario names another
    playbook (a note on stderr says so).
    """
    from playcall.sim.discrete import simulate
    from playcall.sim.expect import Vocabulary, check_expectations, first_failure
    from playcall.sim.scenario import load_scenario

    if not 1 <= len(files) <= 2:
        raise click.UsageError(
            "give the SCENARIO file (its `playbook:` key names the playbook), or PLAYBOOK "
            f"SCENARIO; got {plural(len(files), 'file')}"
        )
    playbook, scenario = _simulate_files(files[0], files[1] if len(files) == 2 else None)
    check_output(output, directory=True)
    controller, book = _controller_for(playbook)
    scen = load_scenario(scenario, vocabulary=Vocabulary.of(controller.spec))
    _print_scenario_notes(scen, playbook)
    trace, initial = simulate(controller, scen)
    outcomes = check_expectations(trace, scen.expect, controller.spec)
    if fmt == "json":
        document = {
            "title": trace.title,
            "scenario": scenario,
            "playbook": playbook,
            "steps": trace.to_json(),
            "expectations": [o.to_json() for o in outcomes],
            "passed": all(o.passed for o in outcomes),
        }
        click.echo(json.dumps(document, indent=1))
    else:
        click.echo(f"{trace.title}")
        click.echo(
            f"initial: region {initial.region}, no play, "
            f"behaviors {', '.join(initial.behaviors) or '-'}"
        )
        health = {v.name for v in controller.spec.variables if v.role == "health"}
        rows = [
            (
                str(step.step),
                step.play or "-",
                _sensor_text(step.sensors, health),
                step.region,
                (", ".join(step.behaviors) or "-")
                + (f"  [{', '.join(step.events)}]" if step.events else ""),
            )
            for step in trace.steps
        ]
        header = ("step", "play", "sensors", "region", "behaviors")
        lines = _table(header, rows, right=(0,))
        click.echo(lines[0])
        for step, line in zip(trace.steps, lines[1:], strict=True):
            click.echo(line)
            for event in step.details:
                for detail in event.lines():
                    click.echo(f"{'':>6}{detail}")
        _print_outcomes(outcomes)
    if output:
        from playcall.sim.plots import plot_map, plot_timeline

        out = Path(output)
        name = Path(scenario).stem
        written = list(plot_timeline(trace, out / f"{name}-timeline"))
        if book is not None:
            written.extend(plot_map(book, trace, out / f"{name}-map"))
        for path in written:
            click.echo(f"wrote {path}", err=True)
    failed = first_failure(outcomes)
    if failed is not None:
        click.echo(f"FAIL {failed.headline()}", err=True)
        sys.exit(EXIT_TEST_FAILED)


EXIT_TEST_FAILED = 1  # simulate and test: an expectation failed (docs/testing.md)


def _simulate_files(first: str, second: str | None) -> tuple[str, str]:
    """(playbook, scenario) of `simulate PLAYBOOK SCENARIO` or `simulate SCENARIO` (then the
    playbook is the scenario's `playbook:` key, or the playbook.yaml beside scenarios/)."""
    if second is not None:
        return first, second
    from playcall.sim.scenario import load_scenario, scenario_playbook

    return str(scenario_playbook(load_scenario(first))), first


def _print_scenario_notes(scenario: Any, playbook: str) -> None:
    """The scenario's warnings, and a note when the command line overrides its playbook."""
    from playcall.playbook import render_warning

    for warning in scenario.warnings:
        click.echo(render_warning(warning), err=True)
    named = scenario.playbook
    if named is not None and Path(named).resolve() != Path(playbook).resolve():
        where = scenario.playbook_location or scenario.source
        missing = "" if Path(named).is_file() else " (no such file)"
        click.echo(
            f"note: {where}: the scenario names playbook {scenario.playbook_ref}{missing}; "
            f"running {playbook}, given on the command line, instead",
            err=True,
        )


def _print_outcomes(outcomes: Any) -> None:
    if not outcomes:
        return
    from playcall.sim.suite import describe_outcomes

    passed = sum(1 for o in outcomes if o.passed)
    click.echo(f"expectations: {passed} of {len(outcomes)} passed")
    for line in describe_outcomes(outcomes):
        click.echo(f"  {line}")


@main.command("test")
@click.argument("folder", metavar="[DIR]", default=".", type=click.Path())
@click.option(
    "--junit-xml",
    "junit",
    type=click.Path(dir_okay=False),
    help="Also write the results as JUnit XML to this file (for CI systems).",
)
@handle_errors
def test_command(folder: str, junit: str | None) -> None:
    """Run every scenario file beside a playbook under DIR (default: .) and check its
    expectations: a line per scenario, the failures, then a summary (docs/testing.md).

    Scenario files are the *.yaml in folders named scenarios/; each runs against its
    `playbook:` key, else the playbook.yaml beside scenarios/. DIR may also be one
    scenario file. Exit code 0 when all pass, 1 when any fails, 2 for invalid input.
    """
    from playcall.sim.suite import discover, failure_lines, junit_xml, run_suite, summary_line

    paths = discover(folder)
    if not paths:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(folder),
                    f"no scenario files under {folder}",
                    "put scenario files (*.yaml) in a scenarios/ folder beside the playbook",
                    "no-scenarios",
                )
            ]
        )
    suite = run_suite(paths)
    width = max(len(str(r.path)) for r in suite.runs)
    for run in suite.runs:
        label = {"pass": "PASS", "fail": "FAIL", "error": "ERROR"}[run.status]
        count = f"  ({plural(len(run.outcomes), 'expectation')})" if run.outcomes else ""
        click.echo(f"{label:<5} {run.path!s:<{width}}  {run.seconds * 1000:>6.0f} ms{count}")
    for run in suite.runs:
        for warning in run.warnings:
            from playcall.playbook import render_warning

            click.echo(render_warning(warning), err=True)
    bad = [r for r in suite.runs if r.status != "pass"]
    if bad:
        click.echo("")
        click.echo("=" * 30 + " failures " + "=" * 30)
        for run in bad:
            click.echo(f"--- {run.path} ({run.status}) ---")
            for line in failure_lines(run):
                click.echo(line)
    if junit:
        write_atomic(Path(junit), junit_xml(suite))
        click.echo(f"wrote {junit}", err=True)
    click.echo("")
    click.echo(summary_line(suite))
    if suite.exit_code:
        sys.exit(suite.exit_code)


@main.command("step")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "--script",
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Run the commands of this file ('-': standard input), one per line, instead of "
    "prompting; a command that fails stops the script with exit code 2.",
)
@handle_errors
def step_command(playbook: str, script: str | None) -> None:
    """Step PLAYBOOK's controller by hand: call plays, set sensors, take and undo steps,
    ask `why` and see the `options`; `save` writes a scenario (docs/runtime.md).

    PLAYBOOK may also be a controller file (.json) written by `playcall synth`. Without
    --script (and with a terminal) it prompts, completing commands and names.
    """
    from playcall.controller.symbolic import SymbolicController
    from playcall.runtime.stepper import Stepper
    from playcall.sim.stepsession import StepSession

    if script is None and not sys.stdin.isatty():
        script = "-"
    lines = _step_script_lines(script) if script is not None else None
    controller, _ = _controller_for(playbook)
    if not isinstance(controller, SymbolicController):
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(playbook),
                    "a version 1 controller file holds only the explicit machine; "
                    "`playcall step` needs the symbolic controller",
                    f"pass the playbook, or write the controller again with `playcall synth "
                    f"PLAYBOOK -o {playbook}`",
                    "step-explicit-controller",
                )
            ]
        )
    session = StepSession(Stepper(controller), playbook=Path(playbook))
    click.echo(session.banner())
    if script is not None and lines is not None:
        _step_script(session, script, lines)
    else:
        _step_prompt(session)


def _step_reply(reply: Any) -> bool:
    """Show a session's reply (writing its scenario first); False when the session ends."""
    if reply.save is not None:
        write_atomic(reply.save.path, reply.save.text)
    if reply.text:
        click.echo(reply.text)
    return not reply.quit


def _step_script_lines(script: str) -> list[str]:
    """The lines of a `step --script` file ('-': standard input)."""
    try:
        text = sys.stdin.read() if script == "-" else Path(script).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        reason = getattr(error, "strerror", None) or str(error)
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(script),
                    f"cannot read the script: {reason}",
                    "check the path",
                    "file-unreadable",
                )
            ]
        ) from None
    return text.splitlines()


def _step_script(session: Any, script: str, lines: list[str]) -> None:
    from playcall.runtime.stepper import StepperError

    name = "<stdin>" if script == "-" else script
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        click.echo(session.prompt() + line.strip())
        try:
            if not _step_reply(session.run(line)):
                break
        except StepperError as error:
            where = SourceLocation(name, number, 1, line.split()[0])
            raise InputError([Diagnostic(where, error.message, error.fix, error.code)]) from None
        except OSError as error:
            where = SourceLocation(name, number, 1, "save")
            raise InputError(
                [
                    Diagnostic(
                        where,
                        f"cannot write the scenario: {error.strerror}",
                        "check that the path is a writable file",
                        "file-unwritable",
                    )
                ]
            ) from None


def _step_prompt(session: Any) -> None:
    from prompt_toolkit import PromptSession
    from prompt_toolkit.completion import NestedCompleter, PathCompleter

    from playcall.runtime.stepper import StepperError

    tree = {**session.completion_tree(), "save": PathCompleter(expanduser=True)}
    prompt: PromptSession[str] = PromptSession(completer=NestedCompleter.from_nested_dict(tree))
    while True:
        try:
            line = prompt.prompt(session.prompt())
        except KeyboardInterrupt:
            continue
        except EOFError:
            break
        try:
            if not _step_reply(session.run(line)):
                break
        except StepperError as error:
            fix = f"\n    fix: {error.fix}" if error.fix else ""
            click.echo(f"error: {error.message}{fix}", err=True)
        except OSError as error:
            click.echo(f"error: cannot write the scenario: {error.strerror}", err=True)


def _is_controller_file(path: str) -> bool:
    """A controller file (JSON) rather than a playbook or slugs file: by its name, or, for
    other names, by its first non-blank character."""
    if path.endswith(".json"):
        return True
    if path.endswith((".yaml", ".yml", ".structuredslugs", ".slugsin")):
        return False
    try:
        with open(path, "rb") as handle:
            head = handle.read(256).lstrip()
    except OSError:
        return False
    return head.startswith(b"{")


def _synthesized_for_codegen(path: str, *, explicit: bool) -> Any:
    """The verified controller of the playbook (or slugs file) at ``path``, with its
    explicit machine when ``explicit``; exit 1 when unrealizable or vacuous."""
    from playcall.pipeline import VacuousSpecification, synthesize

    loaded = _load(path)
    _print_warnings(loaded)
    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    try:
        with _progress("synthesizing") as progress:
            result = synthesize(
                loaded.spec, vehicles=vehicles, explicit=explicit, progress=progress
            )
    except VacuousSpecification as error:
        _print_vacuity(loaded.spec.name, path, error.vacuity, err=True)
        sys.exit(EXIT_UNREALIZABLE)
    if result.controller is None:
        click.echo(
            f"{loaded.spec.name}: UNREALIZABLE; no code generated. "
            f"Run `playcall explain {path}` to see why.",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    return result.controller


def _controller_for(path: str) -> tuple[Any, Any]:
    """A controller from a controller file, or from a playbook (the controller cache, or
    synthesized)."""
    if _is_controller_file(path):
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
    "--format",
    "fmt",
    type=click.Choice(["text", "json"]),
    default="text",
    show_default=True,
    help="text: the core, counter-play and suggestions; json: the same, machine-readable.",
)
@click.option(
    "--semantics",
    type=click.Choice(["slugs", "robotics"]),
    default="slugs",
    show_default=True,
    help=SEMANTICS_HELP,
)
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False),
    help="Directory for the counter-play's timeline picture.",
)
@click.option(
    "--scenario",
    "scenario_file",
    type=click.Path(dir_okay=False),
    help="Write the counter-play as a scenario file that replays it, with an expectation "
    "the fixed playbook must meet (docs/testing.md).",
)
@handle_errors
def explain_command(
    playbook: str, fmt: str, semantics: str, output: str | None, scenario_file: str | None
) -> None:
    """Explain why PLAYBOOK is unrealizable, in its own terms.

    Prints a minimal unrealizable core (removing any of its elements makes the playbook
    realizable), a counter-play (how the environment defeats the vehicle, step by step)
    and suggestions. For a playbook realizable only because its assumptions can never
    hold (vacuous), why, and a minimal set of the conflicting assumptions. Exit code 0
    when realizable, 1 when unrealizable or vacuous.
    """
    from playcall.verify.explain import explain

    check_output(output, directory=True)
    check_output(scenario_file)
    loaded = _load(playbook)
    if scenario_file and loaded.playbook is None:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(playbook),
                    "--scenario writes a scenario for a playbook; this is a slugs file",
                    "explain the playbook (YAML) the specification was made from, or drop "
                    "--scenario",
                    "scenario-playbook",
                )
            ]
        )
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
    if scenario_file:
        _write_replay(result, playbook, scenario_file)
    if not result.realizable or result.vacuity is not None:
        sys.exit(EXIT_UNREALIZABLE)


def _write_replay(result: Any, playbook: str, scenario_file: str) -> None:
    """`explain --scenario`: the counter-play as a scenario file, and where its
    expectation fails on the counter-play itself."""
    if result.counterplay is None:
        why = "it is vacuous" if result.vacuity is not None else "it is realizable"
        click.echo(f"note: no counter-play ({why}); {scenario_file} not written", err=True)
        return
    from playcall.sim.expect import check_expectations, first_failure
    from playcall.sim.replay import counterplay_scenario, counterplay_trace
    from playcall.sim.scenario import dump_scenario

    scenario = counterplay_scenario(result.counterplay, result.spec, playbook, scenario_file)
    write_atomic(Path(scenario_file), dump_scenario(scenario))
    click.echo(
        f"wrote {scenario_file}: the counter-play as a scenario ({scenario.steps} "
        f"step{'s' if scenario.steps != 1 else ''}, playbook: {scenario.playbook_ref})",
        err=True,
    )
    trace = counterplay_trace(result.counterplay, result.spec, scenario)
    failed = first_failure(check_expectations(trace, scenario.expect, result.spec))
    for expectation in scenario.expect:
        click.echo(f"  expect {expectation.flow()}", err=True)
    if failed is not None:
        click.echo(
            f"  on the counter-play it fails at step {failed.step}: {failed.observed}", err=True
        )
    click.echo(
        f"  fix the playbook, then `playcall simulate {scenario_file}` must pass", err=True
    )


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


def _table(
    header: tuple[str, ...], rows: Sequence[tuple[str, ...]], right: tuple[int, ...] = ()
) -> list[str]:
    """Header and rows as aligned text columns as wide as their widest cell (the last
    column is not padded)."""
    widths = [max([len(header[k]), *(len(row[k]) for row in rows)]) for k in range(len(header))]

    def line(cells: tuple[str, ...]) -> str:
        out = [
            cell.rjust(widths[k]) if k in right else cell.ljust(widths[k])
            for k, cell in enumerate(cells[:-1])
        ]
        return "  ".join([*out, cells[-1]]).rstrip()

    return [line(header)] + [line(row) for row in rows]


def _sensor_text(sensors: Any, health: set[str]) -> str:
    """The sensors column of ``simulate`` and ``explain`` (one convention, docs/runtime.md):
    what differs from the nominal world: mission sensors that are true, and health sensors
    that have failed, as !Name; ``-`` when all is nominal."""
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
        rows = [
            (
                str(step.step),
                step.view.play or "-",
                _sensor_text(step.view.sensors, health),
                step.view.region or "-",
                (", ".join(step.view.behaviors) or "-")
                + (f"   <- {step.note}" if step.note else ""),
            )
            for step in cp.steps
        ]
        lines = _table(("step", "play", "sensors", "region", "behaviors"), rows, right=(0,))
        if cp.steps:
            click.echo("  " + lines[0])
        for step, line in zip(cp.steps, lines[1:], strict=True):
            click.echo("  " + line)
            if step.core:
                last = step.step == len(cp.steps) - 1 and cp.reason == "deadlock"
                what = "no move at all" if last else "no move to the goal"
                click.echo(
                    f"        [core] {what}: " + "; ".join(e.description for e in step.core)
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
@click.option(
    "--lang",
    type=click.Choice(["c", "python"]),
    required=True,
    help="c: a C99 header and source (no heap, no floats); python: one dependency-free "
    "module.",
)
@click.option(
    "-o",
    "--output",
    "outdir",
    required=True,
    type=click.Path(file_okay=False),
    help="Directory to write the generated files into (created if missing).",
)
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
    CONTROLLER file (docs/codegen.md), or from a playbook (then synthesized first; the
    table mode then also enumerates its explicit machine)."""
    from playcall.codegen import generate
    from playcall.controller.jsonio import load_controller
    from playcall.controller.symbolic import SymbolicController

    check_output(outdir, directory=True)
    if _is_controller_file(controller):
        loaded = load_controller(controller)
    else:
        loaded = _synthesized_for_codegen(controller, explicit=mode == "table")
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

    check_output(output, directory=True)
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
        f"explicit {plural(len(machine.states), 'state')}, "
        f"{plural(machine.transition_count, 'transition')}"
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
    click.echo(
        f"  {plural(len(result.files), 'file')} in {result.output}/ "
        f"(open {result.output}/report.md)"
    )
    if result.verification is not None and not result.verification.ok:
        _print_violations(result.verification)
        sys.exit(EXIT_INTERNAL)


def _variables_line(spec: Any) -> str:
    def bits(v: Any) -> int:
        return int(v.bit_width)

    ins = [v for v in spec.variables if v.owner == "env"]
    outs = [v for v in spec.variables if v.owner == "sys"]
    return (
        f"  variables: {plural(len(ins), 'input')} ({plural(sum(bits(v) for v in ins), 'bit')}), "
        f"{plural(len(outs), 'output')} ({plural(sum(bits(v) for v in outs), 'bit')})"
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


if __name__ == "__main__":  # pragma: no cover
    main()
