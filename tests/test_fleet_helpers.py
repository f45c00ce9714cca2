"""Shared helpers of the fleet tests (no tests here).

The ISR controller is synthesized once per test process and written once per directory;
fleet files are written into ``tmp_path`` and refer to the repository's playbooks by
absolute path. Only loopback addresses are used.
"""

from __future__ import annotations

import functools
import socket
import time
from collections.abc import Callable
from pathlib import Path

from playcall.controller.jsonio import save_controller
from playcall.controller.symbolic import AnyController as Controller

ROOT = Path(__file__).resolve().parent.parent
ISR_PLAYBOOK = ROOT / "examples" / "isr" / "playbook.yaml"
UGV_PLAYBOOK = ROOT / "examples" / "mixed" / "ugv.yaml"
KEY = "test-fleet-key-0123456789abcdef"


@functools.cache
def controller_for(playbook: Path = ISR_PLAYBOOK) -> Controller:
    from playcall.pipeline import load_spec, synthesize

    loaded = load_spec(playbook)
    assert loaded.playbook is not None
    controller = synthesize(loaded.spec, vehicles=loaded.playbook.vehicles).controller
    assert controller is not None
    return controller


def isr_controller() -> Controller:
    return controller_for(ISR_PLAYBOOK)


def controller_file(directory: Path, playbook: Path = ISR_PLAYBOOK) -> Path:
    path = directory / f"{playbook.stem}-controller.json"
    if not path.exists():
        save_controller(controller_for(playbook), path)
    return path


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def fleet_yaml(
    *,
    controller: Path | None = None,
    port: int = 7447,
    speed: float = 20.0,
    state_rate: float = 5.0,
    extra_world: str = "",
    extra: str = "",
) -> str:
    """An ISR fleet of three UAVs (uav-1..3, team bc-team = uav-1, uav-2)."""
    ctrl = f", controller: {controller}" if controller is not None else ""
    return f"""\
fleet: test
key: "{KEY}"
state_rate: {state_rate}
vehicles:
  uav-1: {{playbook: {ISR_PLAYBOOK}, start: [5, 6]{ctrl}}}
  uav-2: {{playbook: {ISR_PLAYBOOK}, start: [5, 8]{ctrl}}}
  uav-3: {{playbook: {ISR_PLAYBOOK}, start: [11, 6]{ctrl}}}
teams:
  bc-team: [uav-1, uav-2]
  all: [uav-1, uav-2, uav-3]
world:
  dt: 0.05
  speed: {speed}
  refuel_rate: 200
  targets: [{{name: truck, at: [8, 2]}}]
{extra_world}zenoh:
  listen: [tcp/127.0.0.1:{port}]
  connect: [tcp/127.0.0.1:{port}]
{extra}"""


def write_fleet(directory: Path, name: str = "fleet.yaml", **kwargs: object) -> Path:
    if "controller" not in kwargs:
        kwargs["controller"] = controller_file(directory)
    path = directory / name
    path.write_text(fleet_yaml(**kwargs), encoding="utf-8")  # type: ignore[arg-type]
    return path


def eventually(predicate: Callable[[], bool], timeout: float, period: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return predicate()
