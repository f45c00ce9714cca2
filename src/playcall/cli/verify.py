"""``playcall verify``: independently verify a controller file."""

from __future__ import annotations

import sys
from typing import Any

import click

from playcall.cli._common import (
    EXIT_UNREALIZABLE,
    load_input,
    print_violations,
)
from playcall.errors import (
    Diagnostic,
    InputError,
    SourceLocation,
)


@click.command("verify")
@click.argument("controller", type=click.Path(dir_okay=False))
@click.argument("playbook", type=click.Path(dir_okay=False), required=False)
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
        spec = load_input(playbook).spec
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
            print_violations(result)
            failed = True
    if failed:
        sys.exit(EXIT_UNREALIZABLE)
