"""``playcall spec`` and ``playcall schema``: the GR(1) specification and the playbook
JSON Schema."""

from __future__ import annotations

import json

import click

from playcall.cli._common import (
    check_output,
    emit,
)

SPEC_FORMATS = ["text", "latex", "json", "structuredslugs", "slugsin", "spectra", "tlsf", "ltlmop"]


@click.command("spec")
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
    help="Undo fixes 2 and 3 of docs/semantics.md (unmerged behaviors, printed contingency (7)).",
)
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
        emit(renderers[fmt](spec), output)
        return
    from playcall.export import export_spec

    emit(export_spec(spec, fmt, playbook=loaded.playbook), output)


@click.command("schema")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write to a file.")
def schema_command(output: str | None) -> None:
    """Print the JSON Schema of the Playbook format (for editors)."""
    from playcall.playbook import playbook_json_schema

    check_output(output)
    emit(json.dumps(playbook_json_schema(), indent=2) + "\n", output)
