"""The ``playcall`` command: the only module that prints.

Exit codes: 0 success (realizable), 1 unrealizable, 2 invalid input or usage, 3 internal
error (a bug: please report it). Set ``PLAYCALL_DEBUG=1`` to see tracebacks.
"""

from __future__ import annotations

import functools
import json
import os
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from playcall import __version__
from playcall.errors import InputError, PlaycallError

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


SPEC_FORMATS = ["text", "latex", "json"]


@main.command("spec")
@click.argument("playbook", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(SPEC_FORMATS),
    default="text",
    show_default=True,
    help="text: grouped by part with provenance; latex: the paper's notation; "
    "json: the stable structure of docs/spec-json.md.",
)
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write to a file.")
@click.option(
    "--paper-literal",
    is_flag=True,
    help="Undo the NOTES.md fixes 2 and 3 (unmerged behaviors, printed contingency (7)).",
)
@handle_errors
def spec_command(playbook: str, fmt: str, output: str | None, paper_literal: bool) -> None:
    """Print the GR(1) specification of PLAYBOOK.

    Deliberate deviations from the printed paper, each documented in docs/playbook.md:
    exactly-one region instead of a parity (⊻) chain; all uses of a behavior merged into
    one biconditional; contingency (7) triggered by the failed health sensors
    (options: merge_behaviors, contingency: paper, or --paper-literal).
    """
    from playcall.pipeline import load_spec
    from playcall.spec.render import render_json, render_latex, render_text

    spec = load_spec(playbook, paper_literal=paper_literal).spec
    render = {"text": render_text, "latex": render_latex, "json": render_json}[fmt]
    _emit(render(spec), output)


@main.command("schema")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write to a file.")
@handle_errors
def schema_command(output: str | None) -> None:
    """Print the JSON Schema of the Playbook format (for editors)."""
    from playcall.playbook import playbook_json_schema

    _emit(json.dumps(playbook_json_schema(), indent=2) + "\n", output)


if __name__ == "__main__":  # pragma: no cover
    main()
