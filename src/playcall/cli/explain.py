"""``playcall explain``: why a playbook is unrealizable or vacuous, in its own terms."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

from playcall.cli._common import (
    EXIT_UNREALIZABLE,
    SEMANTICS_OPTION,
    check_output,
    format_option,
    format_table,
    load_input,
    print_vacuity,
    print_warnings,
    progress_reporter,
    sensor_text,
    write_atomic,
)
from playcall.errors import (
    Diagnostic,
    InputError,
    SourceLocation,
)


@click.command("explain")
@click.argument("playbook", type=click.Path(dir_okay=False))
@format_option("text: the core, counter-play and suggestions; json: the same, machine-readable.")
@SEMANTICS_OPTION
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
    loaded = load_input(playbook)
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
    print_warnings(loaded)
    with progress_reporter("explaining"):
        result = explain(loaded.spec, loaded.playbook, semantics=semantics)
    if fmt == "json":
        click.echo(json.dumps(result.to_json(), indent=1))
    elif result.vacuity is not None:
        print_vacuity(result.spec.name, playbook, result.vacuity)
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
    click.echo(f"  fix the playbook, then `playcall simulate {scenario_file}` must pass", err=True)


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
                sensor_text(step.view.sensors, health),
                step.view.region or "-",
                (", ".join(step.view.behaviors) or "-")
                + (f"   <- {step.note}" if step.note else ""),
            )
            for step in cp.steps
        ]
        lines = format_table(("step", "play", "sensors", "region", "behaviors"), rows, right=(0,))
        if cp.steps:
            click.echo("  " + lines[0])
        for step, line in zip(cp.steps, lines[1:], strict=True):
            click.echo("  " + line)
            if step.core:
                last = step.step == len(cp.steps) - 1 and cp.reason == "deadlock"
                what = "no move at all" if last else "no move to the goal"
                click.echo(f"        [core] {what}: " + "; ".join(e.description for e in step.core))
        if cp.reason == "liveness" and cp.loop_start is not None:
            click.echo(f"  ... steps {cp.loop_start}-{len(cp.steps) - 1} repeat forever")
    if result.suggestions:
        click.echo("")
        click.echo("Suggestions:")
        for suggestion in result.suggestions:
            where = f"{suggestion.location}: " if suggestion.location else ""
            click.echo(f"  - {where}{suggestion.message}")
            click.echo(f"    fix: {suggestion.fix}")
