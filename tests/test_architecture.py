"""Imports flow one way (docs/architecture.md): a package imports only those above it."""

from __future__ import annotations

import re

from .conftest import ROOT

ORDER = [
    "errors",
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
    "fleet",
    "console",
    "demo",
    "cli",
]
# the click commands of the fleet and the console reuse the CLI's error handling
ALLOWED = {("fleet/commands.py", "cli"), ("console/commands.py", "cli")}


def test_imports_flow_down_the_pipeline() -> None:
    package = ROOT / "src" / "playcall"
    bad = []
    for path in package.rglob("*.py"):
        rel = path.relative_to(package)
        owner = rel.parts[0].removesuffix(".py")
        if owner not in ORDER:
            continue
        for match in re.finditer(r"^\s*(?:from|import) playcall\.(\w+)", path.read_text(), re.M):
            dep = match.group(1)
            upward = dep in ORDER and ORDER.index(dep) > ORDER.index(owner)
            if upward and (rel.as_posix(), dep) not in ALLOWED:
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
