"""Imports flow one way (docs/architecture.md): a package imports only those above it."""

from __future__ import annotations

import ast
import re

from .conftest import ROOT

ORDER = [
    "errors",
    "files",
    "limits",
    "nodereader",
    "ltl",
    "playbook",
    "spec",
    "symbolic",
    "synthesis",
    "controller",
    "verify",
    "export",
    "pipeline",
    "runtime",
    "codegen",
    "sim",
    "derive",
    "evaluate",
    "team",
    "fleet",
    "console",
    "ros2",
    "demo",
    "cli",
    "__main__",
]

def test_imports_flow_down_the_pipeline() -> None:
    package = ROOT / "src" / "playcall"
    bad = []
    for path in package.rglob("*.py"):
        rel = path.relative_to(package)
        owner = rel.parts[0].removesuffix(".py")
        if owner == "__init__":  # the public API re-exports every stage
            continue
        assert owner in ORDER, f"{rel}: add its package to ORDER (and docs/architecture.md)"
        for match in re.finditer(r"^\s*(?:from|import) playcall\.(\w+)", path.read_text(), re.M):
            dep = match.group(1)
            upward = dep in ORDER and ORDER.index(dep) > ORDER.index(owner)
            if upward:
                bad.append(f"{rel} imports playcall.{dep}")
    assert bad == []


def test_the_game_solver_never_parses_text_and_playbooks_know_no_bdds() -> None:
    package = ROOT / "src" / "playcall"
    for sub in ("symbolic", "synthesis"):
        for path in (package / sub).rglob("*.py"):
            text = path.read_text()
            assert "ltl.parser" not in text and "import lark" not in text, path
    for path in (package / "playbook").rglob("*.py"):
        assert "dd.cudd" not in path.read_text() and "symbolic" not in path.read_text(), path


def _prints(tree: ast.AST) -> list[int]:
    """Lines of ``tree`` that print or use click: print(), click.echo/secho,
    sys.stdout/sys.stderr.write, import click."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if "click" in names or (isinstance(node, ast.ImportFrom) and node.module == "click"):
                lines.append(node.lineno)
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        if isinstance(func, ast.Name) and func.id == "print":
            lines.append(node.lineno)
        elif isinstance(func, ast.Attribute):
            owner = ast.unparse(func.value)
            if (owner, func.attr) in {
                ("click", "echo"),
                ("click", "secho"),
                ("sys.stdout", "write"),
                ("sys.stderr", "write"),
            }:
                lines.append(node.lineno)
    return lines


def test_only_the_command_line_prints() -> None:
    """Library code returns values and raises typed exceptions; only playcall.cli parses
    arguments and prints."""
    package = ROOT / "src" / "playcall"
    printing = []
    for path in package.rglob("*.py"):
        rel = path.relative_to(package)
        if rel.parts[0] == "cli":
            continue
        printing += [f"{rel}:{line}" for line in _prints(ast.parse(path.read_text()))]
    assert printing == []


def test_the_print_check_sees_prints() -> None:
    code = "import click\nprint(1)\nclick.echo(2)\nsys.stderr.write('x')\nx = 'print(3)'\n"
    assert _prints(ast.parse(code)) == [1, 2, 3, 4]
