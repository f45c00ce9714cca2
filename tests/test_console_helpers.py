"""Shared helpers of the console tests (no tests here).

The console's test fleet: the three ISR UAVs of examples/isr with the (cached) ISR
controller, no ground target (so that a UAV that reaches R_BC keeps searching), slow
refuelling (so that the refuel contingency lasts a few seconds) and a fast clock.
Only loopback addresses are used.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from playcall.console.app import Console
from playcall.console.backend import EmbeddedBackend
from playcall.fleet.loader import load_fleet
from tests.test_fleet_helpers import ISR_PLAYBOOK, KEY, ROOT, controller_file, isr_controller

UNREALIZABLE = ROOT / "tests" / "playbooks" / "unrealizable" / "far-mission-sensor.yaml"
ARTIFACTS = ROOT / "test-artifacts" / "console"
WAIT = 10.0

__all__ = ["ARTIFACTS", "KEY", "UNREALIZABLE", "WAIT", "console_fleet", "eventually", "start"]


def console_fleet(
    directory: Path, *, speed: float = 4.0, refuel_rate: float = 8.0, port: int = 7447
) -> Path:
    controller = controller_file(directory)
    text = f"""\
fleet: console-test
description: three ISR UAVs for the console tests
key: "{KEY}"
state_rate: 5
vehicles:
  uav-1: {{playbook: {ISR_PLAYBOOK}, start: [5, 6], controller: {controller}}}
  uav-2: {{playbook: {ISR_PLAYBOOK}, start: [5, 8], controller: {controller}}}
  uav-3: {{playbook: {ISR_PLAYBOOK}, start: [11, 6], controller: {controller}}}
teams:
  bc-team: [uav-1, uav-2]
  all: [uav-1, uav-2, uav-3]
world:
  dt: 0.05
  speed: {speed}
  refuel_rate: {refuel_rate}
  storage_fill: 0.02
script:
  - {{at: 0.5, call: SearchForest, vehicle: uav-3}}
zenoh:
  listen: [tcp/127.0.0.1:{port}]
  connect: [tcp/127.0.0.1:{port}]
"""
    path = directory / "console-fleet.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def start(
    directory: Path, *, time_scale: float = 3.0, **options: Any
) -> tuple[EmbeddedBackend, Console]:
    """An embedded backend (started, every vehicle up) and its console."""
    fleet = load_fleet(console_fleet(directory))
    controller = isr_controller()
    backend = EmbeddedBackend(
        fleet,
        log_path=directory / "mission.db",
        controllers={v: controller for v in fleet.vehicle_ids},
        time_scale=time_scale,
    )
    backend.start()
    try:
        assert backend.wait_ready(WAIT)
        console = Console(backend, **options)
    except BaseException:
        backend.close()
        raise
    return backend, console


def eventually(predicate: Callable[[], Any], timeout: float = WAIT, period: float = 0.05) -> Any:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period)
    return predicate()
