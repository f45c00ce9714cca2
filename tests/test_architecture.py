"""Imports flow one way (docs/architecture.md): a package imports only those above it."""

from __future__ import annotations

import re

from .conftest import ROOT

ORDER = [
    "errors",
    "files",
    "limits",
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
]
# the click commands that live beside their packages are the CLI layer: they reuse the
# CLI's error handling and drive packages further down the list (the fleet command starts
# the ROS 2 views, the team command reads fleet files)
COMMAND_MODULES = {
    "fleet/commands.py",
    "console/commands.py",
    "team/commands.py",
    "derive/commands.py",
    "evaluate/commands.py",
}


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
            if upward and rel.as_posix() not in COMMAND_MODULES:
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
