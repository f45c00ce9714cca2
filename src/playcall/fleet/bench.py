"""Benchmarks of the fleet layer (for the benchmark table; docs/fleet.md "Performance").

* :func:`call_latency`: from sending a play call to the first state message of the
  vehicle that reflects it (the vehicle has verified the call, stepped its controller
  and published), on loopback: the vehicle in another process over Zenoh (``zenoh``),
  or in this process on the embedded bus (``embedded``).
* :func:`max_fleet`: the largest simulated fleet this machine sustains with every
  vehicle publishing 10 state messages per second and every message (states included)
  written to the mission log: a bounded doubling-then-bisection search, each trial a
  short run whose delivered state rate must reach ``required`` of the target.

Both are bounded in time and use only loopback addresses.
"""

from __future__ import annotations

import json
import socket
import sqlite3
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Literal

from playcall.controller.symbolic import AnyController
from playcall.fleet.agent import VehicleAgent
from playcall.fleet.bus import Bus, EmbeddedNetwork
from playcall.fleet.missionlog import MissionLog
from playcall.fleet.model import Fleet, KeySource, VehicleSpec
from playcall.fleet.operator import FleetMonitor, Operator, VehicleStatus
from playcall.playbook.model import Playbook
from playcall.sim.continuous import WorldSettings

Transport = Literal["embedded", "zenoh"]
BENCH_KEY = "playcall-benchmark-key-0123456789"


def free_port() -> int:
    """A free TCP port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@lru_cache(maxsize=1)
def _base() -> tuple[Path, Playbook, AnyController]:
    """The ISR playbook of examples/isr and its controller (synthesized once)."""
    from playcall.pipeline import controller_for
    from playcall.playbook import load_playbook

    path = Path(__file__).resolve().parents[3] / "examples" / "isr" / "playbook.yaml"
    playbook = load_playbook(path)
    return path, playbook, controller_for(playbook).controller


def _memory_fleet(vehicles: int) -> tuple[Fleet, AnyController]:
    """A fleet of ``vehicles`` UAVs of the ISR playbook, for agents in this process."""
    path, playbook, controller = _base()
    ids = tuple(f"uav-{k + 1}" for k in range(vehicles))
    fleet = Fleet(
        name="bench",
        source=path.with_name("bench-fleet.yaml"),
        vehicles=tuple(VehicleSpec(v, path, None, (5.0, 6.0)) for v in ids),
        teams=(("all", ids),),
        world=WorldSettings(),
        key_source=KeySource("inline", BENCH_KEY),
        playbooks=((path, replace(playbook, vehicles=ids)),),
    )
    return fleet, replace(controller, vehicles=ids)


def _fleet_file(directory: Path, port: int) -> tuple[Fleet, AnyController]:
    """A one-UAV fleet file on loopback ``port`` (for agents in other processes)."""
    from playcall.fleet.loader import load_fleet

    path, _playbook, controller = _base()
    file = directory / "bench-fleet.yaml"
    file.write_text(
        "fleet: bench\n"
        f'key: "{BENCH_KEY}"\n'
        f"vehicles:\n  uav-1: {{playbook: {json.dumps(str(path))}, start: [5, 6]}}\n"
        f"zenoh: {{listen: [tcp/127.0.0.1:{port}], connect: [tcp/127.0.0.1:{port}]}}\n",
        encoding="utf-8",
    )
    return load_fleet(file), controller


@dataclass(frozen=True, slots=True)
class LatencyResult:
    transport: str
    samples: int
    median_ms: float
    p99_ms: float
    max_ms: float
    lost: int

    def row(self) -> dict[str, float | int | str]:
        return {
            "transport": self.transport,
            "samples": self.samples,
            "median_ms": round(self.median_ms, 3),
            "p99_ms": round(self.p99_ms, 3),
            "max_ms": round(self.max_ms, 3),
            "lost": self.lost,
        }


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    index = min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))
    return ordered[index]


def call_latency(
    *,
    samples: int = 50,
    transport: Transport = "zenoh",
    timeout: float = 2.0,
    budget: float = 60.0,
) -> LatencyResult:
    """Median and 99th percentile of call → first state change, over ``samples`` calls
    alternating between two plays (stops early when ``budget`` seconds are spent)."""
    plays = ("TrackTargetBC", "SearchForest")
    with tempfile.TemporaryDirectory(prefix="playcall-bench-") as scratch:
        if transport == "zenoh":
            fleet, controller = _fleet_file(Path(scratch), free_port())
        else:
            fleet, controller = _memory_fleet(1)
        key = fleet.key()
        if transport == "zenoh":
            from playcall.fleet.runner import ProcessFleet

            runner = ProcessFleet(
                fleet,
                workdir=scratch,
                key=key,
                controllers={"uav-1": controller},
                extra_args=("--no-log-feed",),
            )
            bus: Bus = runner.bus
            monitor = runner.monitor
            operator = runner.operator
            close = runner.close
            runner.start()
        else:
            network = EmbeddedNetwork()
            bus = network.bus()
            agent = VehicleAgent(
                fleet, "uav-1", controller, network.bus(), key=key, publish_log=False
            )
            monitor = FleetMonitor(fleet, bus, key=key)
            operator = Operator(fleet, bus, key=key)
            monitor.start()
            agent.start()
            thread = threading.Thread(target=agent.run, daemon=True)
            thread.start()

            def close() -> None:
                agent.request_stop()
                thread.join(timeout=5)
                agent.stop()
                monitor.close()

        try:
            arrived: dict[str, float] = {}
            lock = threading.Lock()

            def on_change(status: VehicleStatus) -> None:
                call_id = (status.state or {}).get("last_call")
                if call_id is not None:
                    with lock:
                        arrived.setdefault(str(call_id), time.perf_counter())

            monitor.on_change(on_change)
            if not monitor.wait_until(
                lambda m: m.status("uav-1").state is not None and bool(m.status("uav-1").alive),
                20.0,
            ):
                raise RuntimeError("the benchmark vehicle did not come up")
            latencies: list[float] = []
            lost = 0
            deadline = time.monotonic() + budget
            for index in range(samples):
                if time.monotonic() > deadline:
                    break
                call = operator.make_call(plays[index % 2], vehicle="uav-1")
                sent = time.perf_counter()
                operator.send(call)
                ok = monitor.wait_until(_has(arrived, call.call_id), timeout)
                if ok:
                    with lock:
                        latencies.append((arrived[call.call_id] - sent) * 1000)
                else:
                    lost += 1
                time.sleep(0.02)
        finally:
            close()
    return LatencyResult(
        transport,
        len(latencies),
        statistics.median(latencies) if latencies else float("nan"),
        _percentile(latencies, 0.99),
        max(latencies) if latencies else float("nan"),
        lost,
    )


def _has(arrived: dict[str, float], ident: str) -> Callable[[FleetMonitor], bool]:
    return lambda _monitor: ident in arrived


@dataclass(frozen=True, slots=True)
class FleetTrial:
    vehicles: int
    rate: float  # delivered state messages per vehicle per second (the worst vehicle)
    mean_rate: float
    logged: int  # records written to the mission log
    ok: bool


@dataclass(frozen=True, slots=True)
class MaxFleetResult:
    transport: str
    max_vehicles: int
    target_rate: float
    trials: tuple[FleetTrial, ...]
    seconds: float
    bounded: bool  # True when the search stopped at max_vehicles or the time budget


def _trial(
    vehicles: int,
    *,
    transport: Transport,
    rate: float,
    seconds: float,
    required: float,
    scratch: Path,
) -> FleetTrial:
    fleet, controller = _memory_fleet(vehicles)
    key = fleet.key()
    log_path = scratch / f"trial-{vehicles}-{time.monotonic_ns()}.db"
    log = MissionLog(log_path)
    closers: list[object] = []
    if transport == "zenoh":
        from playcall.fleet.zenohbus import ZenohBus

        endpoint = (f"tcp/127.0.0.1:{free_port()}",)
        operator_bus: Bus = ZenohBus.open(fleet.zenoh, "operator", listen=endpoint)
        vehicle_bus: Bus = ZenohBus.open(fleet.zenoh, "vehicle", connect=endpoint)
        closers += [vehicle_bus, operator_bus]
    else:
        network = EmbeddedNetwork()
        operator_bus = network.bus()
        vehicle_bus = network.bus()
    monitor = FleetMonitor(fleet, operator_bus, key=key, log=log).start()
    agents = [
        VehicleAgent(
            fleet,
            v,
            controller,
            vehicle_bus,
            key=key,
            log=log,
            state_rate=rate,
            publish_log=False,
            log_states=True,
        )
        for v in fleet.vehicle_ids
    ]
    stop = threading.Event()
    threads = [threading.Thread(target=a.run, kwargs={"stop": stop}, daemon=True) for a in agents]
    try:
        for agent in agents:
            agent.start()
        if not monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), 10.0
        ):
            return FleetTrial(vehicles, 0.0, 0.0, 0, False)
        for thread in threads:
            thread.start()
        warm = 0.5
        time.sleep(warm)
        before = {s.vehicle: s.states for s in monitor.snapshot()}
        begin = time.monotonic()
        time.sleep(seconds)
        elapsed = time.monotonic() - begin
        after = {s.vehicle: s.states for s in monitor.snapshot()}
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=10)
        for agent in agents:
            agent.stop()
        monitor.close()
        for closer in closers:
            closer.close()  # type: ignore[attr-defined]
        log.close()
    rates = [(after[v] - before[v]) / elapsed for v in fleet.vehicle_ids]
    with closing(sqlite3.connect(log_path)) as conn:
        logged = int(conn.execute("SELECT count(*) FROM events").fetchone()[0])
    worst = min(rates)
    mean = sum(rates) / len(rates)
    # Sustained: the fleet as a whole delivers ``required`` of the rate, and no vehicle
    # falls more than a further 10 % behind (one late tick in a short window is noise).
    ok = mean >= required * rate and worst >= (required - 0.1) * rate
    return FleetTrial(vehicles, worst, mean, logged, ok)


def max_fleet(
    *,
    transport: Transport = "embedded",
    rate: float = 10.0,
    start: int = 4,
    max_vehicles: int = 256,
    trial_seconds: float = 4.0,
    required: float = 0.95,
    budget: float = 120.0,
) -> MaxFleetResult:
    """The largest fleet (at most ``max_vehicles``) that sustains ``rate`` state messages
    per second per vehicle, all logged: on average at least ``required`` × ``rate``, and
    no vehicle below (``required`` − 0.1) × ``rate``. Doubling from
    ``start`` until a trial fails, then bisection; stops when ``budget`` seconds are
    spent (then ``bounded`` is True and the answer is the largest size that passed)."""
    begin = time.monotonic()
    trials: list[FleetTrial] = []
    good = 0
    bad: int | None = None
    bounded = False
    with tempfile.TemporaryDirectory(prefix="playcall-maxfleet-") as scratch:

        def run(n: int) -> bool:
            trial = _trial(
                n,
                transport=transport,
                rate=rate,
                seconds=trial_seconds,
                required=required,
                scratch=Path(scratch),
            )
            trials.append(trial)
            return trial.ok

        n = max(1, start)
        while True:
            if time.monotonic() - begin > budget:
                bounded = True
                break
            if run(n):
                good = n
                if n >= max_vehicles:
                    bounded = True
                    break
                n = min(max_vehicles, n * 2)
            else:
                bad = n
                break
        while bad is not None and bad - good > max(1, good // 8):
            if time.monotonic() - begin > budget:
                bounded = True
                break
            middle = (good + bad) // 2
            if run(middle):
                good = middle
            else:
                bad = middle
    return MaxFleetResult(transport, good, rate, tuple(trials), time.monotonic() - begin, bounded)


__all__ = [
    "FleetTrial",
    "LatencyResult",
    "MaxFleetResult",
    "call_latency",
    "free_port",
    "max_fleet",
]
