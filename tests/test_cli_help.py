"""The command line as a user meets it: the command list, help texts, shell completion,
codegen from a playbook, and LaTeX that pastes into a document (issue 12, item 8)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import click
from click.testing import CliRunner

from playcall.cli import COMMAND_SECTIONS, main
from playcall.pipeline import load_spec
from playcall.spec.render import render_latex, wrap_latex

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"


def _commands() -> dict[str, click.Command]:
    ctx = click.Context(main)
    out = {}
    for name in main.list_commands(ctx):
        command = main.get_command(ctx, name)
        assert command is not None
        out[name] = command
    return out


def test_the_command_list_is_in_workflow_sections_and_nothing_is_cut() -> None:
    result = CliRunner().invoke(main, ["--help"], terminal_width=80)
    assert result.exit_code == 0
    text = result.output
    titles = [title for title, _ in COMMAND_SECTIONS]
    positions = [text.index(title + ":") for title in titles]
    assert positions == sorted(positions)
    for name in _commands():
        line = next(row for row in text.splitlines() if row.strip().startswith(name + " "))
        assert "..." not in line, line
        assert len(line) <= 80, line
    # the design commands come before the build and fleet commands
    assert text.index("  check ") < text.index("  synth ") < text.index("  fleet ")


def test_every_registered_command_is_listed_once() -> None:
    result = CliRunner().invoke(main, ["--help"], terminal_width=100)
    for name in _commands():
        rows = [r for r in result.output.splitlines() if re.match(rf"\s+{name}\s", r)]
        assert len(rows) == 1, (name, rows)


def test_every_option_of_every_command_has_help() -> None:
    missing = [
        (name, option.opts)
        for name, command in _commands().items()
        for option in command.params
        if isinstance(option, click.Option) and not option.help and "--help" not in option.opts
    ]
    assert missing == []


def test_shell_completion_completes_commands_and_options() -> None:
    exe = Path(sys.executable).with_name("playcall")
    env = {**os.environ, "_PLAYCALL_COMPLETE": "bash_complete", "COMP_CWORD": "1"}
    words = subprocess.run(
        [str(exe)], env={**env, "COMP_WORDS": "playcall ch"}, capture_output=True, text=True
    )
    assert "plain,check" in words.stdout.split()
    options = subprocess.run(
        [str(exe)],
        env={**env, "COMP_WORDS": "playcall check --al", "COMP_CWORD": "2"},
        capture_output=True,
        text=True,
    )
    assert "--allow-vacuous" in options.stdout
    script = subprocess.run(
        [str(exe)],
        env={**os.environ, "_PLAYCALL_COMPLETE": "bash_source"},
        capture_output=True,
        text=True,
    )
    assert script.returncode == 0 and "_playcall_completion" in script.stdout
    docs = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert "_PLAYCALL_COMPLETE=bash_source" in docs and "zsh_source" in docs


def test_codegen_accepts_a_playbook(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        main, ["codegen", str(HARBOR), "--lang", "python", "--mode", "bdd", "-o", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    module = tmp_path / "playcall.py"
    assert module.exists()
    assert "invalid JSON" not in result.output
    # table mode from a playbook enumerates the explicit machine on the way
    table = CliRunner().invoke(
        main, ["codegen", str(ISR), "--lang", "c", "-o", str(tmp_path / "c")]
    )
    assert table.exit_code == 0, table.output
    assert (tmp_path / "c" / "playcall.c").exists()


def test_codegen_of_an_unrealizable_playbook_exits_1(tmp_path: Path) -> None:
    bad = ROOT / "tests" / "playbooks" / "unrealizable" / "far-mission-sensor.yaml"
    result = CliRunner().invoke(
        main, ["codegen", str(bad), "--lang", "python", "-o", str(tmp_path / "out")]
    )
    assert result.exit_code == 1
    assert "UNREALIZABLE" in result.output and "explain" in result.output
    assert not (tmp_path / "out").exists()


def test_latex_is_in_math_mode_and_wrapped() -> None:
    spec = load_spec(HARBOR).spec
    tex = render_latex(spec)
    displays = re.findall(r"\\\[\n\\begin\{aligned\}\n(.*?)\n\\end\{aligned\}\n\\\]", tex, re.S)
    parts = [part for part, formulas in spec.parts() if formulas]
    assert len(displays) == len(parts)
    for body in displays:
        for row in body.split(" \\\\\n"):
            assert row.count("{") == row.count("}")
            assert row.startswith(("\\phi", "&\\wedge ", "&\\quad "))
    # wrapping keeps every symbol: joining the rows gives the formula back
    formula = (
        r"\square (\mathit{a} \wedge \mathit{b} \rightarrow \bigcirc \mathit{c} \vee "
        r"\mathrm{one}(\mathit{x}, \mathit{y}))"
    )
    rows = wrap_latex(formula, width=12)
    assert len(rows) > 1
    assert " ".join(rows) == formula
    assert all(row.count("{") == row.count("}") for row in rows)


def test_the_docs_name_every_command() -> None:
    docs = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    for name in _commands():
        assert f"`playcall {name}" in docs, name


def test_the_module_entry_points_run_the_command(tmp_path: Path) -> None:
    """`python -m playcall` is the `playcall` command; `python -m playcall.cli.vehicle`,
    what the fleet spawns, is `playcall vehicle` on its own, with the same exit codes."""
    version = subprocess.run(
        [sys.executable, "-m", "playcall", "--version"], capture_output=True, text=True
    )
    assert version.returncode == 0 and version.stdout.startswith("playcall, version")
    helped = subprocess.run(
        [sys.executable, "-m", "playcall.cli.vehicle", "--help"], capture_output=True, text=True
    )
    assert helped.returncode == 0
    assert helped.stdout.startswith("Usage: python -m playcall.cli.vehicle [OPTIONS]")
    missing = subprocess.run(
        [sys.executable, "-m", "playcall.cli.vehicle", "--id", "uav-1", "--fleet", "nope.yaml"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert missing.returncode == 2, missing.stderr
    assert "nope.yaml" in missing.stderr and "Traceback" not in missing.stderr


def test_every_command_loads_only_when_asked() -> None:
    """`playcall --help` lists every command without importing any command module."""
    probe = (
        "import sys\n"
        "from playcall.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "loaded = sorted(m for m in sys.modules if m.startswith('playcall.cli.'))\n"
        "print(loaded)\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
