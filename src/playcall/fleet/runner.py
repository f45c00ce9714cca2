"""Run a whole simulated fleet on this machine (``playcall fleet``).

* :class:`EmbeddedFleet`: every vehicle agent in a thread of this process, on an
  :class:`~playcall.fleet.bus.EmbeddedNetwork` (no Zenoh needed);
* :class:`ProcessFleet`: one process per vehicle (``python -m playcall.cli.vehicle``)
  connected over Zenoh to this process, the operator, which listens on the fleet's
  ``zenoh.listen`` endpoints.

Both give an :class:`~playcall.fleet.operator.Operator` and a
:class:`~playcall.fleet.operator.FleetMonitor`, can kill and restart a vehicle, play the
fleet file's ``script`` of calls, and write one mission log. When the fleet file has
team ``constraints:``, both also run the team's operator-side station (``team``): in
joint mode the coordinator (:class:`~playcall.fleet.teamrun.TeamRuntime`), which directs
the vehicles the constraints name with the joint controller; in contracts mode
(``team_mode="contracts"``, or by default for a large team) every such vehicle runs its
own contract controller and passes tokens over the bus, and
:class:`~playcall.fleet.contractrun.ContractsRuntime` only watches (docs/team.md, "In the
fleet").
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from playcall.controller.jsonio import save_controller
from playcall.controller.symbolic import AnyController, SymbolicController
from playcall.fleet.agent import (
    ScaledAgent,
    VehicleAgent,
    check_controller,
    load_vehicle_controller,
)
from playcall.fleet.bus import EmbeddedBus, EmbeddedNetwork
from playcall.fleet.contractrun import ContractsRuntime, contract_controllers, fleet_team_mode
from playcall.fleet.missionlog import MissionLog
from playcall.fleet.model import Fleet, FleetError, ScriptCall
from playcall.fleet.operator import FleetMonitor, Operator
from playcall.fleet.script import ScriptRunner
from playcall.fleet.teamrun import TeamRuntime, TeamStation
from playcall.team.contracts import ContractDecomposition


def fleet_controllers(
    fleet: Fleet, overrides: Mapping[str, AnyController] | None = None
) -> dict[str, AnyController]:
    """Every vehicle's controller, synthesizing each playbook once."""
    out: dict[str, AnyController] = {}
    by_source: dict[str, AnyController] = {}
    for spec in fleet.vehicles:
        if overrides and spec.id in overrides:
            controller = overrides[spec.id]
            check_controller(controller, spec.id, "the given controller")
            out[spec.id] = controller
            continue
        source = str(spec.controller or spec.playbook)
        if source in by_source:
            controller = by_source[source]
            check_controller(controller, spec.id, source)
        else:
            controller = load_vehicle_controller(fleet, spec.id)
            by_source[source] = controller
        out[spec.id] = controller
    return out


MAX_TIME_SCALE = 50.0
"""The embedded fleet's world runs at most this many times faster than the wall clock."""


class _TeamPlan:
    """How a fleet runs its team constraints: the mode (None without constraints), why,
    and in contracts mode the decomposition and the vehicles' contract controllers."""

    def __init__(self, fleet: Fleet, requested: str | None) -> None:
        self.mode, self.why, product = fleet_team_mode(fleet, requested)
        self.decomposition: ContractDecomposition | None = None
        self.controllers: dict[str, AnyController] = {}
        if self.mode == "contracts":
            self.decomposition, self.controllers = contract_controllers(fleet, product)

    def controllers_with(
        self, overrides: Mapping[str, AnyController] | None
    ) -> dict[str, AnyController]:
        """The caller's controllers, the contract controllers in contracts mode."""
        return {**dict(overrides or {}), **self.controllers}

    def station(
        self,
        fleet: Fleet,
        bus: Any,
        monitor: FleetMonitor,
        key: bytes,
        log: MissionLog | None,
        controller: SymbolicController | None,
    ) -> TeamStation | None:
        """The operator-side team station: the joint coordinator (its joint controller
        synthesized and verified now, or from the controller cache), or the contracts
        watcher."""
        if self.mode is None:
            return None
        if self.mode == "contracts":
            return ContractsRuntime(
                fleet, bus, monitor, key=key, log=log, decomposition=self.decomposition
            )
        return TeamRuntime(fleet, bus, monitor, key=key, log=log, controller=controller)

    def refuse_restart(self, vehicle: str) -> None:
        """Contracts mode: a vehicle of a token ring cannot be restarted into the
        running mission (:class:`FleetError`)."""
        decomposition = self.decomposition
        if decomposition is not None and any(vehicle in r.vehicles for r in decomposition.rings):
            raise FleetError(
                f"vehicle {vehicle} cannot be restarted into a running contracts-mode "
                "team: its contract controller starts with its initial token, which could "
                "duplicate or lose one. Restart the whole fleet, or run the team in joint "
                "mode (--team joint), where the coordinator takes a vehicle back"
            )


class EmbeddedFleet:
    """All agents in this process (see the module docstring)."""

    def __init__(
        self,
        fleet: Fleet,
        *,
        key: bytes | None = None,
        log_path: str | Path | None = None,
        controllers: Mapping[str, AnyController] | None = None,
        state_rate: float | None = None,
        log_states: bool | None = None,
        time_scale: float = 1.0,
        team_controller: SymbolicController | None = None,
        agent_class: type[VehicleAgent] | None = None,
        operator_keys: Mapping[str, bytes] | None = None,
        team_mode: str | None = None,
    ) -> None:
        """``agent_class``: the agents' class (default :class:`VehicleAgent`, or
        :class:`ScaledAgent` when ``time_scale`` is not 1); ``operator_keys``: the
        operators' keys the agents accept calls from (default: the fleet file's);
        ``team_mode``: joint or contracts (default: joint up to the size bound)."""
        if not 0 < time_scale <= MAX_TIME_SCALE:
            raise FleetError(
                f"the time scale must be in (0, {MAX_TIME_SCALE:g}]; got {time_scale:g}"
            )
        self.fleet = fleet
        self.key = key if key is not None else fleet.key()
        self.plan = _TeamPlan(fleet, team_mode)
        self.team_mode = self.plan.mode
        self.controllers = fleet_controllers(fleet, self.plan.controllers_with(controllers))
        self.time_scale = time_scale
        self.agent_class = agent_class or (VehicleAgent if time_scale == 1.0 else ScaledAgent)
        self.operator_keys = operator_keys
        self.network = EmbeddedNetwork()
        self.log = MissionLog(log_path, synchronous=fleet.log.synchronous) if log_path else None
        self.state_rate = state_rate
        self.log_states = log_states
        self.bus = self.network.bus()
        self.monitor = FleetMonitor(fleet, self.bus, key=self.key, log=self.log)
        self.operator = Operator.of_fleet(fleet, self.bus, fleet_key=self.key, log=self.log)
        self.agents: dict[str, VehicleAgent] = {}
        self._threads: dict[str, threading.Thread] = {}
        self._buses: dict[str, EmbeddedBus] = {}
        scale = time_scale
        self.script = ScriptRunner(
            fleet, self.operator, self.monitor, clock=lambda: time.monotonic() * scale
        )
        self.team = self.plan.station(
            fleet, self.bus, self.monitor, self.key, self.log, team_controller
        )

    def start(self) -> EmbeddedFleet:
        self.monitor.start()
        if self.team is not None:
            self.team.start()
        for vehicle in self.fleet.vehicle_ids:
            self.start_vehicle(vehicle)
        return self

    def start_vehicle(self, vehicle: str) -> VehicleAgent:
        if vehicle in self._threads and self._threads[vehicle].is_alive():
            raise FleetError(f"vehicle {vehicle} is already running")
        bus = self.network.bus()
        agent = self.agent_class(
            self.fleet,
            vehicle,
            self.controllers[vehicle],
            bus,
            key=self.key,
            log=self.log,
            state_rate=self.state_rate,
            publish_log=False,
            log_states=self.log_states,
            close_bus=True,
            operator_keys=self.operator_keys,
        )
        agent.time_scale = self.time_scale
        agent.start()
        thread = threading.Thread(target=agent.run, name=f"agent-{vehicle}", daemon=True)
        self.agents[vehicle] = agent
        self._buses[vehicle] = bus
        self._threads[vehicle] = thread
        thread.start()
        return agent

    def kill(self, vehicle: str) -> None:
        """Stop a vehicle abruptly, as a crash would: it leaves the bus without a word."""
        agent = self.agents[vehicle]
        agent.request_stop()
        self._threads[vehicle].join(timeout=5)
        self._buses[vehicle].close()

    def stop_vehicle(self, vehicle: str) -> None:
        agent = self.agents[vehicle]
        agent.request_stop()
        self._threads[vehicle].join(timeout=5)
        if not self._buses[vehicle].closed:
            agent.stop()

    def restart(self, vehicle: str) -> VehicleAgent:
        self.plan.refuse_restart(vehicle)
        return self.start_vehicle(vehicle)

    def step_script(self) -> list[ScriptCall]:
        """Play the script (:class:`~playcall.fleet.script.ScriptRunner`): send what is
        due, resend what is not acknowledged; return the calls sent for the first time."""
        return self.script.tick()

    def close(self) -> None:
        if self.team is not None:
            self.team.close()
        for vehicle in list(self.agents):
            if not self._buses[vehicle].closed:
                self.stop_vehicle(vehicle)
        self.monitor.close()
        self.bus.close()
        if self.log is not None:
            self.log.close()

    def __enter__(self) -> EmbeddedFleet:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


class ProcessFleet:
    """One process per vehicle over Zenoh; this process is the operator."""

    def __init__(
        self,
        fleet: Fleet,
        *,
        workdir: str | Path,
        key: bytes | None = None,
        log_path: str | Path | None = None,
        listen: Sequence[str] | None = None,
        controllers: Mapping[str, AnyController] | None = None,
        state_rate: float | None = None,
        python: str = sys.executable,
        record_feed: bool = False,
        extra_args: Sequence[str] = (),
        team_controller: SymbolicController | None = None,
        team_mode: str | None = None,
    ) -> None:
        from playcall.fleet.zenohbus import ZenohBus

        self.fleet = fleet
        self.key = key if key is not None else fleet.key()
        self.workdir = Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.plan = _TeamPlan(fleet, team_mode)
        self.team_mode = self.plan.mode
        self.controllers = fleet_controllers(fleet, self.plan.controllers_with(controllers))
        self.log_path = Path(log_path) if log_path else None
        self.log = (
            MissionLog(self.log_path, synchronous=fleet.log.synchronous) if self.log_path else None
        )
        self.listen = tuple(listen) if listen is not None else fleet.zenoh.listen
        self.python = python
        self.state_rate = state_rate
        self.extra_args = tuple(extra_args)
        settings = fleet.zenoh
        if self.team_mode == "contracts":  # the vehicles hear each other: gossip
            from playcall.fleet.zenohbus import mesh

            settings, _ = mesh(settings, "operator", self.listen)
        self.bus = ZenohBus.open(settings, "operator", listen=self.listen)
        self.monitor = FleetMonitor(
            fleet, self.bus, key=self.key, log=self.log, record_feed=record_feed
        )
        self.operator = Operator.of_fleet(fleet, self.bus, fleet_key=self.key, log=self.log)
        self.processes: dict[str, subprocess.Popen[bytes]] = {}
        self._stderr: dict[str, IO[bytes]] = {}
        self._controller_files: dict[str, Path] = {}
        self.script = ScriptRunner(fleet, self.operator, self.monitor)
        self.team = self.plan.station(
            fleet, self.bus, self.monitor, self.key, self.log, team_controller
        )
        self._closed = False

    def controller_file(self, vehicle: str) -> Path:
        if vehicle not in self._controller_files:
            controller = self.controllers[vehicle]
            for known, path in self._controller_files.items():
                if self.controllers[known] is controller:
                    self._controller_files[vehicle] = path
                    break
            else:
                path = self.workdir / f"controller-{vehicle}.json"
                save_controller(controller, path)
                self._controller_files[vehicle] = path
        return self._controller_files[vehicle]

    def command(self, vehicle: str) -> list[str]:
        args = [
            self.python,
            "-m",
            "playcall.cli.vehicle",
            "--id",
            vehicle,
            "--fleet",
            str(self.fleet.source),
            "--simulate",
            "--controller",
            str(self.controller_file(vehicle)),
            "--exit-with-parent",
            "--parent-pid",
            str(os.getpid()),
        ]
        for endpoint in self.listen:
            args += ["--connect", endpoint]
        if self.log_path is not None:
            args += ["--log", str(self.log_path)]
        if self.state_rate is not None:
            args += ["--rate", str(self.state_rate)]
        return args + list(self.extra_args)

    def start(self) -> ProcessFleet:
        self.monitor.start()
        if self.team is not None:
            self.team.start()
        for vehicle in self.fleet.vehicle_ids:
            self.start_vehicle(vehicle)
        return self

    def start_vehicle(self, vehicle: str) -> subprocess.Popen[bytes]:
        old = self.processes.get(vehicle)
        if old is not None and old.poll() is None:
            raise FleetError(f"vehicle {vehicle} is already running (pid {old.pid})")
        if vehicle in self._stderr:
            self._stderr.pop(vehicle).close()
        stderr = (self.workdir / f"{vehicle}.stderr").open("ab")
        self._stderr[vehicle] = stderr
        env = dict(os.environ)
        env.setdefault("PYTHONUNBUFFERED", "1")
        process = subprocess.Popen(
            self.command(vehicle),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            env=env,
        )
        self.processes[vehicle] = process
        return process

    def kill(self, vehicle: str) -> None:
        """SIGKILL the vehicle's process (a crash: no goodbye)."""
        process = self.processes[vehicle]
        process.kill()
        process.wait(timeout=10)

    def stop_vehicle(self, vehicle: str, timeout: float = 5.0) -> int | None:
        process = self.processes[vehicle]
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)
        return process.returncode

    def restart(self, vehicle: str) -> subprocess.Popen[bytes]:
        self.plan.refuse_restart(vehicle)
        return self.start_vehicle(vehicle)

    def stderr_of(self, vehicle: str) -> str:
        path = self.workdir / f"{vehicle}.stderr"
        return path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""

    def step_script(self) -> list[ScriptCall]:
        """As :meth:`EmbeddedFleet.step_script`."""
        return self.script.tick()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.team is not None:
            self.team.close()
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + 5.0
        for process in self.processes.values():
            try:
                process.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)
        for stream in self._stderr.values():
            stream.close()
        self._stderr.clear()
        self.monitor.close()
        self.bus.close()
        if self.log is not None:
            self.log.close()

    def __enter__(self) -> ProcessFleet:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.close()


__all__ = ["MAX_TIME_SCALE", "EmbeddedFleet", "ProcessFleet", "fleet_controllers"]
