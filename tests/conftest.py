from __future__ import annotations

import atexit
import os
import shutil
import signal
import tempfile
from pathlib import Path

import pytest

# The controller cache of this test session: its own directory (never the user's), shared
# by the subprocesses the tests start.
os.environ["PLAYCALL_CACHE_DIR"] = tempfile.mkdtemp(prefix="playcall-test-cache-")
atexit.register(shutil.rmtree, os.environ["PLAYCALL_CACHE_DIR"], True)

# A test run started in the background by a non-interactive shell (`./run test &`) has
# SIGINT ignored, and so would every process the tests start, since an ignored signal
# survives exec (and a Python process started that way never raises KeyboardInterrupt):
# the tests that stop a command with Ctrl-C need the default back for their children.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
SCENARIOS = ROOT / "examples" / "isr" / "scenarios"


@pytest.fixture(scope="session")
def isr_path() -> Path:
    return ISR
