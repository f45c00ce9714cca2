"""Progress notes: on a terminal (a real pseudo-terminal here) after the delay, with what
the engine is doing; nothing at all when stderr is not a terminal."""

from __future__ import annotations

import os
import pty
import subprocess
import sys
import time
from pathlib import Path

from .conftest import ROOT

HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"


def _run_on_a_terminal(args: list[str], env: dict[str, str]) -> tuple[int, str, str]:
    leader, follower = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "playcall.cli", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=follower,
        env=env,
    )
    os.close(follower)
    chunks: list[bytes] = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            data = os.read(leader, 4096)
        except OSError:  # the terminal closed: the process is done
            break
        if not data:
            break
        chunks.append(data)
    out, _ = process.communicate(timeout=120)
    os.close(leader)
    return process.returncode, out.decode(), b"".join(chunks).decode(errors="replace")


def _slow_playbook(tmp_path: Path) -> Path:
    """A 14x14 grid with 32 plays: its check takes about a second, long enough for the
    ticker (the shipped examples check in tens of milliseconds). The contingencies get
    priorities so that the check prints no warning on stderr."""
    from benchmarks.generators import grid_playbook_yaml

    text = grid_playbook_yaml(14, 14, 32, seed=0)
    text = text.replace("behavior: Refuel,", "priority: 2, behavior: Refuel,")
    text = text.replace("behavior: Recalibrate,", "priority: 1, behavior: Recalibrate,")
    path = tmp_path / "grid.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_progress_shows_on_a_terminal_and_never_elsewhere(tmp_path: Path) -> None:
    env = dict(os.environ, PLAYCALL_PROGRESS_AFTER="0", PLAYCALL_CACHE="off")
    slow = _slow_playbook(tmp_path)
    code, out, terminal = _run_on_a_terminal(["check", str(slow)], env)
    assert code == 0 and "REALIZABLE" in out
    assert "synthesizing: " in terminal and ("fixpoint: pass" in terminal or "strategy" in terminal)
    assert "\r" in terminal and "\n" not in terminal  # one line, rewritten in place
    plain = subprocess.run(
        [sys.executable, "-m", "playcall.cli", "check", str(slow)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert plain.returncode == 0 and plain.stderr == ""
