"""The tutorial's outputs come from running the code, and stay current."""

from __future__ import annotations

import subprocess
import sys

from .conftest import ROOT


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
