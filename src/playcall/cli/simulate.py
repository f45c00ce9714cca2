"""``playcall simulate``, ``playcall test`` and ``playcall step``: running a controller
through scenarios, checking their expectations, stepping by hand."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

from playcall.cli._common import (
    EXIT_TEST_FAILED,
    check_output,
    controller_for,
    format_option,
    format_table,
    sensor_text,
    write_atomic,
)
from playcall.errors import (
    Diagnostic,
    InputError,
    SourceLocation,
    plural,
)


@click.command("simulate")
@click.argument("files", metavar="[PLAYBOOK] SCENARIO", nargs=-1, type=click.Path(dir_okay=False))
@format_option(
    "table: one line per step; json: every step's inputs, outputs and events.",
    choices=(
        "table",
        "json",
    ),
)
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False),
    help="Directory for the timeline and map pictures (PNG and SVG).",
)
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
    controller, book = controller_for(playbook)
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
                sensor_text(step.sensors, health),
                step.region,
                (", ".join(step.behaviors) or "-")
                + (f"  [{', '.join(step.events)}]" if step.events else ""),
            )
            for step in trace.steps
        ]
        header = ("step", "play", "sensors", "region", "behaviors")
        lines = format_table(header, rows, right=(0,))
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


@click.command("test")
@click.argument("folder", metavar="[DIR]", default=".", type=click.Path())
@click.option(
    "--junit-xml",
    "junit",
    type=click.Path(dir_okay=False),
    help="Also write the results as JUnit XML to this file (for CI systems).",
)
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


@click.command("step")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "--script",
    type=click.Path(dir_okay=False, allow_dash=True),
    help="Run the commands of this file ('-': standard input), one per line, instead of "
    "prompting; a command that fails stops the script with exit code 2.",
)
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
    controller, _ = controller_for(playbook)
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
