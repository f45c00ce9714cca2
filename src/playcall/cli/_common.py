"""What the command modules share: exit codes, output paths, loading a playbook or
slugs file, and the printers of warnings, vacuity, violations and progress."""

from __future__ import annotations

import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import click

from playcall.errors import (
    Diagnostic,
    InputError,
    PlaycallError,
    SourceLocation,
    UnrealizableError,
    VerificationFailed,
    plural,
)

EXIT_OK = 0
EXIT_UNREALIZABLE = 1
EXIT_INVALID = 2
EXIT_INTERNAL = 3


def fail(message: str, code: int) -> None:
    click.echo(message, err=True)
    sys.exit(code)


def report_error(error: BaseException) -> int:
    """Print what an exception that ended a command means, and return its exit code: a
    :class:`~playcall.errors.PlaycallError` carries its own (``exit_code``); anything
    else is a bug (3, with a traceback only under ``PLAYCALL_DEBUG=1``). Never a
    traceback otherwise. The one place that turns exceptions into exit codes: the
    command group calls it (see :class:`playcall.cli.WorkflowGroup`), and so does
    ``check --watch`` for each check."""
    if isinstance(error, InputError):
        count = len(error.diagnostics)
        click.echo(error.render() + f"\n{count} error{'s' if count != 1 else ''}", err=True)
    elif isinstance(error, VerificationFailed):
        print_violations(error.result)
        click.echo(f"internal error: {error} (a bug in playcall; please report it)", err=True)
    elif isinstance(error, UnrealizableError):
        click.echo(f"unrealizable: {error}", err=True)
    elif isinstance(error, PlaycallError):
        click.echo(f"error: {error}", err=True)
    elif isinstance(error, KeyboardInterrupt):
        click.echo("interrupted", err=True)
        return 130
    elif isinstance(error, BrokenPipeError):  # the reader went away (`playcall … | head`)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    else:
        if os.environ.get("PLAYCALL_DEBUG"):
            traceback.print_exception(error)
        click.echo(
            f"internal error: {type(error).__name__}: {error}\n"
            "This is a bug in playcall; please report it "
            "(run with PLAYCALL_DEBUG=1 for a traceback).",
            err=True,
        )
        return EXIT_INTERNAL
    return error.exit_code if isinstance(error, PlaycallError) else EXIT_INTERNAL


PASSED_THROUGH = (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit)
"""What commands raise to end on purpose: click's own exits and errors, ``sys.exit``."""


def guarded(run: Callable[[], Any]) -> Any:
    """Run ``run``; an exception other than :data:`PASSED_THROUGH` is reported and
    becomes ``SystemExit`` with its exit code."""
    try:
        return run()
    except PASSED_THROUGH:
        raise
    except BaseException as error:
        sys.exit(report_error(error))


def write_atomic(path: Path, text: str) -> None:
    """Write a file so that readers never see half of it: a temporary file beside it,
    renamed over it. On failure the temporary file is removed and the error is an
    InputError naming the path (exit code 2)."""
    from playcall.files import write_atomic as write_file

    try:
        write_file(path, text)
    except OSError as error:
        raise output_error(str(path), f"cannot write {path}: {error.strerror or error}") from None


def output_error(path: str, message: str) -> InputError:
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
            raise output_error(path, f"the output folder {path} exists and is not a folder")
        if not directory and target.is_dir():
            raise output_error(path, f"the output file {path} is a folder")
        if not directory and not target.is_file():
            raise output_error(
                path, f"the output file {path} is not a regular file (a device or a FIFO?)"
            )
    folder = target if directory else target.parent
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise output_error(path, f"cannot create the folder {folder}: {existing} is a file")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise output_error(path, f"cannot write into the folder {existing}: permission denied")


def emit(text: str, output: str | None) -> None:
    if output:
        write_atomic(Path(output), text)
    else:
        click.echo(text, nl=False)


SEMANTICS_HELP = (
    "slugs: for every admissible initial input there is an initial output; robotics: "
    "every initial state allowed by both initial conditions must be winning "
    "(docs/semantics.md)."
)

SEMANTICS_OPTION = click.option(
    "--semantics",
    type=click.Choice(["slugs", "robotics"]),
    default="slugs",
    show_default=True,
    help=SEMANTICS_HELP,
)
"""The ``--semantics`` option of the commands that solve a game."""

TEAM_MODE_OPTION = click.option(
    "--team",
    "team_mode",
    type=click.Choice(["joint", "contracts"]),
    default=None,
    help="How the fleet keeps its team constraints: joint (one controller for the team, "
    "run by a coordinator here, which directs the vehicles) or contracts (every vehicle "
    "runs its own contract controller and passes tokens for shared regions to its "
    "neighbours over the bus). Default: joint up to 120 joint state bits, contracts "
    "above (docs/team.md).",
)
"""The ``--team`` option of the commands that run a fleet with team constraints."""


def format_option(
    help_text: str, *, choices: tuple[str, ...] = ("text", "json")
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """A ``--format`` option (parameter ``fmt``) over ``choices``, the first the default."""
    return click.option(
        "--format",
        "fmt",
        type=click.Choice(list(choices)),
        default=choices[0],
        show_default=True,
        help=help_text,
    )


def load_input(path: str) -> Any:
    from playcall.pipeline import load_spec

    return load_spec(path)


def print_warnings(loaded: Any) -> None:
    playbook = loaded.playbook
    if playbook is None:
        return
    from playcall.playbook import render_warning

    for warning in getattr(playbook, "warnings", ()):
        click.echo(render_warning(warning), err=True)


def print_vacuity(name: str, playbook: str, vacuity: Any, *, err: bool = False) -> None:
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
    click.echo("  fix: remove or weaken one of them; --allow-vacuous synthesizes anyway", err=err)


def print_suspicious(controller: Any, playbook: Any) -> None:
    from playcall.playbook import render_warning
    from playcall.verify.warnings import warnings_for

    for warning in warnings_for(controller, playbook):
        click.echo(render_warning(warning), err=True)


def view_line(view: Any) -> str:
    on = [s for s, v in view.sensors if v]
    return (
        f"play={view.play or '-'}  sensors={','.join(on) or '-'}  region={view.region}  "
        f"behaviors={','.join(view.behaviors) or '-'}"
    )


def print_violations(result: Any) -> None:
    for violation in result.violations[:10]:
        click.echo(f"  {violation.kind}: {violation.message}", err=True)
        for formula in violation.formulas:
            click.echo(f"      broken: {formula}", err=True)
        witness = getattr(violation, "witness", None)
        if witness is not None:
            if witness.view is not None:
                goal = f" (goal {witness.goal})" if witness.goal is not None else ""
                click.echo(f"      state{goal}: {view_line(witness.view)}", err=True)
            if witness.next_view is not None:
                click.echo(f"      next:  {view_line(witness.next_view)}", err=True)
            elif witness.inputs:
                inputs = ", ".join(f"{k}={v}" for k, v in witness.inputs)
                click.echo(f"      next inputs: {inputs}", err=True)
        ce = getattr(violation, "counterexample", None)
        if ce is not None and ce.views:
            click.echo("      counterexample:", err=True)
            n = len(ce.prefix)
            for index, view in enumerate(ce.views):
                mark = "loop " if index >= n else "     "
                click.echo(f"      {mark}{index:>3}  {view_line(view)}", err=True)


EXIT_TEST_FAILED = 1  # simulate and test: an expectation failed (docs/testing.md)


def is_controller_file(path: str) -> bool:
    """A controller file rather than a playbook (:func:`playcall.pipeline.is_controller_path`)."""
    from playcall.pipeline import is_controller_path

    return is_controller_path(path)


def synthesize_or_exit(
    loaded: Any, path: str, *, err: bool = False, note: str = "", **options: Any
) -> Any:
    """:func:`playcall.pipeline.synthesize` of a loaded playbook or slugs file (its
    vehicles, progress on stderr, ``options`` passed on); a vacuous one is reported (and
    ``note`` after it) and exits 1."""
    from playcall.pipeline import VacuousSpecification, synthesize

    vehicles = loaded.playbook.vehicles if loaded.playbook is not None else ()
    try:
        with progress_reporter("synthesizing") as progress:
            return synthesize(loaded.spec, vehicles=vehicles, progress=progress, **options)
    except VacuousSpecification as error:
        print_vacuity(loaded.spec.name, path, error.vacuity, err=err)
        if note:
            click.echo(note, err=True)
        sys.exit(EXIT_UNREALIZABLE)


def synthesized_for_codegen(path: str, *, explicit: bool) -> Any:
    """The verified controller of the playbook (or slugs file) at ``path``, with its
    explicit machine when ``explicit``; exit 1 when unrealizable or vacuous."""
    loaded = load_input(path)
    print_warnings(loaded)
    result = synthesize_or_exit(loaded, path, err=True, explicit=explicit)
    if result.controller is None:
        click.echo(
            f"{loaded.spec.name}: UNREALIZABLE; no code generated. "
            f"Run `playcall explain {path}` to see why.",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    return result.controller


def controller_for(path: str) -> tuple[Any, Any]:
    """The controller and playbook of ``path`` (:func:`playcall.pipeline.controller_for`:
    a controller file, or a playbook's cached or synthesized controller); exit 1 with a
    hint when the playbook is unrealizable."""
    from playcall.errors import UnrealizableError
    from playcall.pipeline import controller_for as find

    try:
        with progress_reporter("synthesizing") as progress:
            found = find(path, progress=progress)
    except UnrealizableError:
        name = load_input(path).spec.name
        click.echo(
            f"{name}: UNREALIZABLE; nothing to simulate. Run `playcall explain {path}` to see why.",
            err=True,
        )
        sys.exit(EXIT_UNREALIZABLE)
    return found.controller, found.playbook


def format_table(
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


def sensor_text(sensors: Any, health: set[str]) -> str:
    """The sensors column of ``simulate`` and ``explain`` (one convention, docs/runtime.md):
    what differs from the nominal world: mission sensors that are true, and health sensors
    that have failed, as !Name; ``-`` when all is nominal."""
    shown = [n for n, v in sensors if v and n not in health]
    shown += [f"!{n}" for n, v in sensors if not v and n in health]
    return ",".join(shown) or "-"


def variables_line(spec: Any) -> str:
    """``  variables: N inputs (B bits), M outputs (C bits)`` for a GR1Spec."""
    from playcall.spec.bits import BitLayout

    layout = BitLayout.of(spec)
    ins, outs = len(layout.inputs), len(layout.outputs)
    return (
        f"  variables: {plural(ins, 'input')} ({plural(layout.input_bits, 'bit')}), "
        f"{plural(outs, 'output')} ({plural(layout.output_bits, 'bit')})"
    )


def ms(seconds: float) -> str:
    return f"{seconds * 1000:.0f} ms" if seconds < 10 else f"{seconds:.1f} s"


class progress_reporter:
    """Progress on stderr for phases longer than a second, when stderr is a terminal.

    Used as ``with progress_reporter("synthesizing") as note: library_call(progress=note)``: the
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
