"""playcall's ROS 2 message types: one definition for DDS, MCAP and rosbag2.

The types are the ``.msg`` files of the ``playcall_msgs`` ROS 2 package at the root of
the repository (``playcall_msgs/msg/*.msg``, built by any ROS 2 workspace);
:data:`MSG_DEFINITIONS` holds the same text for an installed playcall (a test keeps the
two identical), and the classes below are the same definitions for Python through
cyclonedds-idl (a test checks them field by field against the ``.msg`` files). Their
CDR serialization (:func:`serialize`) is what goes on DDS and into MCAP and rosbag2
files; ROS 2 names them ``playcall_msgs/msg/State`` (DDS: ``playcall_msgs::msg::dds_::State_``).

The conversions here are exact: a mission-log record becomes a message
(:func:`record_to_message`) and comes back equal (:func:`message_to_record`); what a
type does not cover travels in its ``extra_json`` field, and a record that does not fit
its type at all is not converted (``None``), so that the exporter can write it as JSON.

ROS 2 names allow letters, digits and single underscores only, so a vehicle ID becomes a
ROS name (:func:`ros_name`: ``uav-1`` → ``uav_1``) in topic names.

Why one module of this size: one table of message types with their CDR conversions;
splitting it would separate each type from its conversion.
"""

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from cyclonedds_idl import IdlStruct
from cyclonedds_idl.annotations import final
from cyclonedds_idl.types import float64, int64, sequence

from playcall.fleet.missionlog import Record

PACKAGE = "playcall_msgs"

MSG_DEFINITIONS: dict[str, str] = {
    "Origin": """\
# Which mission-log record a message is (playcall replay --mcap / --rosbag2).
# On live topics: seq is -1 and the other fields are empty.
string source          # who wrote the record: a vehicle ID, or operator:<id>
string boot            # one per start of the writer
int64 seq              # 0, 1, 2 ... per (source, boot); -1: not a log record
int64 ts_ms            # the writer's wall clock, ms since the Unix epoch
string kind            # the record's kind: state, call, call-sent, reset, transition
string vehicle         # the vehicle concerned ("": none)
bool has_step          # whether the record has an executor step
int64 step
bool has_sim_time      # whether the record has a simulated time
float64 sim_time
""",
    "State": """\
# A vehicle's state: playcall's `state` message (docs/fleet.md, "Messages").
# Published on /<vehicle>/playcall/state on every change and at the fleet's state_rate.
Origin origin
string fleet
string vehicle         # the playcall vehicle ID (uav-1; the topic uses the ROS name uav_1)
string boot            # one per start of the vehicle's agent
int64 seq              # counts the vehicle's messages in this boot
int64 ts_ms            # the vehicle's wall clock, ms since the Unix epoch
string reason          # start, change, periodic
int64 step             # the controller's step
int64 fsa_state        # the controller state; -1 while the safe fallback runs
bool fallback          # the executor runs its safe fallback
string play            # the play being executed ("": none)
string region          # the controller's region output ("": none)
string[] behaviors     # the behaviors running
string[] sensor_names  # the sensors (controller inputs) and their values
bool[] sensor_values
string[] events        # the executor's events of the last step
string last_call       # the ID of the last accepted call ("": none)
string physical_region # the region the vehicle is in ("": unknown)
bool simulated         # the vehicle's body is simulated (then the next fields are set)
float64 sim_time       # simulated seconds
float64 x              # position in map units
float64 y
float64 fuel
float64 storage
string extra_json      # fields this type does not cover, as a JSON object ("{}": none)
""",
    "Call": """\
# A play call, signed by its operator (docs/fleet.md, "Messages" and "Security model").
# Publish it on /<vehicle>/playcall/call. The vehicle checks mac, the HMAC-SHA256 (hex)
# of the call's canonical JSON under the key of operator_name, exactly as over Zenoh:
# a forged, stale or replayed call is refused and logged.
Origin origin
string fleet
string call_id
string sender          # the sending station's ID
int64 seq              # counts the sender's messages
int64 ts_ms            # the sender's wall clock, ms since the Unix epoch
string nonce
string target_vehicle  # exactly one of target_vehicle and target_team is set
string target_team
bool cancel            # true: cancel the play (play must be "")
string play
string operator_name   # the operator whose key signs the call (`operator` in JSON)
string mac
string extra_json      # further signed fields, as a JSON object ("{}": none)
""",
    "Step": """\
# One step of a vehicle's controller: a `reset` or `transition` record of the mission log.
Origin origin
int64 step
float64 time           # simulated seconds
string reason          # reset, call, sensors, arrival, settle
string[] input_names   # the inputs the environment gave ...
int64[] input_values
int64 state            # the controller state reached; -1: the safe fallback
string[] value_names   # ... and the value of every variable after the step
int64[] value_values
string play            # "": no play
string region          # "": none
string[] behaviors
string[] event_kinds   # the executor's events, with their descriptions
string[] event_descriptions
string extra_json      # fields this type does not cover, as a JSON object ("{}": none)
""",
}
"""The ``.msg`` text of every type, by name (the same as ``playcall_msgs/msg/<name>.msg``)."""

DEPENDENCIES: dict[str, tuple[str, ...]] = {
    "Origin": (),
    "State": ("Origin",),
    "Call": ("Origin",),
    "Step": ("Origin",),
}


def ros_type(name: str) -> str:
    """The ROS 2 type name: ``playcall_msgs/msg/State``."""
    return f"{PACKAGE}/msg/{name}"


def dds_type(name: str) -> str:
    """The DDS type name ROS 2 uses: ``playcall_msgs::msg::dds_::State_``."""
    return f"{PACKAGE}::msg::dds_::{name}_"


def schema_text(name: str) -> str:
    """The ``ros2msg`` schema of a type for MCAP: its ``.msg`` text, then each type it
    uses after a line of ``=`` and ``MSG: playcall_msgs/<type>`` (the concatenated form
    rosbag2 writes)."""
    parts = [MSG_DEFINITIONS[name].rstrip("\n")]
    for dependency in DEPENDENCIES[name]:
        parts.append("=" * 80 + f"\nMSG: {PACKAGE}/{dependency}\n" + MSG_DEFINITIONS[dependency])
    return "\n".join(part.rstrip("\n") for part in parts) + "\n"


# --- the types ----------------------------------------------------------------------

# ROS sequences (string[], bool[], int64[]): cyclonedds-idl's annotations at run time,
# lists for the type checker
if TYPE_CHECKING:
    Strings = list[str]
    Bools = list[bool]
    Int64s = list[int]
else:
    Strings = sequence[str]
    Bools = sequence[bool]
    Int64s = sequence[int64]


@final
@dataclass
class Origin(IdlStruct, typename=dds_type("Origin")):
    """Which mission-log record a message is (``seq`` -1: a live message)."""

    source: str = ""
    boot: str = ""
    seq: int64 = -1
    ts_ms: int64 = 0
    kind: str = ""
    vehicle: str = ""
    has_step: bool = False
    step: int64 = 0
    has_sim_time: bool = False
    sim_time: float64 = 0.0


@final
@dataclass
class State(IdlStruct, typename=dds_type("State")):
    """A vehicle's state message (docs/fleet.md)."""

    origin: Origin = field(default_factory=Origin)
    fleet: str = ""
    vehicle: str = ""
    boot: str = ""
    seq: int64 = 0
    ts_ms: int64 = 0
    reason: str = ""
    step: int64 = 0
    fsa_state: int64 = -1
    fallback: bool = False
    play: str = ""
    region: str = ""
    behaviors: Strings = field(default_factory=list)
    sensor_names: Strings = field(default_factory=list)
    sensor_values: Bools = field(default_factory=list)
    events: Strings = field(default_factory=list)
    last_call: str = ""
    physical_region: str = ""
    simulated: bool = False
    sim_time: float64 = 0.0
    x: float64 = 0.0
    y: float64 = 0.0
    fuel: float64 = 0.0
    storage: float64 = 0.0
    extra_json: str = "{}"


@final
@dataclass
class Call(IdlStruct, typename=dds_type("Call")):
    """A signed play call (docs/fleet.md)."""

    origin: Origin = field(default_factory=Origin)
    fleet: str = ""
    call_id: str = ""
    sender: str = ""
    seq: int64 = 0
    ts_ms: int64 = 0
    nonce: str = ""
    target_vehicle: str = ""
    target_team: str = ""
    cancel: bool = False
    play: str = ""
    operator_name: str = ""
    mac: str = ""
    extra_json: str = "{}"


@final
@dataclass
class Step(IdlStruct, typename=dds_type("Step")):
    """One controller step (a ``reset`` or ``transition`` record)."""

    origin: Origin = field(default_factory=Origin)
    step: int64 = 0
    time: float64 = 0.0
    reason: str = ""
    input_names: Strings = field(default_factory=list)
    input_values: Int64s = field(default_factory=list)
    state: int64 = -1
    value_names: Strings = field(default_factory=list)
    value_values: Int64s = field(default_factory=list)
    play: str = ""
    region: str = ""
    behaviors: Strings = field(default_factory=list)
    event_kinds: Strings = field(default_factory=list)
    event_descriptions: Strings = field(default_factory=list)
    extra_json: str = "{}"


Message = State | Call | Step | Origin
TYPES: dict[str, type[IdlStruct]] = {"Origin": Origin, "State": State, "Call": Call, "Step": Step}


def serialize(message: IdlStruct) -> bytes:
    """The message in CDR (little endian, with the 4-byte encapsulation header): what
    ROS 2 sends on DDS and rosbag2 and MCAP store."""
    return bytes(message.serialize())


def deserialize(name: str, data: bytes) -> Any:
    """A message of type ``name`` from its CDR bytes."""
    return TYPES[name].deserialize(data)


# --- ROS names ----------------------------------------------------------------------

_NOT_ROS = re.compile(r"[^A-Za-z0-9_]+")


def ros_name(name: str) -> str:
    """``name`` as one token of a ROS 2 name: letters, digits and single underscores,
    not starting with a digit nor ending with an underscore (``uav-1`` → ``uav_1``)."""
    token = re.sub(r"_+", "_", _NOT_ROS.sub("_", name)).strip("_")
    if not token:
        token = "unnamed"
    if token[0].isdigit():
        token = "v" + token
    return token


# --- records <-> messages --------------------------------------------------------------


class _DoesNotFit(Exception):
    """A record whose data does not fit the message type (the exporter writes it as JSON)."""


def _int(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _DoesNotFit
    return value


def _float(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _DoesNotFit
    return float(value)


def _str(value: Any, *, null: bool = False) -> str:
    """A string field; with ``null``, None is the empty string (names are never empty)."""
    if value is None and null:
        return ""
    if not isinstance(value, str) or (null and value == ""):
        raise _DoesNotFit
    return value


def _names(value: Any) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise _DoesNotFit
    return list(value)


def _none_if_empty(value: str) -> str | None:
    return value or None


def origin_of(record: Record) -> Origin:
    return Origin(
        source=record.source,
        boot=record.boot,
        seq=record.seq,
        ts_ms=record.ts_ms,
        kind=record.kind,
        vehicle=record.vehicle or "",
        has_step=record.step is not None,
        step=record.step or 0,
        has_sim_time=record.sim_time is not None,
        sim_time=record.sim_time or 0.0,
    )


def _record_of(origin: Origin, data: dict[str, Any]) -> Record:
    return Record(
        ts_ms=origin.ts_ms,
        source=origin.source,
        boot=origin.boot,
        seq=origin.seq,
        kind=origin.kind,
        data=data,
        vehicle=origin.vehicle or None,
        step=origin.step if origin.has_step else None,
        sim_time=origin.sim_time if origin.has_sim_time else None,
    )


def _extra(data: Mapping[str, Any], known: tuple[str, ...], **more: Any) -> str:
    rest = {k: v for k, v in data.items() if k not in known}
    rest.update({k: v for k, v in more.items() if v})
    return json.dumps(rest, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _load_extra(text: str) -> dict[str, Any]:
    value = json.loads(text or "{}")
    if not isinstance(value, dict):
        raise ValueError("extra_json is not a JSON object")
    return value


STATE_KEYS = (
    "type", "fleet", "vehicle", "boot", "seq", "ts_ms", "reason", "step", "fsa_state",
    "fallback", "play", "region", "behaviors", "sensors", "events", "last_call",
    "physical_region", "sim",
)  # fmt: skip
SIM_KEYS = ("time", "position", "fuel", "storage")


def state_message(data: Mapping[str, Any], origin: Origin | None = None) -> State:
    """A state message (the JSON of docs/fleet.md, with or without ``mac``) as a
    :class:`State`; ``ValueError`` when it is not one."""
    try:
        return _state_message(data, origin or Origin())
    except _DoesNotFit:
        raise ValueError("not a playcall state message") from None


def _state_message(data: Mapping[str, Any], origin: Origin) -> State:
    if data.get("type") != "state" or not all(k in data for k in STATE_KEYS):
        raise _DoesNotFit
    sensors = data["sensors"]
    if not isinstance(sensors, dict) or not all(isinstance(v, bool) for v in sensors.values()):
        raise _DoesNotFit
    fsa = data["fsa_state"]
    if not isinstance(data["fallback"], bool):
        raise _DoesNotFit
    sim = data["sim"]
    sim_rest: dict[str, Any] = {}
    simulated = sim is not None
    time = x = y = fuel = storage = 0.0
    if simulated:
        if not isinstance(sim, dict) or not all(k in sim for k in SIM_KEYS):
            raise _DoesNotFit
        position = sim["position"]
        if not isinstance(position, list) or len(position) != 2:
            raise _DoesNotFit
        time, fuel, storage = _float(sim["time"]), _float(sim["fuel"]), _float(sim["storage"])
        x, y = _float(position[0]), _float(position[1])
        sim_rest = {k: v for k, v in sim.items() if k not in SIM_KEYS}
    return State(
        origin=origin,
        fleet=_str(data["fleet"]),
        vehicle=_str(data["vehicle"]),
        boot=_str(data["boot"]),
        seq=_int(data["seq"]),
        ts_ms=_int(data["ts_ms"]),
        reason=_str(data["reason"]),
        step=_int(data["step"]),
        fsa_state=-1 if fsa is None else _int(fsa),
        fallback=data["fallback"],
        play=_str(data["play"], null=True),
        region=_str(data["region"], null=True),
        behaviors=_names(data["behaviors"]),
        sensor_names=list(sensors),
        sensor_values=list(sensors.values()),
        events=_names(data["events"]),
        last_call=_str(data["last_call"], null=True),
        physical_region=_str(data["physical_region"], null=True),
        simulated=simulated,
        sim_time=time,
        x=x,
        y=y,
        fuel=fuel,
        storage=storage,
        extra_json=_extra(data, STATE_KEYS, sim=sim_rest),
    )


def state_json(message: State) -> dict[str, Any]:
    """The state message :func:`state_message` made ``message`` of (without ``mac``)."""
    extra = _load_extra(message.extra_json)
    sim_rest = extra.pop("sim", {})
    sim = None
    if message.simulated:
        sim = {
            "time": message.sim_time,
            "position": [message.x, message.y],
            "fuel": message.fuel,
            "storage": message.storage,
            **sim_rest,
        }
    return {
        "type": "state",
        "fleet": message.fleet,
        "vehicle": message.vehicle,
        "boot": message.boot,
        "seq": message.seq,
        "ts_ms": message.ts_ms,
        "reason": message.reason,
        "step": message.step,
        "fsa_state": None if message.fsa_state < 0 else message.fsa_state,
        "fallback": message.fallback,
        "play": _none_if_empty(message.play),
        "region": _none_if_empty(message.region),
        "behaviors": list(message.behaviors),
        "sensors": dict(zip(message.sensor_names, message.sensor_values, strict=True)),
        "events": list(message.events),
        "last_call": _none_if_empty(message.last_call),
        "physical_region": _none_if_empty(message.physical_region),
        "sim": sim,
        **extra,
    }


CALL_KEYS = (
    "type", "fleet", "call_id", "sender", "seq", "ts_ms", "nonce", "target", "play",
    "operator", "mac",
)  # fmt: skip


def call_message(data: Mapping[str, Any], origin: Origin | None = None) -> Call:
    """A call (the JSON of docs/fleet.md, signed or not) as a :class:`Call`;
    ``ValueError`` when it is not one."""
    try:
        return _call_message(data, origin or Origin())
    except _DoesNotFit:
        raise ValueError("not a playcall call message") from None


def _call_message(data: Mapping[str, Any], origin: Origin) -> Call:
    required = ("fleet", "call_id", "sender", "seq", "ts_ms", "nonce", "target", "play")
    if data.get("type") != "call" or not all(k in data for k in required):
        raise _DoesNotFit
    target = data["target"]
    if not isinstance(target, dict) or len(target) != 1 or not (set(target) <= {"vehicle", "team"}):
        raise _DoesNotFit
    play = data["play"]
    operator = data.get("operator")
    return Call(
        origin=origin,
        fleet=_str(data["fleet"]),
        call_id=_str(data["call_id"]),
        sender=_str(data["sender"]),
        seq=_int(data["seq"]),
        ts_ms=_int(data["ts_ms"]),
        nonce=_str(data["nonce"]),
        target_vehicle=_str(target["vehicle"]) if "vehicle" in target else "",
        target_team=_str(target["team"]) if "team" in target else "",
        cancel=play is None,
        play=_str(play, null=True),
        operator_name=_str(operator, null=True),
        mac=_str(data["mac"]) if "mac" in data else "",
        extra_json=_extra(data, CALL_KEYS),
    )


def call_json(message: Call) -> dict[str, Any]:
    """The call :func:`call_message` made ``message`` of: what the vehicle verifies
    (``mac`` included when the message has one). ``ValueError`` when the message is
    not a well-formed call (no target, or both; a play and ``cancel``)."""
    if bool(message.target_vehicle) == bool(message.target_team):
        raise ValueError("a call needs exactly one of target_vehicle and target_team")
    if message.cancel == bool(message.play):
        raise ValueError("a call has a play, or cancel true (and no play)")
    target = (
        {"vehicle": message.target_vehicle}
        if message.target_vehicle
        else {"team": message.target_team}
    )
    out: dict[str, Any] = {
        "type": "call",
        "fleet": message.fleet,
        "call_id": message.call_id,
        "sender": message.sender,
        "seq": message.seq,
        "ts_ms": message.ts_ms,
        "nonce": message.nonce,
        "target": target,
        "play": None if message.cancel else message.play,
    }
    if message.operator_name:
        out["operator"] = message.operator_name
    if message.mac:
        out["mac"] = message.mac
    out.update(_load_extra(message.extra_json))
    return out


STEP_KEYS = (
    "step", "time", "reason", "inputs", "state", "values", "play", "region", "behaviors",
    "events",
)  # fmt: skip


def _step_message(data: Mapping[str, Any], origin: Origin) -> Step:
    if not all(k in data for k in STEP_KEYS):
        raise _DoesNotFit
    inputs, values, events = data["inputs"], data["values"], data["events"]
    if not isinstance(inputs, dict) or not isinstance(values, dict):
        raise _DoesNotFit
    if not isinstance(events, list) or not all(
        isinstance(e, list) and len(e) == 2 and all(isinstance(p, str) for p in e) for e in events
    ):
        raise _DoesNotFit
    state = data["state"]
    return Step(
        origin=origin,
        step=_int(data["step"]),
        time=_float(data["time"]),
        reason=_str(data["reason"]),
        input_names=list(inputs),
        input_values=[_int(v) for v in inputs.values()],
        state=-1 if state is None else _int(state),
        value_names=list(values),
        value_values=[_int(v) for v in values.values()],
        play=_str(data["play"], null=True),
        region=_str(data["region"], null=True),
        behaviors=_names(data["behaviors"]),
        event_kinds=[e[0] for e in events],
        event_descriptions=[e[1] for e in events],
        extra_json=_extra(data, STEP_KEYS),
    )


def _step_json(message: Step) -> dict[str, Any]:
    return {
        "step": message.step,
        "time": message.time,
        "reason": message.reason,
        "inputs": dict(zip(message.input_names, message.input_values, strict=True)),
        "state": None if message.state < 0 else message.state,
        "values": dict(zip(message.value_names, message.value_values, strict=True)),
        "play": _none_if_empty(message.play),
        "region": _none_if_empty(message.region),
        "behaviors": list(message.behaviors),
        "events": [
            [k, d] for k, d in zip(message.event_kinds, message.event_descriptions, strict=True)
        ],
        **_load_extra(message.extra_json),
    }


RECORD_TYPES: dict[str, str] = {
    "state": "State",
    "call": "Call",
    "call-sent": "Call",
    "reset": "Step",
    "transition": "Step",
}
"""The message type of each record kind that has one (the others are JSON)."""


def record_to_message(record: Record) -> tuple[str, State | Call | Step] | None:
    """The record as a message (type name, message), or None when its kind has no type
    or its data does not fit the type exactly (so that nothing is lost: the caller
    writes it as JSON). Exact: :func:`message_to_record` gives ``record`` back."""
    name = RECORD_TYPES.get(record.kind)
    if name is None:
        return None
    origin = origin_of(record)
    message: State | Call | Step
    try:
        if name == "State":
            message = _state_message(record.data, origin)
        elif name == "Call":
            message = _call_message(record.data, origin)
        else:
            message = _step_message(record.data, origin)
    except (_DoesNotFit, KeyError, TypeError, ValueError):
        return None
    back = message_to_record(message)
    if back.to_json() != record.to_json():  # e.g. a null where the type has no null
        return None
    return name, message


def message_to_record(message: State | Call | Step) -> Record:
    """The mission-log record a message of :func:`record_to_message` is."""
    data: dict[str, Any]
    if isinstance(message, State):
        data = state_json(message)
    elif isinstance(message, Call):
        data = call_json(message)
    else:
        data = _step_json(message)
    return _record_of(message.origin, data)


__all__ = [
    "DEPENDENCIES",
    "MSG_DEFINITIONS",
    "PACKAGE",
    "RECORD_TYPES",
    "TYPES",
    "Call",
    "Origin",
    "State",
    "Step",
    "call_json",
    "call_message",
    "dds_type",
    "deserialize",
    "message_to_record",
    "origin_of",
    "record_to_message",
    "ros_name",
    "ros_type",
    "schema_text",
    "serialize",
    "state_json",
    "state_message",
]
