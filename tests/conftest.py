from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest

# The controller cache of this test session: its own directory (never the user's), shared
# by the subprocesses the tests start.
os.environ["PLAYCALL_CACHE_DIR"] = tempfile.mkdtemp(prefix="playcall-test-cache-")
atexit.register(shutil.rmtree, os.environ["PLAYCALL_CACHE_DIR"], True)

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
SCENARIOS = ROOT / "examples" / "isr" / "scenarios"


@pytest.fixture(scope="session")
def isr_path() -> Path:
    return ISR
