"""Mission logs as MCAP files and rosbag2 bags (``playcall replay LOG --mcap F --rosbag2 D``).

Every record of the logs (each (source, boot, seq) once, in commit order) becomes one
message, stamped with the record's time (``ts_ms``) and numbered with its ``seq``:

* ``state``, ``call``, ``call-sent``, ``reset`` and ``transition`` records are
  ``playcall_msgs`` messages (:mod:`playcall.ros2.msgs`: State, Call, Step) in CDR, with
  their ``.msg`` schema, on ``/<vehicle>/playcall/state``, ``.../call`` and ``.../step``
  (the operator's ``call-sent`` on ``/playcall/operator/call_sent``);
* every other record (boot, sensors, task, rejected, connection, ...) is the record's
  JSON on ``/<vehicle>/playcall/log`` (``/playcall/operator/log``): in MCAP with the JSON
  Schema :data:`RECORD_SCHEMA`, in rosbag2 as ``std_msgs/msg/String``.

Each message carries the whole record (the ``origin`` field, or the JSON), so the export
converts back to the log exactly: :func:`read_mcap` and :func:`read_rosbag2` (what the
tests compare with the SQLite log, record by record). The MCAP file also holds every
controller of the log as an attachment (``controllers/<hash>.json``).

Outputs appear whole or not at all: both are written beside their destination under a
temporary name and renamed when complete. A log that is not a mission log, or whose
records cannot be read, is an :class:`~playcall.errors.InputError` (exit code 2).
"""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.fleet.missionlog import Record, read_controllers, read_records
from playcall.ros2 import require

RECORD_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "playcall mission-log record",
    "description": "One record of a playcall mission log (docs/fleet.md, 'The mission log')",
    "type": "object",
    "required": ["ts_ms", "source", "boot", "seq", "kind", "vehicle", "step", "sim_time", "data"],
    "properties": {
        "ts_ms": {"type": "integer", "description": "the writer's clock, ms since the epoch"},
        "source": {"type": "string", "description": "a vehicle ID, or operator:<id>"},
        "boot": {"type": "string", "description": "one per start of the writer"},
        "seq": {"type": "integer", "minimum": 0, "description": "per (source, boot)"},
        "kind": {"type": "string", "description": "boot, sensors, task, rejected, ..."},
        "vehicle": {"type": ["string", "null"]},
        "step": {"type": ["integer", "null"]},
        "sim_time": {"type": ["number", "null"]},
        "data": {"type": "object", "description": "the record's fields, by kind"},
    },
    "additionalProperties": False,
}
RECORD_SCHEMA_NAME = "playcall.MissionLogRecord"
STRING_TYPE = "std_msgs/msg/String"
ROSBAG2_VERSION = 8
"""rosbag2 metadata version 8: read by ROS 2 Iron, Jazzy and later."""


@dataclass(frozen=True, slots=True)
class ExportResult:
    """What an export wrote: the file or directory, how many records (as messages of a
    ``playcall_msgs`` type, and as JSON), and the topics."""

    path: Path
    records: int
    typed: int
    json: int
    topics: tuple[str, ...]

    def summary(self, what: str) -> str:
        return (
            f"{what} {self.path}: {self.records} records ({self.typed} as playcall_msgs "
            f"messages, {self.json} as JSON) on {len(self.topics)} topics"
        )


# --- reading the log ------------------------------------------------------------------


def _bad_log(paths: Sequence[Path], error: Exception) -> InputError:
    where = paths[0] if len(paths) == 1 else Path(", ".join(str(p) for p in paths))
    return InputError(
        [
            Diagnostic(
                SourceLocation(str(where)),
                f"the mission log cannot be read: {type(error).__name__}: {error}",
                "the file is damaged or not a playcall mission log; export a log written "
                "by `playcall fleet --log` or `playcall vehicle --log` (a log whose writer "
                "was killed keeps its -wal file beside it: keep the two together)",
                "bad-mission-log",
            )
        ]
    )


def log_records(paths: Sequence[str | Path]) -> tuple[list[Record], dict[str, str]]:
    """The records and controllers of the logs; :class:`InputError` when a log is
    missing, not a mission log, or damaged (a page or a record that cannot be read)."""
    files = [Path(p) for p in paths]
    try:
        records = read_records(files)
        controllers = read_controllers(files)
    except InputError:
        raise
    except (sqlite3.Error, ValueError, TypeError) as error:  # ValueError: bad JSON
        raise _bad_log(files, error) from None
    for record in records:
        if not isinstance(record.data, dict):
            raise _bad_log(files, ValueError(f"record {record.id}: data is not a JSON object"))
    return records, controllers


# --- topics ---------------------------------------------------------------------------

KIND_TOPICS = {"state": "state", "call": "call", "call-sent": "call_sent"}


def namespace(source: str) -> str:
    """The topic namespace of a record's writer: ``/uav_1/playcall`` for vehicle uav-1,
    ``/playcall/operator`` for an operator (``operator:<id>``)."""
    from playcall.ros2.msgs import ros_name

    if source.startswith("operator:"):
        return "/playcall/operator"
    return f"/{ros_name(source)}/playcall"


def topic_of(record: Record, typed: bool) -> str:
    """The topic a record is exported on (see the module docstring)."""
    if not typed:
        return f"{namespace(record.source)}/log"
    leaf = KIND_TOPICS.get(record.kind, "step")
    return f"{namespace(record.source)}/{leaf}"


@dataclass(frozen=True, slots=True)
class _Message:
    topic: str
    type_name: str | None  # a playcall_msgs type, or None: JSON
    record: Record
    cdr: bytes | None


def _messages(records: Sequence[Record]) -> Iterator[_Message]:
    from playcall.ros2.msgs import record_to_message, serialize

    for record in records:
        converted = record_to_message(record)
        if converted is None:
            yield _Message(topic_of(record, False), None, record, None)
        else:
            name, message = converted
            yield _Message(topic_of(record, True), name, record, serialize(message))


def _record_json(record: Record) -> bytes:
    return json.dumps(record.to_json(), sort_keys=True, separators=(",", ":")).encode("utf-8")


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp{os.getpid()}")


# --- MCAP -------------------------------------------------------------------------------


def export_mcap(paths: Sequence[str | Path], output: str | Path) -> ExportResult:
    """Write every record of the logs to the MCAP file ``output`` (replaced whole)."""
    writer_module = require("mcap.writer", "mcap", "--mcap")
    require("cyclonedds_idl", "cyclonedds-idl", "--mcap")
    from playcall.ros2.msgs import ros_type, schema_text

    records, controllers = log_records(paths)
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(out)
    typed = plain = 0
    topics: list[str] = []
    try:
        with tmp.open("wb") as stream:
            writer = writer_module.Writer(stream)
            writer.start(profile="ros2", library="playcall")
            schemas: dict[str | None, int] = {}
            channels: dict[tuple[str, str | None], int] = {}
            for message in _messages(records):
                if message.type_name not in schemas:
                    if message.type_name is None:
                        schemas[None] = writer.register_schema(
                            RECORD_SCHEMA_NAME,
                            "jsonschema",
                            json.dumps(RECORD_SCHEMA, sort_keys=True).encode("utf-8"),
                        )
                    else:
                        schemas[message.type_name] = writer.register_schema(
                            ros_type(message.type_name),
                            "ros2msg",
                            schema_text(message.type_name).encode("utf-8"),
                        )
                key = (message.topic, message.type_name)
                if key not in channels:
                    channels[key] = writer.register_channel(
                        topic=message.topic,
                        message_encoding="json" if message.type_name is None else "cdr",
                        schema_id=schemas[message.type_name],
                    )
                    topics.append(message.topic)
                stamp = message.record.ts_ms * 1_000_000
                writer.add_message(
                    channel_id=channels[key],
                    log_time=stamp,
                    publish_time=stamp,
                    sequence=message.record.seq & 0xFFFFFFFF,
                    data=message.cdr if message.cdr is not None else _record_json(message.record),
                )
                if message.type_name is None:
                    plain += 1
                else:
                    typed += 1
            first = records[0].ts_ms * 1_000_000 if records else 0
            for digest, text in sorted(controllers.items()):
                writer.add_attachment(
                    create_time=first,
                    log_time=first,
                    name=f"controllers/{digest}.json",
                    media_type="application/json",
                    data=text.encode("utf-8"),
                )
            writer.add_metadata(
                "playcall",
                {
                    "format": "playcall mission log",
                    "logs": json.dumps([str(p) for p in paths]),
                    "records": str(len(records)),
                },
            )
            writer.finish()
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return ExportResult(out, len(records), typed, plain, tuple(topics))


def read_mcap(path: str | Path) -> list[Record]:
    """The records of an MCAP file written by :func:`export_mcap`, in file order, read
    with the ``mcap`` reader (CDR messages decoded by cyclonedds-idl)."""
    reader_module = require("mcap.reader", "mcap", "reading MCAP files")
    from playcall.ros2.msgs import deserialize, message_to_record

    out: list[Record] = []
    with Path(path).open("rb") as stream:
        reader = reader_module.make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "json":
                out.append(Record.from_json(json.loads(message.data)))
            else:
                assert schema is not None
                name = schema.name.rsplit("/", 1)[-1]
                out.append(message_to_record(deserialize(name, message.data)))
    return out


# --- rosbag2 ----------------------------------------------------------------------------


def typestore() -> Any:
    """A rosbags type store with ROS 2's standard types and ``playcall_msgs``."""
    typesys = require("rosbags.typesys", "rosbags", "--rosbag2")
    from playcall.ros2.msgs import MSG_DEFINITIONS, ros_type

    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for name, text in MSG_DEFINITIONS.items():
        types.update(typesys.get_types_from_msg(text, ros_type(name)))
    store.register(types)
    return store


def export_rosbag2(paths: Sequence[str | Path], output: str | Path) -> ExportResult:
    """Write every record of the logs to a new rosbag2 directory ``output`` (sqlite3
    storage, metadata version :data:`ROSBAG2_VERSION`); refuses an existing one."""
    rosbag2 = require("rosbags.rosbag2", "rosbags", "--rosbag2")
    require("cyclonedds_idl", "cyclonedds-idl", "--rosbag2")
    from playcall.ros2.msgs import ros_type

    out = Path(output)
    if out.exists():
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(out)),
                    f"{out} exists already; a rosbag2 bag is a new directory",
                    f"remove {out}, or give --rosbag2 another directory",
                    "output-exists",
                )
            ]
        )
    records, _ = log_records(paths)
    store = typestore()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(out)
    shutil.rmtree(tmp, ignore_errors=True)
    typed = plain = 0
    topics: list[str] = []
    try:
        with rosbag2.Writer(tmp, version=ROSBAG2_VERSION) as writer:
            connections: dict[tuple[str, str], Any] = {}
            for message in _messages(records):
                msgtype = STRING_TYPE if message.type_name is None else ros_type(message.type_name)
                key = (message.topic, msgtype)
                if key not in connections:
                    connections[key] = writer.add_connection(
                        message.topic, msgtype, typestore=store
                    )
                    topics.append(message.topic)
                if message.cdr is None:
                    string = store.types[STRING_TYPE](data=_record_json(message.record).decode())
                    data = bytes(store.serialize_cdr(string, STRING_TYPE))
                    plain += 1
                else:
                    data = message.cdr
                    typed += 1
                writer.write(connections[key], message.record.ts_ms * 1_000_000, data)
        _rename_bag(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return ExportResult(out, len(records), typed, plain, tuple(topics))


def _rename_bag(tmp: Path, out: Path) -> None:
    """Move the finished bag into place; its storage file is named after the directory,
    so rename it and its entry in ``metadata.yaml`` too."""
    metadata = tmp / "metadata.yaml"
    text = metadata.read_text(encoding="utf-8")
    for storage in sorted(tmp.glob(f"{tmp.name}*")):
        renamed = storage.name.replace(tmp.name, out.name, 1)
        storage.rename(tmp / renamed)
        text = text.replace(storage.name, renamed)
    metadata.write_text(text, encoding="utf-8")
    tmp.rename(out)


def read_rosbag2(path: str | Path) -> list[Record]:
    """The records of a bag written by :func:`export_rosbag2`, in bag order, read and
    deserialized with rosbags."""
    rosbag2 = require("rosbags.rosbag2", "rosbags", "reading rosbag2 bags")
    from playcall.ros2.msgs import TYPES, message_to_record

    store = typestore()
    out: list[Record] = []
    with rosbag2.Reader(Path(path)) as reader:
        for connection, _, data in reader.messages():
            decoded = store.deserialize_cdr(data, connection.msgtype)
            if connection.msgtype == STRING_TYPE:
                out.append(Record.from_json(json.loads(decoded.data)))
            else:
                name = connection.msgtype.rsplit("/", 1)[-1]
                out.append(message_to_record(from_rosbags(TYPES[name], decoded)))
    return out


def from_rosbags(cls: type, value: Any) -> Any:
    """A ``playcall_msgs`` message of rosbags (or of any object with the fields as
    attributes) as the cyclonedds-idl class ``cls``."""
    import dataclasses

    from playcall.ros2.msgs import TYPES

    kwargs: dict[str, Any] = {}
    nested = {"origin": TYPES["Origin"]}
    for item in dataclasses.fields(cls):
        raw = getattr(value, item.name)
        if item.name in nested:
            kwargs[item.name] = from_rosbags(nested[item.name], raw)
        elif hasattr(raw, "tolist"):  # numpy arrays of numbers and booleans
            kwargs[item.name] = raw.tolist()
        elif isinstance(raw, list | tuple):
            kwargs[item.name] = list(raw)
        else:
            kwargs[item.name] = raw
    return cls(**kwargs)


__all__ = [
    "RECORD_SCHEMA",
    "ExportResult",
    "export_mcap",
    "export_rosbag2",
    "from_rosbags",
    "log_records",
    "namespace",
    "read_mcap",
    "read_rosbag2",
    "topic_of",
    "typestore",
]
