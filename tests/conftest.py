from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ISR = ROOT / "examples" / "isr" / "playbook.yaml"
SCENARIOS = ROOT / "examples" / "isr" / "scenarios"


@pytest.fixture(scope="session")
def isr_path() -> Path:
    return ISR
