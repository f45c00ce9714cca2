"""The fleet benchmarks run, are bounded, and answer sane numbers (tiny sizes here)."""

from __future__ import annotations

import math
import time

import pytest

from playcall.fleet.bench import call_latency, max_fleet


def test_call_latency_embedded() -> None:
    result = call_latency(samples=8, transport="embedded")
    assert result.samples == 8 and result.lost == 0
    assert 0 < result.median_ms <= result.p99_ms <= result.max_ms < 1000
    assert set(result.row()) == {"transport", "samples", "median_ms", "p99_ms", "max_ms", "lost"}


def test_call_latency_zenoh_loopback() -> None:
    pytest.importorskip("zenoh")
    result = call_latency(samples=8, transport="zenoh")
    assert result.samples == 8 and result.lost == 0
    assert 0 < result.median_ms < 500


def test_max_fleet_is_bounded() -> None:
    begin = time.monotonic()
    result = max_fleet(start=2, max_vehicles=4, trial_seconds=0.5, budget=20)
    assert time.monotonic() - begin < 30
    # the answer depends on the machine's load; only its bounds and shape are asserted
    assert 0 <= result.max_vehicles <= 4
    assert all(t.ok for t in result.trials if t.vehicles <= result.max_vehicles)
    assert result.trials and result.trials[0].vehicles == 2
    first = result.trials[0]
    assert first.logged > 0 and not math.isnan(first.rate)
    if result.max_vehicles == 4:
        assert result.bounded  # stopped at max_vehicles
