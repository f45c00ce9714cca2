"""The documentation is current, self-contained and its links resolve.

* The tutorial's outputs come from running the code, and stay current.
* The project is complete without anything outside it: no shipped file (sources, docs,
  examples, tests, README.md, CHANGES.md) cites a file outside the repository, such as
  reading notes that are not shipped or a path on the machine it was written on.
* Every relative link of docs/*.md, README.md and CHANGES.md points to a file that
  exists, and a link's ``#anchor`` to a heading of that file.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ROOT

SHIPPED = ("src", "docs", "examples", "tests", "README.md", "CHANGES.md")
SKIPPED_DIRS = {"__pycache__", ".pytest_cache", ".mypy_cache", ".ruff_cache"}
# Files outside the repository that shipped files must not cite (the strings are split so
# that this file does not cite them either).
FORBIDDEN = (
    re.compile(r"\b" + "NO" + r"TES\b"),  # reading notes that are not shipped
    re.compile("sha" + "red/"),  # a directory beside the repository
    re.compile("/" + "work/"),  # the machine's own paths
)
LINKED = ("docs/*.md", "README.md", "CHANGES.md")


def test_tutorial_is_current() -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "make_tutorial.py"), "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def shipped_text_files() -> list[Path]:
    out: list[Path] = []
    for name in SHIPPED:
        top = ROOT / name
        candidates = [top] if top.is_file() else sorted(top.rglob("*"))
        for path in candidates:
            parts = set(path.relative_to(ROOT).parts)
            if not path.is_file() or parts & SKIPPED_DIRS or any(
                p.endswith(".egg-info") for p in parts
            ):
                continue
            out.append(path)
    return out


def read_text(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return None  # a binary file (a picture)


def test_no_shipped_file_cites_a_file_outside_the_repository() -> None:
    found: list[str] = []
    files = shipped_text_files()
    assert len(files) > 100
    for path in files:
        text = read_text(path)
        if text is None:
            continue
        for number, line in enumerate(text.splitlines(), start=1):
            if any(p.search(line) for p in FORBIDDEN):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not found, "cites a file outside the repository:\n" + "\n".join(found)


# --- links ---------------------------------------------------------------------------

_FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)
_CODE = re.compile(r"`+[^`\n]*`+")
_LINK = re.compile(r"\[[^\]\n]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
_HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.MULTILINE)


def prose(text: str) -> str:
    """The text without code blocks and code spans (``[](φ)`` there is LTL, not a link)."""
    return _CODE.sub("", _FENCE.sub("", text))


def anchors(text: str) -> set[str]:
    """The anchors GitHub gives the headings of a Markdown file."""
    out: set[str] = set()
    seen: dict[str, int] = {}
    for heading in _HEADING.findall(_FENCE.sub("", text)):
        plain = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).replace("`", "")
        slug = re.sub(r"[^\w\- ]", "", plain.lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        out.add(slug if count == 0 else f"{slug}-{count}")
    return out


def linked_files() -> list[Path]:
    return sorted({p for pattern in LINKED for p in ROOT.glob(pattern)})


def relative_links(path: Path) -> list[str]:
    return [t for t in _LINK.findall(prose(path.read_text(encoding="utf-8")))
            if not _SCHEME.match(t)]


@pytest.mark.parametrize("path", linked_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path: Path) -> None:
    broken: list[str] = []
    for target in relative_links(path):
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        if not dest.exists():
            broken.append(f"{target}: no file {dest}")
            continue
        if ROOT not in dest.parents and dest != ROOT:
            broken.append(f"{target}: outside the repository")
            continue
        if anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text("utf-8")):
            broken.append(f"{target}: no heading #{anchor} in {dest.relative_to(ROOT)}")
    assert not broken, f"{path.relative_to(ROOT)}: broken links:\n" + "\n".join(broken)


def test_the_link_checker_sees_links() -> None:
    readme = relative_links(ROOT / "README.md")
    assert "docs/semantics.md" in readme and "docs/playbook.md" in readme
    assert "semantics.md" in relative_links(ROOT / "docs" / "playbook.md")
    assert {"fix-1-exactly-one-region-instead-of-the-xor-chain", "options"} <= anchors(
        (ROOT / "docs" / "semantics.md").read_text("utf-8")
        + (ROOT / "docs" / "playbook.md").read_text("utf-8")
    )
    assert relative_links(ROOT / "docs" / "export.md") == []  # `[](...)` is code


def test_semantics_numbers_every_fix() -> None:
    text = (ROOT / "docs" / "semantics.md").read_text("utf-8")
    numbers = [int(n) for n in re.findall(r"^### Fix (\d+):", text, re.MULTILINE)]
    assert numbers == [1, 2, 3, 4, 5, 6, 7, 8]
    for template in ("(1)", "(2)", "(3)", "(4)", "(5)", "(6)", "(7)", "(8)"):
        assert template in text


def test_the_complete_example_is_the_shipped_example() -> None:
    """docs/playbook.md's complete example is examples/isr/playbook.yaml, verbatim."""
    text = (ROOT / "docs" / "playbook.md").read_text(encoding="utf-8")
    section = text[text.index("## A complete example") :]
    block = section[section.index("```yaml\n") + len("```yaml\n") :]
    block = block[: block.index("```\n")]
    assert block == (ROOT / "examples" / "isr" / "playbook.yaml").read_text(encoding="utf-8")
