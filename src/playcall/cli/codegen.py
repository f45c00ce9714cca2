"""``playcall codegen``: C99 or Python from a controller."""

from __future__ import annotations

import click

from playcall.cli._common import (
    check_output,
    is_controller_file,
    progress_reporter,
    synthesized_for_codegen,
)
from playcall.errors import (
    Diagnostic,
    InputError,
    SourceLocation,
)


@click.command("codegen")
@click.argument("controller", type=click.Path(dir_okay=False))
@click.option(
    "--lang",
    type=click.Choice(["c", "python"]),
    required=True,
    help="c: a C99 header and source (no heap, no floats); python: one dependency-free module.",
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
def codegen_command(controller: str, lang: str, outdir: str, mode: str, prefix: str) -> None:
    """Generate C99 (header + source, no heap) or dependency-free Python from a
    CONTROLLER file (docs/codegen.md), or from a playbook (then synthesized first; the
    table mode then also enumerates its explicit machine)."""
    from playcall.codegen import generate
    from playcall.controller.jsonio import load_controller
    from playcall.controller.symbolic import SymbolicController

    check_output(outdir, directory=True)
    if is_controller_file(controller):
        loaded = load_controller(controller)
    else:
        loaded = synthesized_for_codegen(controller, explicit=mode == "table")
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
    with progress_reporter("generating code") as note:
        paths = generate(loaded, lang, outdir, mode=mode, prefix=prefix, progress=note)  # type: ignore[arg-type]
    for path in paths:
        click.echo(f"wrote {path}")
