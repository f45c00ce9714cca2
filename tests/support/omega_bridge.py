"""omega for the differential tests: the one bridge, :mod:`benchmarks.omega_bridge`
(the benchmarks' engine table uses it too), which this module re-exports."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.omega_bridge import omega_realizable, solve_with_omega  # noqa: E402

__all__ = ["omega_realizable", "solve_with_omega"]
