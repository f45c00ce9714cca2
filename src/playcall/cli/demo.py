"""``playcall demo``: the paper's demonstration, end to end."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from playcall.cli._common import (
    EXIT_INTERNAL,
    check_output,
    ms,
    print_violations,
    progress_reporter,
    variables_line,
)
from playcall.errors import (
    plural,
)


@click.command("demo")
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
def demo_command(output: str, playbook: str | None) -> None:
    """The paper's demonstration (section V), end to end.

    Compiles examples/isr/playbook.yaml, synthesizes and verifies the controller, runs
    the scenarios of Figures 2-5 (examples/isr/scenarios/), and writes the spec (text,
    LaTeX, JSON), the controller (JSON, DOT), the pictures and report.md.
    """
    from playcall.demo import run_demo

    check_output(output, directory=True)
    with progress_reporter("running the demonstration"):
        result = run_demo(Path(output), Path(playbook) if playbook else None)
    synthesis = result.synthesis
    controller = synthesis.controller
    machine = synthesis.explicit
    assert controller is not None and machine is not None
    click.echo(f"playcall demo: {result.playbook}")
    click.echo(f"  spec: {variables_line(synthesis.spec).strip()}")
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
        + ", ".join(f"{n} {ms(s)}" for n, s in result.timings)
        + f"; total {ms(result.seconds)}"
    )
    click.echo(
        f"  {plural(len(result.files), 'file')} in {result.output}/ "
        f"(open {result.output}/report.md)"
    )
    if result.verification is not None and not result.verification.ok:
        print_violations(result.verification)
        sys.exit(EXIT_INTERNAL)
