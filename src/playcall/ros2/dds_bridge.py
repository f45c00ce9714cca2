"""The fleet on ROS 2 topics over DDS (``playcall fleet --ros2``; docs/ros2.md).

:class:`DdsBridge` joins a running fleet's bus (embedded or Zenoh) and a DDS domain of
Eclipse Cyclone DDS, the ROS 2 default middleware, with ROS 2's topic and type names:

* every vehicle's state, on every message the vehicle publishes (each change, and the
  fleet's ``state_rate``), goes out on ``/<vehicle>/playcall/state`` as
  ``playcall_msgs/msg/State`` (DDS topic ``rt/uav_1/playcall/state``, the vehicle ID as
  a ROS name: ``uav-1`` → ``uav_1``); only states that carry the fleet key's MAC are
  passed on;
* play calls published on ``/<vehicle>/playcall/call`` as ``playcall_msgs/msg/Call``
  carry the operator's signature (``mac``, ``operator_name``) inside the message. The
  bridge checks it as a vehicle checks a call over Zenoh (the same functions of
  :mod:`playcall.fleet.messages`: the key of the operator it names, the fleet, the
  target) and passes only authenticated calls to the vehicle's call key, where the
  vehicle checks them again with everything else (fresh, never seen, in order, a play
  it has). A refused call is logged in the mission log as a ``rejected`` record of the
  bridge (``operator:ros2-…``, channel ``ros2``), at the bounded rate of
  :mod:`playcall.fleet.rejections`, and counted in :attr:`DdsBridge.rejected`.

**Loopback only.** The domain is configured by :func:`cyclone_config`, never by
``CYCLONEDDS_URI``: the loopback interface, multicast off, discovery by unicast to
localhost peers only. Cyclone binds its receiving sockets to the wildcard address
whatever the interface; on Linux the bridge pins each of them to the loopback device
(``SO_BINDTODEVICE lo``), so that no datagram from another interface reaches them, and
refuses to start when it cannot. The domain ID is ``ROS_DOMAIN_ID`` (0 when unset), as
for ROS 2 nodes.

QoS, compatible with ROS 2's defaults: states reliable, transient local (a subscriber
that joins late gets the last :data:`STATE_HISTORY` states), keep last
:data:`STATE_HISTORY`; calls reliable, volatile, keep last :data:`CALL_HISTORY`.
XCDR1 (plain CDR) both ways, as ROS 2 sends it.
"""

from __future__ import annotations

import os
import socket
import stat
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any

from playcall.errors import PlaycallError
from playcall.fleet.bus import Bus, Handle
from playcall.fleet.messages import (
    DEFAULT_OPERATOR,
    MAX_MESSAGE_BYTES,
    Keys,
    Rejected,
    claimed_sender,
    decode,
    encode,
    new_id,
    operator_of,
    parse_call,
    parse_state,
    verify,
)
from playcall.fleet.missionlog import MissionLog
from playcall.fleet.model import Fleet
from playcall.fleet.rejections import RejectionLog
from playcall.ros2 import require

if TYPE_CHECKING:
    from playcall.fleet.operator import FleetMonitor

LOOPBACK = "127.0.0.1"
MAX_AUTO_PARTICIPANT_INDEX = 31
"""DDS participants of one domain on this machine at most (ports of the domain's
participant indices 0..31); discovery asks each of them on localhost."""
STATE_HISTORY = 100
CALL_HISTORY = 100
MAX_DOMAIN_ID = 232
MAX_RAW = 512


class DdsBridgeError(PlaycallError):
    """The DDS bridge cannot start: a bad ``ROS_DOMAIN_ID``, a domain that Cyclone
    cannot create here (exit code 2)."""


def cyclone_config(domain_id: int | str = "any") -> str:
    """The Cyclone DDS configuration of the bridge (and of the ROS 2 nodes that talk to
    it, docs/ros2.md): loopback only, no multicast, unicast discovery of localhost."""
    return (
        "<CycloneDDS>"
        f'<Domain id="{domain_id}">'
        "<General>"
        f'<Interfaces><NetworkInterface address="{LOOPBACK}"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast>"
        "</General>"
        "<Discovery>"
        "<ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{MAX_AUTO_PARTICIPANT_INDEX}</MaxAutoParticipantIndex>"
        f'<Peers><Peer address="{LOOPBACK}"/></Peers>'
        "</Discovery>"
        "</Domain>"
        "</CycloneDDS>"
    )


def domain_id_from_env(environ: Mapping[str, str] | None = None) -> int:
    """``ROS_DOMAIN_ID`` (0 when unset or empty), as ROS 2 reads it."""
    text = (os.environ if environ is None else environ).get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    if not text.isdigit() or int(text) > MAX_DOMAIN_ID:
        raise DdsBridgeError(
            f"ROS_DOMAIN_ID is {text!r}: give a domain ID from 0 to {MAX_DOMAIN_ID} "
            "(the same as the ROS 2 nodes that talk to the fleet), or unset it for 0"
        )
    return int(text)


def ros_topic(vehicle: str, leaf: str) -> str:
    """The ROS 2 topic of a vehicle: ``/uav_1/playcall/state``."""
    from playcall.ros2.msgs import ros_name

    return f"/{ros_name(vehicle)}/playcall/{leaf}"


def ros_names(vehicles: Iterable[str]) -> dict[str, str]:
    """Each vehicle's ROS name (:func:`~playcall.ros2.msgs.ros_name`), by vehicle;
    :class:`DdsBridgeError` when two vehicles have one (their topics would be one)."""
    from playcall.ros2.msgs import ros_name

    out: dict[str, str] = {}
    owners: dict[str, str] = {}
    for vehicle in vehicles:
        name = ros_name(vehicle)
        other = owners.setdefault(name, vehicle)
        if other != vehicle:
            raise DdsBridgeError(
                f"vehicles {other} and {vehicle} have one ROS name, {name}, so one topic "
                f"/{name}/playcall/state: rename one of them in the fleet file for --ros2"
            )
        out[vehicle] = name
    return out


def dds_topic(topic: str) -> str:
    """The DDS topic name ROS 2 gives a topic: ``rt/uav_1/playcall/state``."""
    return "rt" + topic


# --- sockets --------------------------------------------------------------------------


def _socket_inodes() -> dict[int, int]:
    """This process's sockets: inode → file descriptor (Linux: /proc/self/fd)."""
    out: dict[int, int] = {}
    try:
        names = os.listdir("/proc/self/fd")
    except OSError:
        return out
    for name in names:
        try:
            fd = int(name)
            info = os.fstat(fd)
        except (ValueError, OSError):
            continue
        if stat.S_ISSOCK(info.st_mode):
            out[info.st_ino] = fd
    return out


def _pin_to_loopback(fds: list[int]) -> list[tuple[str, int]]:
    """Pin the UDP sockets among ``fds`` that are bound to the wildcard address to the
    loopback device; return their (address, port). :class:`DdsBridgeError` when the
    system refuses."""
    pinned: list[tuple[str, int]] = []
    for fd in fds:
        try:
            sock = socket.socket(fileno=os.dup(fd))
        except OSError:
            continue
        try:
            if sock.type != socket.SOCK_DGRAM or sock.family not in (
                socket.AF_INET,
                socket.AF_INET6,
            ):
                continue
            address, port = sock.getsockname()[:2]
            if address not in ("0.0.0.0", "::"):
                continue
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_BINDTODEVICE, b"lo")
            except OSError as error:
                raise DdsBridgeError(
                    f"cannot keep the DDS socket {address}:{port} on the loopback interface "
                    f"(SO_BINDTODEVICE: {error.strerror or error}); the bridge stays off "
                    "rather than listen on every interface"
                ) from None
            pinned.append((str(address), int(port)))
        finally:
            sock.close()
    return pinned


# --- the bridge -------------------------------------------------------------------------


class DdsBridge:
    """The fleet's ROS 2 topics (see the module docstring). :meth:`start` it before the
    vehicles, :meth:`close` it before the bus."""

    def __init__(
        self,
        fleet: Fleet,
        bus: Bus,
        monitor: FleetMonitor | None = None,
        *,
        key: bytes | None = None,
        log: MissionLog | None = None,
        domain_id: int | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        require("cyclonedds", "cyclonedds", "--ros2")
        require("cyclonedds_idl", "cyclonedds-idl", "--ros2")
        self.fleet = fleet
        self.bus = bus
        self.key = key if key is not None else fleet.key()
        self.operator_keys = fleet.operator_keys(self.key)
        self.log = log if log is not None else getattr(monitor, "log", None)
        self.domain_id = domain_id_from_env() if domain_id is None else domain_id
        if not 0 <= self.domain_id <= MAX_DOMAIN_ID:
            raise DdsBridgeError(f"DDS domain {self.domain_id} is not in 0..{MAX_DOMAIN_ID}")
        self.clock = clock
        self.keys = Keys(fleet.name)
        self.ident = new_id("ros2-")
        self.source = f"operator:{self.ident}"
        ros_names(fleet.vehicle_ids)
        self.published: dict[str, int] = {}
        self.forwarded: dict[str, int] = {}
        self.rejected: dict[str, int] = {}
        self.pinned: list[tuple[str, int]] = []
        self.rejections = RejectionLog(self._write_rejected)
        self._lock = threading.Lock()
        self._handles: list[Handle] = []
        self._writers: dict[str, Any] = {}
        self._readers: dict[Any, str] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._domain: Any = None
        self._participant: Any = None
        self._waitset: Any = None
        self._started = False

    # --- life cycle ---------------------------------------------------------------

    def start(self) -> DdsBridge:
        from cyclonedds.core import (
            DDSException,
            InstanceState,
            ReadCondition,
            SampleState,
            ViewState,
            WaitSet,
        )
        from cyclonedds.domain import Domain, DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        from playcall.ros2 import msgs

        # the playcall_msgs types are cyclonedds-idl's IdlStruct, which cyclonedds takes
        # at run time (both have __idl__) but its annotations do not name
        state_type: Any = msgs.State
        call_type: Any = msgs.Call
        before = _socket_inodes()
        try:
            self._domain = Domain(self.domain_id, cyclone_config())
            self._participant = DomainParticipant(self.domain_id)
        except DDSException as error:
            self._delete()
            raise DdsBridgeError(
                f"cannot join DDS domain {self.domain_id} on the loopback interface: {error}. "
                f"Is another DDS domain {self.domain_id} of this process open, or are "
                f"{MAX_AUTO_PARTICIPANT_INDEX + 1} DDS participants of the domain running on "
                "this machine? Set ROS_DOMAIN_ID to another domain"
            ) from None
        if sys.platform.startswith("linux"):
            fresh = [fd for inode, fd in _socket_inodes().items() if inode not in before]
            try:
                self.pinned = _pin_to_loopback(fresh)
            except DdsBridgeError:
                self._delete()
                raise
        participant = self._participant
        state_qos, call_qos = self._qos()
        state_topics: dict[str, Any] = {}
        for vehicle in self.fleet.vehicle_ids:
            name = dds_topic(ros_topic(vehicle, "state"))
            topic = Topic(participant, name, state_type, qos=state_qos)
            state_topics[vehicle] = topic
            self._writers[vehicle] = DataWriter(participant, topic, qos=state_qos)
        self._waitset = WaitSet(participant)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        self._conditions = []
        for vehicle in self.fleet.vehicle_ids:
            name = dds_topic(ros_topic(vehicle, "call"))
            topic = Topic(participant, name, call_type, qos=call_qos)
            reader = DataReader(participant, topic, qos=call_qos)
            self._readers[reader] = vehicle
            condition = ReadCondition(reader, mask)
            self._conditions.append(condition)
            self._waitset.attach(condition)
        self._topics = state_topics
        self._handles.append(self.bus.subscribe(self.keys.all_states, self._on_state))
        self._thread = threading.Thread(target=self._take_calls, name="ros2-calls", daemon=True)
        self._thread.start()
        self._started = True
        return self

    def _qos(self) -> tuple[Any, Any]:
        from cyclonedds.core import Policy, Qos
        from cyclonedds.util import duration

        xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
        reliable = Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
        state = Qos(
            reliable,
            Policy.Durability.TransientLocal,
            Policy.History.KeepLast(STATE_HISTORY),
            xcdr1,
        )
        call = Qos(
            reliable,
            Policy.Durability.Volatile,
            Policy.History.KeepLast(CALL_HISTORY),
            xcdr1,
        )
        return state, call

    def describe(self) -> str:
        """One line for the terminal: where the topics are."""
        vehicles = self.fleet.vehicle_ids
        first = ros_topic(vehicles[0], "state") if vehicles else "/<vehicle>/playcall/state"
        pinned = (
            "receiving sockets pinned to lo"
            if sys.platform.startswith("linux")
            else "receiving sockets not pinned to lo: not Linux"
        )
        return (
            f"DDS domain {self.domain_id} on {LOOPBACK}, no multicast ({pinned}); "
            f"{first} ... and /<vehicle>/playcall/call for "
            f"{len(vehicles)} vehicle{'s' if len(vehicles) != 1 else ''} "
            f"(ros2 topic echo {first}; docs/ros2.md)"
        )

    def close(self) -> None:
        """Stop taking calls and publishing states; leave the DDS domain."""
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()
        self._stop.set()
        if self._waitset is not None:
            self._waitset.set_trigger(True)
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None
        self.rejections.flush()
        self._delete()

    def _delete(self) -> None:
        """Delete the DDS entities now (not when the garbage collector gets to them), so
        that the sockets close and the domain can be joined again."""
        with self._lock:
            self._writers.clear()
            self._readers.clear()
            self._conditions = []
            self._topics = {}
            for name in ("_waitset", "_participant", "_domain"):
                entity = getattr(self, name)
                setattr(self, name, None)
                if entity is not None:
                    entity.__del__()

    def __enter__(self) -> DdsBridge:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- states -------------------------------------------------------------------

    def _on_state(self, key: str, payload: bytes) -> None:
        """A bus callback: an authenticated state of a fleet vehicle goes to DDS."""
        from playcall.ros2.msgs import state_message

        try:
            data = decode(payload)
            verify(self.key, data)
            state = parse_state(data)
        except Rejected:
            return  # the monitor logs what is not a state of this fleet
        vehicle = self.keys.vehicle_of(key)
        if vehicle is None or vehicle != state["vehicle"] or state.get("fleet") != self.fleet.name:
            return
        try:
            message = state_message({k: v for k, v in state.items() if k != "mac"})
        except ValueError:
            self._count(self.published, "unconvertible")
            return
        with self._lock:
            writer = self._writers.get(vehicle)
            if writer is None:
                return
            writer.write(message)
        self._count(self.published, vehicle)

    # --- calls --------------------------------------------------------------------

    def _take_calls(self) -> None:
        from cyclonedds.util import duration

        from playcall.ros2.msgs import Call as call_type

        while not self._stop.is_set():
            self._waitset.wait(duration(milliseconds=250))
            if self._stop.is_set():
                break
            for reader, vehicle in list(self._readers.items()):
                for message in reader.take(N=CALL_HISTORY):
                    if isinstance(message, call_type):  # not an InvalidSample (a writer left)
                        self.on_call(vehicle, message)
            self.rejections.flush_due()

    def on_call(self, vehicle: str, message: Any) -> bool:
        """A ``playcall_msgs/msg/Call`` taken on ``vehicle``'s call topic: forwarded to
        the vehicle when its signature holds, else refused and logged. True when
        forwarded."""
        from playcall.ros2.msgs import call_json

        topic = ros_topic(vehicle, "call")
        data: dict[str, Any] | None = None
        try:
            try:
                data = call_json(message)
                payload = encode(data)
            except (ValueError, TypeError) as error:
                raise Rejected("malformed", str(error)) from None
            if len(payload) > MAX_MESSAGE_BYTES:
                raise Rejected("malformed", f"call of {len(payload)} bytes")
            self.check_call(vehicle, data)
        except Rejected as rejected:
            self._count(self.rejected, rejected.reason)
            raw = (
                repr(message)[:MAX_RAW]
                if data is None
                else encode(data)[:MAX_RAW].decode("utf-8", errors="replace")
            )
            self.rejections.add(
                claimed_sender(data),
                rejected.reason,
                {
                    "channel": "ros2",
                    "key": topic,
                    "vehicle": vehicle,
                    "detail": rejected.detail,
                    "message": raw,
                },
            )
            return False
        self.bus.publish(self.keys.call(vehicle), payload)
        self._count(self.forwarded, vehicle)
        return True

    def check_call(self, vehicle: str, data: Mapping[str, Any]) -> None:
        """Check a call for ``vehicle`` as the vehicle does over Zenoh (the MAC under the
        key of the operator it names; then its fields, fleet and target): :class:`Rejected`
        with the vehicle's reasons (docs/fleet.md)."""
        name = operator_of(data, DEFAULT_OPERATOR) or DEFAULT_OPERATOR
        key = self.operator_keys.get(name)
        if key is None:
            raise Rejected(
                "unknown-operator",
                f"{name!r} is not an operator of fleet {self.fleet.name} (operators: "
                f"{', '.join(self.operator_keys)})",
            )
        verify(key, data, whose=f"operator {name}'s key")
        call = parse_call(data)
        if call.fleet != self.fleet.name:
            raise Rejected("wrong-fleet", f"call for fleet {call.fleet!r}")
        if call.vehicle != vehicle:
            target = f"vehicle {call.vehicle}" if call.vehicle is not None else f"team {call.team}"
            raise Rejected(
                "wrong-target",
                f"call for {target} on {ros_topic(vehicle, 'call')} (publish a vehicle's "
                "calls on its own topic, one call per vehicle)",
            )

    # --- bookkeeping ----------------------------------------------------------------

    def _count(self, table: dict[str, int], name: str) -> None:
        with self._lock:
            table[name] = table.get(name, 0) + 1

    def _write_rejected(self, data: dict[str, Any]) -> None:
        if self.log is not None:
            vehicle = data.get("vehicle")
            self.log.write(
                self.source,
                self.ident,
                "rejected",
                data,
                vehicle=vehicle if isinstance(vehicle, str) else None,
            )


__all__ = [
    "CALL_HISTORY",
    "LOOPBACK",
    "STATE_HISTORY",
    "DdsBridge",
    "DdsBridgeError",
    "cyclone_config",
    "dds_topic",
    "domain_id_from_env",
    "ros_names",
    "ros_topic",
]
