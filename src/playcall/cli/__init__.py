"""The ``playcall`` command: the one package that parses arguments and prints.

One module per command family: :mod:`~playcall.cli.spec` (spec, schema),
:mod:`~playcall.cli.synth` (check, synth), :mod:`~playcall.cli.verify`,
:mod:`~playcall.cli.simulate` (simulate, test, step), :mod:`~playcall.cli.explain`,
:mod:`~playcall.cli.codegen`, :mod:`~playcall.cli.demo`, :mod:`~playcall.cli.fleet` (fleet,
vehicle, call, status, replay), :mod:`~playcall.cli.console`, :mod:`~playcall.cli.team`,
:mod:`~playcall.cli.derive` and :mod:`~playcall.cli.evaluate`; :mod:`~playcall.cli.vehicle`
is what the fleet spawns (``python -m playcall.cli.vehicle``). Each is imported only when
its command runs (click's lazy-group pattern), so ``playcall --help`` loads none of them.

Exit codes: 0 success (realizable), 1 unrealizable, 2 invalid input or usage, 3 internal
error (a bug: please report it). The library's exceptions carry theirs
(:attr:`playcall.errors.PlaycallError.exit_code`); :class:`WorkflowGroup` catches them
once, for every command (:func:`playcall.cli._common.report_error`). Set
``PLAYCALL_DEBUG=1`` to see tracebacks.
"""

from __future__ import annotations

import importlib
from typing import Any

import click

from playcall import __version__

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


# Every command, imported only when it runs (or when --help or completion asks for its
# options): a command starts with only its own module and what that needs.
LAZY_COMMANDS: dict[str, str] = {
    "spec": "playcall.cli.spec:spec_command",
    "schema": "playcall.cli.spec:schema_command",
    "check": "playcall.cli.synth:check_command",
    "synth": "playcall.cli.synth:synth_command",
    "verify": "playcall.cli.verify:verify_command",
    "simulate": "playcall.cli.simulate:simulate_command",
    "test": "playcall.cli.simulate:test_command",
    "step": "playcall.cli.simulate:step_command",
    "explain": "playcall.cli.explain:explain_command",
    "codegen": "playcall.cli.codegen:codegen_command",
    "demo": "playcall.cli.demo:demo_command",
    "vehicle": "playcall.cli.fleet:vehicle_command",
    "call": "playcall.cli.fleet:call_command",
    "status": "playcall.cli.fleet:status_command",
    "fleet": "playcall.cli.fleet:fleet_command",
    "replay": "playcall.cli.fleet:replay_command",
    "console": "playcall.cli.console:console_command",
    "team": "playcall.cli.team:team_command",
    "derive": "playcall.cli.derive:derive_command",
    "evaluate": "playcall.cli.evaluate:evaluate_command",
}


class WorkflowGroup(click.Group):
    """A command group that lists its commands in workflow sections (COMMAND_SECTIONS);
    commands not named there are listed last, with their own short help. The commands of
    LAZY_COMMANDS are imported on first use (click's lazy-group pattern); the command
    list itself needs only COMMAND_SECTIONS. A command's exception ends here: its
    message and exit code come from :func:`~playcall.cli._common.report_error`."""

    def _names(self) -> set[str]:
        return set(self.commands) | set(LAZY_COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        command = super().get_command(ctx, cmd_name)
        if command is None and cmd_name in LAZY_COMMANDS:
            module, _, attribute = LAZY_COMMANDS[cmd_name].partition(":")
            command = getattr(importlib.import_module(module), attribute)
            assert isinstance(command, click.Command) and command.name == cmd_name
            self.add_command(command)
        return command

    def invoke(self, ctx: click.Context) -> Any:
        from playcall.cli._common import guarded

        return guarded(lambda: super(WorkflowGroup, self).invoke(ctx))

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


def command(name: str) -> click.Command:
    """The command ``name`` (imported on demand), e.g. to run it on its own."""
    module, _, attribute = LAZY_COMMANDS[name].partition(":")
    found = getattr(importlib.import_module(module), attribute)
    assert isinstance(found, click.Command)
    return found


__all__ = ["COMMAND_SECTIONS", "LAZY_COMMANDS", "WorkflowGroup", "command", "main"]
