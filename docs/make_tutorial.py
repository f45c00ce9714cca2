"""Render docs/tutorial.md from docs/tutorial.in.md by running every command in it.

Each ``$ playcall ...`` line of a ```console block is run from the repository root and
its output is written under it. A trailing comment selects or marks output:
``# lines A-B`` keeps those lines of the output; ``# times vary`` is a note for readers
(the check below ignores timings everywhere).

    python docs/make_tutorial.py           # rewrite docs/tutorial.md
    python docs/make_tutorial.py --check   # exit 1 if docs/tutorial.md is out of date
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "docs" / "tutorial.in.md"
TARGET = ROOT / "docs" / "tutorial.md"
TIMING = re.compile(r"\b\d+(\.\d+)? ?(ms|s)\b")


def run(command: str) -> str:
    text, _, comment = command.partition("  #")
    argv = shlex.split(text)
    assert argv[0] == "playcall", command
    done = subprocess.run(
        [sys.executable, "-m", "playcall.cli", *argv[1:]],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    output = done.stdout + done.stderr
    lines = output.rstrip("\n").splitlines()
    match = re.search(r"lines (\d+)-(\d+)", comment)
    if match:
        lines = lines[int(match.group(1)) - 1 : int(match.group(2))]
    if done.returncode:
        lines.append(f"(exit code {done.returncode})")
    return "\n".join(lines)


def render() -> str:
    out: list[str] = []
    in_console = False
    for line in SOURCE.read_text(encoding="utf-8").splitlines():
        if line.startswith("```console"):
            in_console = True
            out.append(line)
            continue
        if in_console and line.startswith("```"):
            in_console = False
        if in_console and line.startswith("$ "):
            out.append(line)
            result = run(line[2:])
            if result:
                out.append(result)
            continue
        out.append(line)
    text = "\n".join(out) + "\n"
    return text.replace(
        "(`python docs/make_tutorial.py` regenerates the page; a test checks it is current)",
        "(`python docs/make_tutorial.py` regenerates the page from `docs/tutorial.in.md`; a "
        "test checks it is current)",
    )


def normalise(text: str) -> str:
    return TIMING.sub("T", text)


def main() -> int:
    text = render()
    if "--check" in sys.argv:
        current = TARGET.read_text(encoding="utf-8") if TARGET.exists() else ""
        if normalise(current) != normalise(text):
            print("docs/tutorial.md is out of date: run python docs/make_tutorial.py")
            return 1
        return 0
    TARGET.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
