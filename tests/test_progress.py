"""Progress notes: on a terminal (a real pseudo-terminal here) after the delay, with what
the engine is doing; nothing at all when stderr is not a terminal."""

from __future__ import annotations

import os
import pty
import subprocess
import sys
import time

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


def test_progress_shows_on_a_terminal_and_never_elsewhere() -> None:
    env = dict(os.environ, PLAYCALL_PROGRESS_AFTER="0", PLAYCALL_CACHE="off")
    code, out, terminal = _run_on_a_terminal(["check", str(HARBOR)], env)
    assert code == 0 and "REALIZABLE" in out
    assert "synthesizing: " in terminal and ("fixpoint: pass" in terminal or "strategy" in terminal)
    assert "\r" in terminal and "\n" not in terminal  # one line, rewritten in place
    plain = subprocess.run(
        [sys.executable, "-m", "playcall.cli", "check", str(HARBOR)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert plain.returncode == 0 and plain.stderr == ""
