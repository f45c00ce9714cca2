"""The playcall_msgs types: the ROS 2 package at the repository root, the text an
installed playcall carries, and the cyclonedds-idl classes are one definition; records
convert to messages and back exactly; vehicle IDs become valid ROS names."""

from __future__ import annotations

import dataclasses
import re
import typing
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytest.importorskip("cyclonedds_idl")
typesys = pytest.importorskip("rosbags.typesys")

from playcall.fleet.missionlog import Record  # noqa: E402
from playcall.ros2 import msgs  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "playcall_msgs"

# the .msg primitive types, as the cyclonedds-idl annotations of msgs.py spell them
IDL = {"string": "str", "bool": "bool", "int64": "int64", "float64": "float64"}


def idl_name(annotation: object) -> str:
    """``str``, ``int64``, ``sequence[str]``: a field's cyclonedds-idl type, spelled as
    in msgs.py."""
    if isinstance(annotation, type):
        return annotation.__name__
    return str(typing.get_args(annotation)[1])


def test_the_ros2_package_builds_every_message() -> None:
    files = sorted(p.stem for p in (PACKAGE / "msg").glob("*.msg"))
    assert files == sorted(msgs.MSG_DEFINITIONS)
    cmake = (PACKAGE / "CMakeLists.txt").read_text()
    assert re.findall(r'"msg/(\w+)\.msg"', cmake) == list(msgs.MSG_DEFINITIONS)
    manifest = ET.parse(PACKAGE / "package.xml").getroot()
    assert manifest.findtext("name") == "playcall_msgs"
    assert manifest.findtext("member_of_group") == "rosidl_interface_packages"


@pytest.mark.parametrize("name", sorted(msgs.MSG_DEFINITIONS))
def test_msg_files_and_python_types_are_one_definition(name: str) -> None:
    text = (PACKAGE / "msg" / f"{name}.msg").read_text(encoding="utf-8")
    assert text == msgs.MSG_DEFINITIONS[name]
    parsed = typesys.get_types_from_msg(text, msgs.ros_type(name))[msgs.ros_type(name)]
    fields = parsed[1]
    cls = msgs.TYPES[name]
    assert [f.name for f in dataclasses.fields(cls)] == [f[0] for f in fields]
    hints = {f.name: idl_name(f.type) for f in dataclasses.fields(cls)}
    for field_name, (kind, detail) in fields:
        if kind == typesys.base.Nodetype.BASE:
            assert hints[field_name] == IDL[detail[0]], field_name
        elif kind == typesys.base.Nodetype.SEQUENCE:
            element = detail[0][1][0]
            assert hints[field_name] == f"sequence[{IDL[element]}]", field_name
        else:
            nested = dict((f.name, f.type) for f in dataclasses.fields(cls))[field_name]
            assert detail == msgs.ros_type(nested.__name__), field_name
    assert cls.__idl_typename__ == f"playcall_msgs::msg::dds_::{name}_"


def test_ros_names() -> None:
    assert msgs.ros_name("uav-1") == "uav_1"
    assert msgs.ros_name("ugv.north--2") == "ugv_north_2"
    assert msgs.ros_name("1st") == "v1st"
    assert msgs.ros_name("-") == "unnamed"
    for raw in ("uav-1", "a__b", "x_", "_y", "Ärger-1"):
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*", msgs.ros_name(raw)), raw


STATE = {
    "type": "state", "fleet": "isr", "vehicle": "uav-1", "boot": "uav-1-7c0e", "seq": 57,
    "ts_ms": 1767225601456, "reason": "change", "step": 3, "fsa_state": 59,
    "play": "TrackTargetBC", "region": "R_BC", "behaviors": ["TrackTarget"],
    "sensors": {"Target": True, "Fuel": True}, "fallback": False, "events": [],
    "last_call": "call-3f2a", "physical_region": "R_BC",
    "sim": {"time": 6.0, "position": [8.0, 2.5], "region": "R_BC", "fuel": 97.0,
            "storage": 0.0, "leak": 0.0, "failed": []},
}  # fmt: skip


def test_records_become_messages_and_come_back_equal() -> None:
    cases = [
        Record(1, "uav-1", "b", 4, "state", STATE, "uav-1", 3, None),
        Record(1, "uav-1", "b", 5, "state", {**STATE, "fsa_state": None, "play": None,
               "sim": None, "last_call": None, "new_field": [1]}, "uav-1", 3, None),
        Record(2, "uav-1", "b", 6, "call", {
            "type": "call", "fleet": "isr", "call_id": "c1", "sender": "s", "seq": 0,
            "ts_ms": 5, "nonce": "n", "target": {"team": "bc"}, "play": None,
            "operator": "alice"}, "uav-1"),
        Record(3, "uav-1", "b", 7, "transition", {
            "step": 1, "time": 0.5, "reason": "call", "inputs": {"Fuel": 1}, "state": None,
            "values": {"region": 2}, "play": "P", "region": "R", "behaviors": [],
            "events": [["fallback", "no move"]]}, "uav-1", 1, 0.5),
    ]  # fmt: skip
    for record in cases:
        converted = msgs.record_to_message(record)
        assert converted is not None, record
        name, message = converted
        data = msgs.serialize(message)
        back = msgs.message_to_record(msgs.deserialize(name, data))
        assert back.to_json() == record.to_json()


def test_records_that_do_not_fit_their_type_are_left_as_json() -> None:
    odd = [
        Record(1, "uav-1", "b", 0, "boot", {"vehicle": "uav-1"}),  # no type for boots
        Record(1, "uav-1", "b", 1, "state", {**STATE, "play": ""}),  # "" is no play's name
        Record(1, "uav-1", "b", 2, "state", {**STATE, "step": None}),
        Record(1, "uav-1", "b", 3, "transition", {"step": 1}),
        Record(1, "uav-1", "b", 4, "call", {"type": "call", "target": {}}),
    ]
    assert [msgs.record_to_message(r) for r in odd] == [None] * len(odd)


def test_a_call_message_is_the_signed_json_the_vehicle_verifies() -> None:
    from playcall.fleet.messages import Call, verify

    key = b"k" * 32
    signed = Call("isr", "c1", "s", 1, 2, "n", "SearchForest", vehicle="uav-1").signed(key)
    message = msgs.call_message(signed)
    assert message.target_vehicle == "uav-1" and message.operator_name == "operator"
    again = msgs.call_json(msgs.deserialize("Call", msgs.serialize(message)))
    assert again == signed
    verify(key, again)
    with pytest.raises(ValueError, match="exactly one"):
        msgs.call_json(dataclasses.replace(message, target_team="bc"))
    with pytest.raises(ValueError, match="cancel"):
        msgs.call_json(dataclasses.replace(message, cancel=True))
