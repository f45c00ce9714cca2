"""`playcall check --watch`: a real process re-checks a playbook on every save, shows the
diagnostics of a broken save, recovers on the next, and stops on Ctrl-C (issue 12,
item 11)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"


class _Lines:
    """The process's merged output, read on a thread, waited on by content."""

    def __init__(self, process: subprocess.Popen[str]) -> None:
        self.lines: list[str] = []
        self._process = process
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        assert self._process.stdout is not None
        for line in self._process.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, text: str, count: int = 1, timeout: float = 60.0) -> list[str]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if sum(text in line for line in self.lines) >= count:
                return list(self.lines)
            if self._process.poll() is not None and not self._thread.is_alive():
                break
            time.sleep(0.05)
        raise AssertionError(f"no {count} x {text!r} in:\n" + "\n".join(self.lines))


def test_watch_rechecks_on_every_save(tmp_path: Path) -> None:
    playbook = tmp_path / "harbor.yaml"
    shutil.copy(HARBOR, playbook)
    exe = Path(sys.executable).with_name("playcall")
    process = subprocess.Popen(
        [str(exe), "check", "--watch", str(playbook)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PLAYCALL_CACHE": "off"},
    )
    out = _Lines(process)
    try:
        out.wait_for("-- exit code 0")
        assert any("REALIZABLE" in line for line in out.lines)
        time.sleep(0.3)  # the watcher is set up right after the first check

        # a broken save: the diagnostics with file and line, and the loop goes on
        text = HARBOR.read_text(encoding="utf-8")
        broken = text.replace("\nregions:", "\nbogus_key: 1\nregions:", 1)
        assert broken != text
        playbook.write_text(broken, encoding="utf-8")
        lines = out.wait_for("-- exit code 2")
        line_no = broken.splitlines().index("bogus_key: 1") + 1
        assert any(f"{playbook}:{line_no}:1" in line and "bogus_key" in line for line in lines)

        # an editor that saves by replacing the file
        fixed = tmp_path / ".harbor.yaml.swp"
        fixed.write_text(text, encoding="utf-8")
        os.replace(fixed, playbook)
        lines = out.wait_for("-- exit code 0", count=2)
        assert sum("REALIZABLE" in line for line in lines) >= 2
        assert process.poll() is None  # still watching

        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=10) == 0
        out.wait_for("stopped watching", timeout=5)
        assert not any("Traceback" in line for line in out.lines)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        out._thread.join(timeout=5)
        assert process.stdout is not None
        process.stdout.close()


def test_watch_of_a_missing_file_is_an_input_error(tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("playcall")
    result = subprocess.run(
        [str(exe), "check", "--watch", str(tmp_path / "nope.yaml")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == 2
    assert "nope.yaml" in result.stderr and "Traceback" not in result.stderr
