"""Mission logs as MCAP and rosbag2 (``playcall replay LOG --mcap F --rosbag2 D``).

A real mission (an embedded fleet: calls, a forged call, a fuel fault, every state
logged) is exported through the command, read back with the ``mcap`` reader (CDR
decoded by mcap-ros2-support, an implementation independent of ours) and with rosbags,
and compared record by record with the rows of the SQLite file. Damaged logs, an
existing bag directory and a missing optional package exit with code 2 and leave no
output behind.
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

pytest.importorskip("mcap")
pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")
pytest.importorskip("cyclonedds_idl")

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from playcall.cli import main
from playcall.fleet.loader import load_fleet
from playcall.fleet.messages import Call, new_id, new_nonce
from playcall.fleet.runner import EmbeddedFleet
from playcall.ros2 import msgs
from playcall.ros2.mcap_export import RECORD_SCHEMA, from_rosbags, typestore
from tests.test_fleet_helpers import eventually, isr_controller, write_fleet

WAIT = 5.0
TYPED = {"state", "call", "call-sent", "reset", "transition"}


def sqlite_rows(path: Path) -> list[dict[str, Any]]:
    """The log's records straight from SQLite, as :meth:`Record.to_json` shapes them."""
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as conn:
        rows = conn.execute(
            "SELECT ts_ms, source, boot, seq, kind, vehicle, step, sim_time, data "
            "FROM events ORDER BY id"
        ).fetchall()
    names = ("ts_ms", "source", "boot", "seq", "kind", "vehicle", "step", "sim_time", "data")
    out = []
    for row in rows:
        record = dict(zip(names, row, strict=True))
        record["data"] = json.loads(record["data"])
        out.append(record)
    return out


@pytest.fixture(scope="module")
def mission(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short mission with every kind of record the exporter types, and others."""
    directory = tmp_path_factory.mktemp("mission")
    fleet = load_fleet(write_fleet(directory))
    controller = isr_controller()
    log = directory / "mission.db"
    runner = EmbeddedFleet(
        fleet,
        log_path=log,
        controllers={v: controller for v in fleet.vehicle_ids},
        log_states=True,
    )
    runner.start()
    try:
        monitor = runner.monitor
        assert monitor.wait_until(
            lambda m: all(s.alive and s.state is not None for s in m.snapshot()), WAIT
        )
        call = runner.operator.call("TrackTargetBC", team="bc-team")
        assert monitor.wait_until(
            lambda m: all(m.acknowledged(call, ("uav-1", "uav-2")).values()), WAIT
        )
        runner.operator.inject("uav-2", {"Fuel": False})
        assert monitor.wait_for("uav-2", lambda s: "Refuel" in s.behaviors, WAIT)
        forged = Call(
            fleet=fleet.name,
            call_id=new_id("call-"),
            sender="intruder",
            seq=0,
            ts_ms=call.ts_ms + 1,
            nonce=new_nonce(),
            play="SearchForest",
            vehicle="uav-3",
        ).signed(b"not-the-key-of-this-fleet-at-all")
        runner.bus.publish(runner.operator.keys.call("uav-3"), json.dumps(forged).encode())
        runner.operator.call(None, vehicle="uav-1")
        assert eventually(lambda: monitor.status("uav-1").play is None, WAIT)
    finally:
        runner.close()
    return log


def run_cli(*args: str) -> Any:
    return CliRunner().invoke(main, list(args))


def decoded_mcap(path: Path) -> Iterator[tuple[str, str, str, Any]]:
    """(topic, message encoding, schema encoding, record JSON) of every message, decoded
    with mcap-ros2-support's decoder (CDR) or json."""
    factory = DecoderFactory()
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema is not None
            if channel.message_encoding == "json":
                record = json.loads(message.data)
            else:
                decoder = factory.decoder_for(channel.message_encoding, schema)
                assert decoder is not None
                name = schema.name.rsplit("/", 1)[-1]
                typed = from_rosbags(msgs.TYPES[name], decoder(message.data))
                record = msgs.message_to_record(typed).to_json()
                assert message.log_time == record["ts_ms"] * 1_000_000
                assert message.sequence == record["seq"]
            yield channel.topic, channel.message_encoding, schema.encoding, record


def test_mcap_holds_every_record_with_its_schema(mission: Path, tmp_path: Path) -> None:
    out = tmp_path / "mission.mcap"
    result = run_cli("replay", str(mission), "--mcap", str(out))
    assert result.exit_code == 0, result.output
    assert "MCAP" in result.output and "replay OK" in result.output
    rows = sqlite_rows(mission)
    kinds = {r["kind"] for r in rows}
    assert {"state", "call", "call-sent", "reset", "transition", "rejected", "boot"} <= kinds
    exported = list(decoded_mcap(out))
    assert [e[3] for e in exported] == rows  # record by record, in commit order
    for topic, encoding, schema_encoding, record in exported:
        if record["kind"] in TYPED:
            assert (encoding, schema_encoding) == ("cdr", "ros2msg"), record
        else:
            assert (encoding, schema_encoding) == ("json", "jsonschema")
            assert topic.endswith("/log")
    topics = {e[0] for e in exported}
    assert {"/uav_1/playcall/state", "/uav_2/playcall/step", "/uav_1/playcall/call"} <= topics
    assert "/playcall/operator/call_sent" in topics
    # the JSON records satisfy the schema written with them
    jsonschema = pytest.importorskip("jsonschema")
    with out.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {s.name: s for s in summary.schemas.values()}
        assert json.loads(schemas["playcall.MissionLogRecord"].data) == RECORD_SCHEMA
        assert schemas["playcall_msgs/msg/State"].data.decode() == msgs.schema_text("State")
        attachments = [a.name for a in reader.iter_attachments()]
    assert len(attachments) == 1 and attachments[0].startswith("controllers/")
    for _, encoding, _, record in exported:
        if encoding == "json":
            jsonschema.validate(record, RECORD_SCHEMA)


def test_rosbag2_holds_every_record(mission: Path, tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    result = run_cli("replay", str(mission), "--rosbag2", str(bag), "--format", "json")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in bag.iterdir()) == ["bag.db3", "metadata.yaml"]
    store = typestore()
    got: list[dict[str, Any]] = []
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for connection, timestamp, data in reader.messages():
            message = store.deserialize_cdr(data, connection.msgtype)
            if connection.msgtype == "std_msgs/msg/String":
                record = json.loads(message.data)
            else:
                name = connection.msgtype.rsplit("/", 1)[-1]
                record = msgs.message_to_record(from_rosbags(msgs.TYPES[name], message)).to_json()
                assert record["kind"] in TYPED
            assert timestamp == record["ts_ms"] * 1_000_000
            got.append(record)
    assert types["/uav_1/playcall/state"] == "playcall_msgs/msg/State"
    assert types["/uav_1/playcall/step"] == "playcall_msgs/msg/Step"
    assert types["/uav_1/playcall/log"] == "std_msgs/msg/String"
    rows = sqlite_rows(mission)
    key = lambda r: (r["source"], r["boot"], r["seq"])  # noqa: E731
    assert len(got) == len(rows)
    assert sorted(got, key=key) == sorted(rows, key=key)
    # the bag's order is by time, as rosbag2 plays it
    assert [r["ts_ms"] for r in got] == sorted(r["ts_ms"] for r in rows)


def test_messages_are_the_same_cdr_for_every_implementation(mission: Path) -> None:
    """cyclonedds-idl, mcap-ros2-support and rosbags serialize playcall_msgs alike."""
    from mcap_ros2._dynamic import serialize_dynamic

    from playcall.fleet.missionlog import read_records

    store = typestore()
    seen: set[str] = set()
    for record in read_records([mission]):
        converted = msgs.record_to_message(record)
        if converted is None:
            continue
        name, message = converted
        data = msgs.serialize(message)
        ros = msgs.ros_type(name)
        assert bytes(store.serialize_cdr(store.deserialize_cdr(data, ros), ros)) == data
        encoder = serialize_dynamic(ros, msgs.schema_text(name))[ros]
        assert encoder(dataclasses.asdict(message)) == data
        seen.add(name)
    assert seen == {"State", "Call", "Step"}


def _no_output(directory: Path) -> None:
    assert [p.name for p in directory.iterdir() if p.name != "log.db"] == []


def test_a_corrupt_log_is_an_error_with_no_output(mission: Path, tmp_path: Path) -> None:
    garbage = tmp_path / "log.db"
    garbage.write_bytes(b"this is not a database" * 100)
    out = tmp_path / "out"
    out.mkdir()
    result = run_cli("replay", str(garbage), "--mcap", str(out / "x.mcap"))
    assert result.exit_code == 2, result.output
    assert "not a playcall mission log" in result.output and "log.db" in result.output
    assert "Traceback" not in result.output
    _no_output(out)

    # a damaged record (its JSON cut short)
    broken = tmp_path / "broken.db"
    broken.write_bytes(mission.read_bytes())
    with sqlite3.connect(broken) as conn:
        conn.execute("UPDATE events SET data = '{\"vehicle\": ' WHERE id = 3")
    for option, target in (("--mcap", out / "x.mcap"), ("--rosbag2", out / "bag")):
        result = run_cli("replay", str(broken), option, str(target))
        assert result.exit_code == 2, result.output
        assert "the mission log cannot be read" in result.output
        assert "broken.db" in result.output and "Traceback" not in result.output
        _no_output(out)

    # a file cut in half
    half = tmp_path / "half.db"
    data = mission.read_bytes()
    half.write_bytes(data[: len(data) // 2])
    result = run_cli("replay", str(half), "--mcap", str(out / "x.mcap"))
    assert result.exit_code == 2, result.output
    assert "half.db" in result.output and "Traceback" not in result.output
    _no_output(out)


def test_an_existing_bag_directory_is_refused(mission: Path, tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "keep.txt").write_text("mine")
    result = run_cli("replay", str(mission), "--rosbag2", str(bag))
    assert result.exit_code == 2, result.output
    assert "exists already" in result.output
    assert [p.name for p in bag.iterdir()] == ["keep.txt"]


def test_a_missing_optional_package_says_how_to_install_it(mission: Path, tmp_path: Path) -> None:
    script = (
        "import sys; sys.modules['mcap'] = None; sys.modules['mcap.writer'] = None\n"
        "from playcall.cli import main; main()"
    )
    out = tmp_path / "x.mcap"
    done = subprocess.run(
        [sys.executable, "-c", script, "replay", str(mission), "--mcap", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stderr
    assert "needs the Python package mcap" in done.stderr
    assert "pip install 'playcall[ros2]'" in done.stderr
    assert not out.exists()
