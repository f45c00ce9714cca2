"""The fleet's ``playcall`` subcommands.

* ``playcall vehicle --id ID --fleet FLEET [--simulate]``: run one vehicle agent;
* ``playcall call PLAY (--vehicle ID | --team NAME) --fleet FLEET``: call a play;
* ``playcall status --fleet FLEET [--watch]``: the fleet's live table;
* ``playcall fleet FLEET [--embedded|--zenoh] [--duration S]``: run a simulated fleet;
* ``playcall replay LOG...``: re-run a mission log and check it reproduces exactly.

Exit codes as everywhere: 0 ok, 1 the thing asked did not happen (a call not
acknowledged, a vehicle not up, a replay that diverges), 2 invalid input or usage,
3 internal error. Only these commands print.

Why one module of this size: the five fleet commands (vehicle, call, status, fleet,
replay) share the fleet-file, key and endpoint options and the helpers that load them;
each command is about a screen.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import click

from playcall.cli._common import TEAM_MODE_OPTION, format_option

EXIT_GRACE_S = 3.0
"""After a stop request, the agent leaves cleanly within this many seconds or exits
anyway (a middleware session that hangs on close must not leave an orphan flying; the
mission log survives a hard exit)."""


def _exit_soon() -> None:
    import threading

    timer = threading.Timer(EXIT_GRACE_S, lambda: os._exit(0))
    timer.daemon = True
    timer.start()


def _refuse_a_second_agent(fleet: Any, vehicle: str, connect: tuple[str, ...] | None) -> None:
    """Raise :class:`~playcall.fleet.model.FleetError` when an agent of ``vehicle`` is
    already alive. Vehicles are peers that only reach the hub (the operator), so the
    question goes to the hub as a Zenoh client, which the hub routes for (as for
    `playcall status`); without a reachable hub there is nobody to ask."""
    from playcall.fleet.messages import Keys
    from playcall.fleet.model import FleetError
    from playcall.fleet.zenohbus import ZenohBus, ZenohUnavailable

    try:
        probe = ZenohBus.open(fleet.zenoh, "tool", connect=connect)
    except ZenohUnavailable:
        return
    try:
        deadline = time.monotonic() + 2.0
        while probe.peers() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)  # the hub's connection comes up asynchronously
        alive = probe.tokens(Keys(fleet.name).alive(vehicle), timeout=1.0)
    finally:
        probe.close()
    if alive:
        raise FleetError(
            f"vehicle {vehicle} is already running on fleet {fleet.name} (its liveliness "
            f"token {alive[0]} is on the bus); stop that agent first, or give this one "
            "another --id"
        )


def _die_with_parent(expected: int | None = None) -> int:
    """Linux: ask the kernel for SIGTERM when the parent process dies (prctl
    PR_SET_PDEATHSIG), then make sure it has not died already: the parent is ``expected``
    (the pid the fleet runner passed) and not init. Returns the parent's pid, for the
    agent's watchdog (``VehicleAgent(exit_with_parent=True, parent_pid=...)``), which
    notices a new parent everywhere, also when the parent died while this process was
    still starting (before the kernel was asked; an orphan may be adopted by a subreaper
    rather than init)."""
    if signal.getsignal(signal.SIGTERM) is signal.SIG_IGN:  # inherited: the agent must die
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - no usable libc
            pass
    if parent == 1 or (expected is not None and parent != expected):
        raise SystemExit(0)  # the parent is already gone
    return parent


def _endpoints(values: tuple[str, ...]) -> tuple[str, ...] | None:
    return tuple(values) if values else None


FLEET_OPTION = click.option(
    "--fleet",
    "fleet_file",
    required=True,
    type=click.Path(dir_okay=False),
    help="The fleet file (YAML, docs/fleet.md).",
)
CONNECT_OPTION = click.option(
    "--connect",
    multiple=True,
    metavar="ENDPOINT",
    help="Zenoh endpoint to connect to (repeatable; default: the fleet's zenoh.connect).",
)


def _contract_controller(fleet: Any, vehicle: str, team_mode: str | None) -> Any:
    """The vehicle's contract controller when its team runs in contracts mode (asked,
    or the default for a large team), else None."""
    from playcall.fleet.contractrun import contract_controllers, fleet_team_mode

    if not any(vehicle in c.vehicles for c in fleet.constraints):
        if team_mode is not None and not fleet.constraints:
            fleet_team_mode(fleet, team_mode)  # the error: no team constraints
        return None
    mode, _why, product = fleet_team_mode(fleet, team_mode)
    if mode != "contracts":
        return None
    return contract_controllers(fleet, product)[1].get(vehicle)


@click.command("vehicle")
@click.option("--id", "vehicle_id", required=True, help="The vehicle's ID in the fleet file.")
@FLEET_OPTION
@click.option(
    "--simulate/--no-simulate",
    default=False,
    show_default=True,
    help="Simulate the vehicle's body (continuous simulator) instead of reading its "
    "sensors from its sensors key.",
)
@click.option(
    "--controller",
    type=click.Path(dir_okay=False),
    help="The controller file (default: the fleet's, else synthesized from the playbook).",
)
@CONNECT_OPTION
@click.option("--listen", multiple=True, metavar="ENDPOINT", help="Also listen on ENDPOINT.")
@click.option("--log", "log_file", type=click.Path(dir_okay=False), help="Mission log (SQLite).")
@click.option("--duration", type=float, help="Stop after this many seconds.")
@click.option("--rate", type=float, help="State messages per second (default: the fleet's).")
@click.option(
    "--no-log-feed", is_flag=True, help="Do not publish log records on playcall/<fleet>/log."
)
@click.option(
    "--exit-with-parent",
    is_flag=True,
    help="Stop when the process that started this agent ends (a fleet runner passes it): "
    "the parent-death signal on Linux, a watchdog on the parent elsewhere.",
)
@click.option(
    "--parent-pid",
    type=click.IntRange(min=1),
    help="With --exit-with-parent: the pid of that process (a fleet runner passes its own), "
    "so that an agent whose parent died while it was still starting stops too.",
)
@TEAM_MODE_OPTION
def vehicle_command(
    vehicle_id: str,
    fleet_file: str,
    simulate: bool,
    controller: str | None,
    connect: tuple[str, ...],
    listen: tuple[str, ...],
    log_file: str | None,
    duration: float | None,
    rate: float | None,
    no_log_feed: bool,
    exit_with_parent: bool,
    parent_pid: int | None,
    team_mode: str | None = None,
) -> None:
    """Run the agent of vehicle ID: its controller on the fleet's Zenoh bus.

    It refuses a controller whose `vehicles` do not list ID. Stop it with Ctrl-C or
    SIGTERM (it cancels its tasks and leaves); a killed agent is reported lost, and
    started again it resumes from the controller's initial state. A vehicle of a team
    in contracts mode runs its contract controller and takes part in its token rings
    (docs/team.md); it cannot be restarted into a running mission.
    """
    from playcall.controller.symbolic import describe
    from playcall.fleet.agent import VehicleAgent, load_vehicle_controller
    from playcall.fleet.loader import load_fleet
    from playcall.fleet.missionlog import MissionLog
    from playcall.fleet.zenohbus import ZenohBus

    parent = _die_with_parent(parent_pid) if exit_with_parent else None
    fleet = load_fleet(fleet_file)
    key = fleet.key()
    _refuse_a_second_agent(fleet, vehicle_id, _endpoints(connect))
    machine = _contract_controller(fleet, vehicle_id, team_mode) if controller is None else None
    if machine is None:
        machine = load_vehicle_controller(fleet, vehicle_id, controller)
    log = MissionLog(log_file, synchronous=fleet.log.synchronous) if log_file else None
    settings = fleet.zenoh
    listening: Sequence[str] | None = _endpoints(listen)
    if dict(machine.spec.options).get("team") == "contracts":
        # contracts mode: the vehicles pass tokens to each other directly
        from playcall.fleet.zenohbus import mesh

        settings, listening = mesh(settings, "vehicle", listening)
    bus = ZenohBus.open(settings, "vehicle", connect=_endpoints(connect), listen=listening)
    try:
        agent = VehicleAgent(
            fleet,
            vehicle_id,
            machine,
            bus,
            key=key,
            log=log,
            simulate=simulate,
            state_rate=rate,
            publish_log=not no_log_feed,
            exit_with_parent=exit_with_parent,
            parent_pid=parent,
        )

        def stop(signum: int, frame: Any) -> None:
            del signum, frame
            agent.request_stop()
            _exit_soon()

        signal.signal(signal.SIGTERM, stop)
        signal.signal(signal.SIGINT, stop)
        agent.start()
        click.echo(
            f"vehicle {vehicle_id} of fleet {fleet.name}: up (boot {agent.boot}, "
            f"controller {machine.name}, {describe(machine)}"
            f"{', simulated' if simulate else ''})",
            err=True,
        )
        try:
            agent.run(duration)
        finally:
            if agent.parent_gone:
                _exit_soon()
            agent.stop()
    finally:
        bus.close()
        if log is not None:
            log.close()
    click.echo(f"vehicle {vehicle_id}: stopped", err=True)


@click.command("call")
@click.argument("play", required=False)
@FLEET_OPTION
@click.option("--vehicle", help="Call the play on this vehicle.")
@click.option("--team", help="Call the play on every vehicle of this team.")
@click.option("--cancel", is_flag=True, help="Cancel the current play (no PLAY).")
@click.option(
    "--wait",
    type=float,
    default=3.0,
    show_default=True,
    help="Seconds to wait for every vehicle to acknowledge (0: do not wait).",
)
@click.option(
    "--operator",
    "operator_name",
    metavar="NAME",
    help="Call as this operator of the fleet file's `operators:`, signed with its key "
    "(default: the only one listed; without `operators:`, the fleet key).",
)
@CONNECT_OPTION
def call_command(
    play: str | None,
    fleet_file: str,
    vehicle: str | None,
    team: str | None,
    cancel: bool,
    wait: float,
    operator_name: str | None,
    connect: tuple[str, ...],
) -> None:
    """Call PLAY on a vehicle or a team, signed with the operator's key (the fleet
    file's `operators:`, else the fleet's operator key).

    The call is sent again until every vehicle acknowledges it (vehicles apply a call
    once) or --wait seconds pass. Exit code 0 when every vehicle acknowledged, 1 when
    some did not.
    """
    from playcall.fleet.loader import load_fleet
    from playcall.fleet.model import FleetError
    from playcall.fleet.operator import FleetMonitor, Operator
    from playcall.fleet.zenohbus import ZenohBus

    if (vehicle is None) == (team is None):
        raise click.UsageError("give exactly one of --vehicle and --team")
    if cancel == (play is not None):
        raise click.UsageError("give a PLAY, or --cancel")
    fleet = load_fleet(fleet_file)
    key = fleet.key()
    if operator_name is None and len(fleet.operator_names) > 1:
        raise click.UsageError(
            f"say who calls: --operator NAME, one of {', '.join(fleet.operator_names)}"
        )
    operator_name = operator_name or fleet.default_operator
    operator_key = fleet.operator_key(operator_name, key)
    members = (vehicle,) if vehicle is not None else fleet.team(team or "")
    if vehicle is not None:
        fleet.vehicle(vehicle)
    for member in members:
        playbook = fleet.playbook_of(member)
        if play is not None and playbook is not None and play not in playbook.commands:
            raise FleetError(
                f"{member}'s playbook {playbook.name} has no play {play}; its plays are "
                f"{', '.join(playbook.commands)}"
            )
    bus = ZenohBus.open(fleet.zenoh, "tool", connect=_endpoints(connect))
    try:
        monitor = FleetMonitor(fleet, bus, key=key).start()
        operator = Operator(fleet, bus, key=operator_key, name=operator_name)
        call = operator.make_call(play, vehicle=vehicle, team=team)
        operator.send(call)
        acked = monitor.acknowledged(call, members)
        deadline = time.monotonic() + wait
        resend = time.monotonic() + 0.3
        while wait > 0 and not all(acked.values()) and time.monotonic() < deadline:
            monitor.wait_until(
                lambda m: all(m.acknowledged(call, members).values()),
                min(0.1, max(0.0, deadline - time.monotonic())),
            )
            acked = monitor.acknowledged(call, members)
            if time.monotonic() >= resend and not all(acked.values()):
                operator.send(call)
                resend = time.monotonic() + 0.3
        what = play if play is not None else "(cancel)"
        click.echo(f"call {call.call_id}: {what} -> {vehicle or 'team ' + str(team)}")
        if wait <= 0:
            return
        missing = []
        for member in members:
            status = monitor.status(member)
            if acked.get(member):
                state = status.state or {}
                click.echo(
                    f"  {member}: accepted; play {state.get('play') or '-'}, region "
                    f"{state.get('region') or '-'}, behaviors "
                    f"{','.join(state.get('behaviors', [])) or '-'}"
                )
            else:
                missing.append(member)
                click.echo(f"  {member}: no acknowledgement within {wait:g} s")
        monitor.close()
    finally:
        bus.close()
    if missing:
        sys.exit(1)


@click.command("status")
@FLEET_OPTION
@click.option("--watch", is_flag=True, help="Keep the table up to date until Ctrl-C.")
@click.option("--interval", type=float, default=0.5, show_default=True, help="Refresh period.")
@click.option("--duration", type=float, help="With --watch: stop after this many seconds.")
@format_option(
    "table: one row per vehicle; json: one object per vehicle.",
    choices=(
        "table",
        "json",
    ),
)
@click.option(
    "--timeout", type=float, default=1.5, show_default=True, help="Seconds to wait for answers."
)
@click.option(
    "--record",
    "record_file",
    type=click.Path(dir_okay=False),
    help="Record the vehicles' log feed and the links' events into this mission log.",
)
@click.option(
    "--serve",
    is_flag=True,
    help="Be the fleet's hub: a Zenoh peer listening on zenoh.listen, which vehicles "
    "connect to and routes for `playcall call` (when no `playcall fleet --zenoh` runs).",
)
@CONNECT_OPTION
def status_command(
    fleet_file: str,
    watch: bool,
    interval: float,
    duration: float | None,
    fmt: str,
    timeout: float,
    record_file: str | None,
    serve: bool,
    connect: tuple[str, ...],
) -> None:
    """Show the fleet: every vehicle's link, play, region, behaviors and sensors.

    Exit code 0 when every vehicle is up, 1 when some is lost or was not seen.
    """
    from playcall.fleet.loader import load_fleet
    from playcall.fleet.missionlog import MissionLog
    from playcall.fleet.operator import FleetMonitor, render_table, status_json
    from playcall.fleet.zenohbus import ZenohBus

    fleet = load_fleet(fleet_file)
    key = fleet.key()
    log = MissionLog(record_file, synchronous=fleet.log.synchronous) if record_file else None
    if serve:
        bus = ZenohBus.open(fleet.zenoh, "operator", connect=_endpoints(connect))
    else:
        bus = ZenohBus.open(fleet.zenoh, "tool", connect=_endpoints(connect))
    try:
        monitor = FleetMonitor(fleet, bus, key=key, log=log, record_feed=log is not None)
        monitor.start()
        if serve:  # the hub is ready: vehicles started from now on are heard from their boot
            recording = f"; recording the log feed in {record_file}" if record_file else ""
            click.echo(
                f"status: serving fleet {fleet.name} on "
                f"{', '.join(fleet.zenoh.listen) or 'the default endpoint'}{recording}",
                err=True,
            )
            sys.stderr.flush()
        monitor.refresh(timeout=timeout)
        monitor.wait_until(
            lambda m: all(s.state is not None and s.alive for s in m.snapshot()), timeout
        )

        def show() -> None:
            statuses = monitor.snapshot()
            if fmt == "json":
                click.echo(json.dumps(status_json(statuses), sort_keys=True))
            else:
                title = f"fleet {fleet.name} ({time.strftime('%H:%M:%S')})"
                if watch and sys.stdout.isatty():
                    click.echo("\x1b[2J\x1b[H", nl=False)
                click.echo(render_table(statuses, title=title, roles=fleet.world.roles), nl=False)

        show()
        if watch:
            end = None if duration is None else time.monotonic() + duration
            try:
                while end is None or time.monotonic() < end:
                    time.sleep(interval if end is None else min(interval, end - time.monotonic()))
                    show()
            except KeyboardInterrupt:
                pass
        statuses = monitor.snapshot()
        monitor.close()
    finally:
        bus.close()
        if log is not None:
            log.close()
    if not all(s.alive for s in statuses):
        sys.exit(1)


@click.command("fleet")
@click.argument("fleet_file", type=click.Path(dir_okay=False))
@click.option(
    "--embedded/--zenoh",
    default=True,
    show_default=True,
    help="--embedded: every vehicle in this process on an in-process bus (no Zenoh); "
    "--zenoh: one process per vehicle over Zenoh, this process the operator.",
)
@click.option("--duration", type=float, help="Stop after this many seconds (default: Ctrl-C).")
@click.option(
    "--log",
    "log_file",
    type=click.Path(dir_okay=False),
    help="Mission log (SQLite; default: <fleet>-mission.db here).",
)
@click.option(
    "--status-every",
    type=float,
    default=2.0,
    show_default=True,
    help="Seconds between two status tables on the terminal.",
)
@click.option("--listen", multiple=True, metavar="ENDPOINT", help="--zenoh: listen here.")
@click.option(
    "--time-scale",
    type=float,
    default=1.0,
    show_default=True,
    help="--embedded: simulated seconds per wall-clock second (up to 50); the script's "
    "times are mission seconds. The simulation is unchanged, only faster.",
)
@click.option(
    "--workdir",
    type=click.Path(file_okay=False),
    help="--zenoh: directory for the controllers and the agents' stderr (default: temp).",
)
@click.option(
    "--foxglove",
    "foxglove_port",
    type=click.IntRange(0, 65535),
    is_flag=False,
    flag_value=8765,
    default=None,
    metavar="[PORT]",
    help="Serve the fleet live to Foxglove on ws://127.0.0.1:PORT (default 8765; 0: any "
    "free port): map, vehicles, plays, behaviors, sensors, alerts (docs/ros2.md; needs "
    "playcall[ros2]).",
)
@click.option(
    "--ros2",
    is_flag=True,
    help="Also publish every vehicle's state on the ROS 2 topic /<vehicle>/playcall/state "
    "and take signed calls on /<vehicle>/playcall/call, over DDS on loopback "
    "(docs/ros2.md; needs playcall[ros2]).",
)
@TEAM_MODE_OPTION
def fleet_command(
    fleet_file: str,
    embedded: bool,
    duration: float | None,
    log_file: str | None,
    status_every: float,
    listen: tuple[str, ...],
    workdir: str | None,
    foxglove_port: int | None = None,
    ros2: bool = False,
    time_scale: float = 1.0,
    team_mode: str | None = None,
) -> None:
    """Run the whole simulated fleet of FLEET_FILE on this machine.

    Plays the fleet file's `script` of calls; other terminals can call plays and watch
    with `playcall call` and `playcall status` when it runs with --zenoh. With team
    `constraints:` the team's coordinator runs here too (docs/team.md), or, with
    `--team contracts`, every vehicle runs its own contract controller and passes
    tokens to its neighbours: the status shows who holds each shared region and whether
    each covered region is covered, and every team alert is printed as it happens.
    """
    from playcall.errors import plural
    from playcall.fleet.loader import load_fleet
    from playcall.fleet.operator import render_table
    from playcall.fleet.runner import EmbeddedFleet, ProcessFleet
    from playcall.fleet.teamrun import render_team

    fleet = load_fleet(fleet_file)
    if time_scale != 1.0 and not embedded:
        raise click.UsageError("--time-scale runs the embedded fleet only (not --zenoh)")
    key = fleet.key()
    log_path = Path(log_file) if log_file else Path(f"{fleet.name}-mission.db")
    runner: EmbeddedFleet | ProcessFleet
    scratch: tempfile.TemporaryDirectory[str] | None = None
    if embedded:
        runner = EmbeddedFleet(
            fleet, key=key, log_path=log_path, time_scale=time_scale, team_mode=team_mode
        )
    else:
        if workdir is None:
            scratch = tempfile.TemporaryDirectory(prefix="playcall-fleet-")
            workdir = scratch.name
        runner = ProcessFleet(
            fleet,
            workdir=workdir,
            key=key,
            log_path=log_path,
            listen=_endpoints(listen),
            team_mode=team_mode,
        )
    mode = "embedded" if embedded else f"zenoh, listening on {', '.join(runner_listen(runner))}"
    count = plural(len(fleet.vehicles), "vehicle")
    click.echo(f"fleet {fleet.name}: {count} ({mode}); log {log_path}")
    team = runner.team
    if team is not None:
        constraints = plural(len(team.constraints), "team constraint")
        if runner.team_mode == "contracts":
            click.echo(
                f"team contracts ({runner.plan.why}): {', '.join(team.vehicles)} each run "
                f"their own contract controller for {constraints} and pass tokens over "
                "the bus"
            )
        else:
            click.echo(
                f"team coordinator: the joint controller of {', '.join(team.vehicles)} "
                f"({constraints}) directs them"
            )
    alerts_shown = 0
    interrupted = False
    views = None
    try:
        if foxglove_port is not None or ros2:
            from playcall.ros2.views import open_views

            views = open_views(runner, foxglove_port=foxglove_port, ros2=ros2)
            for line in views.lines:
                click.echo(line)
        runner.start()
        begin = time.monotonic()
        next_status = begin + status_every
        while duration is None or time.monotonic() - begin < duration:
            for call in runner.step_script():
                target = call.vehicle or f"team {call.team}"
                mission = runner.script.mission_time or 0.0
                click.echo(f"[{mission:6.1f}s] call {call.play} -> {target}")
            if team is not None:
                for alert in team.alerts:
                    if alert["id"] < alerts_shown:
                        continue
                    alerts_shown = alert["id"] + 1
                    mission = runner.script.mission_time or 0.0
                    level = "TEAM ALERT" if alert["level"] == "danger" else "team"
                    click.echo(f"[{mission:6.1f}s] {level}: {alert['message']}")
            time.sleep(0.05)
            if time.monotonic() >= next_status:
                next_status += status_every
                elapsed = time.monotonic() - begin
                title = f"[{elapsed:6.1f}s]"
                table = render_table(
                    runner.monitor.snapshot(), title=title, roles=fleet.world.roles
                )
                click.echo(table, nl=False)
                if team is not None:
                    click.echo(render_team(team.status()), nl=False)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        statuses = runner.monitor.snapshot()
        final_team = team.status() if team is not None else None
        if views is not None:
            views.close()
        runner.close()
        if scratch is not None:
            scratch.cleanup()
    click.echo(render_table(statuses, title="final", roles=fleet.world.roles), nl=False)
    if final_team is not None:
        click.echo(render_team(final_team), nl=False)
    click.echo(f"mission log: {log_path} (check it with `playcall replay {log_path}`)")
    if interrupted:
        click.echo("interrupted", err=True)


def runner_listen(runner: Any) -> tuple[str, ...]:
    return tuple(getattr(runner, "listen", ()))


@click.command("replay")
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@format_option("text: one line per mission; json: every mission's comparison.")
@click.option(
    "--mcap",
    "mcap_file",
    type=click.Path(dir_okay=False),
    help="Also write every record to this MCAP file (playcall_msgs types, else JSON; "
    "docs/ros2.md; needs playcall[ros2]).",
)
@click.option(
    "--rosbag2",
    "rosbag2_dir",
    type=click.Path(file_okay=False),
    help="Also write every record to this new rosbag2 directory (needs playcall[ros2]).",
)
def replay_command(
    logs: tuple[str, ...], fmt: str, mcap_file: str | None = None, rosbag2_dir: str | None = None
) -> None:
    """Re-run the missions of the LOGS (feeding the logged inputs to fresh executors of
    the logged controllers) and check that they reproduce the same transitions.

    Exit code 0 when they do, 1 with the first divergence.
    """
    from playcall.fleet.missionlog import replay

    if mcap_file is not None or rosbag2_dir is not None:
        from playcall.ros2.mcap_export import export_mcap, export_rosbag2

        if mcap_file is not None:
            done = export_mcap(logs, mcap_file)
            click.echo(done.summary("MCAP"), err=fmt == "json")
        if rosbag2_dir is not None:
            done = export_rosbag2(logs, rosbag2_dir)
            click.echo(done.summary("rosbag2"), err=fmt == "json")
    result = replay([Path(p) for p in logs])
    if fmt == "json":
        divergence = result.divergence
        click.echo(
            json.dumps(
                {
                    "ok": result.ok,
                    "boots": result.boots,
                    "transitions": result.transitions,
                    "vehicles": list(result.vehicles),
                    "records": result.records,
                    "divergence": None if divergence is None else divergence.describe(),
                },
                indent=1,
            )
        )
    else:
        click.echo(result.summary())
    if not result.ok:
        sys.exit(1)
