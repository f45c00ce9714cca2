"""The fleet file: the shipped examples load; errors come all at once, located, with fixes."""

from __future__ import annotations

from pathlib import Path

import pytest

from playcall.errors import InputError
from playcall.fleet.loader import load_fleet, parse_fleet
from playcall.fleet.model import FleetError
from tests.test_fleet_helpers import ISR_PLAYBOOK, KEY, ROOT, fleet_yaml


def test_isr_example_loads() -> None:
    fleet = load_fleet(ROOT / "examples" / "isr" / "fleet.yaml")
    assert fleet.name == "isr"
    assert fleet.vehicle_ids == ("uav-1", "uav-2", "uav-3")
    assert fleet.team("bc-team") == ("uav-1", "uav-2")
    assert fleet.teams_of("uav-3") == ("all",)
    assert fleet.zenoh.listen == ("tcp/127.0.0.1:7447",)
    assert not fleet.zenoh.multicast_scouting
    assert fleet.world.faults[0].vehicle == "uav-2"
    assert fleet.world.faults[0].sensor == "Fuel"
    assert fleet.script[0].team == "bc-team"
    assert len(fleet.key()) >= 16
    playbook = fleet.playbook_of("uav-1")
    assert playbook is not None and playbook.name == "isr-demo"


def test_mixed_example_loads(monkeypatch: pytest.MonkeyPatch) -> None:
    fleet = load_fleet(ROOT / "examples" / "mixed" / "fleet.yaml")
    assert {p.name for _, p in fleet.playbooks} == {"isr-demo", "ugv-patrol"}
    assert fleet.team("ground") == ("ugv-1", "ugv-2")
    assert fleet.vehicle("ugv-1").speed == 0.8
    assert fleet.world.random_faults is not None
    assert fleet.world.targets[1].sensors == ("Intruder",)
    monkeypatch.delenv("PLAYCALL_FLEET_KEY", raising=False)
    with pytest.raises(FleetError, match="PLAYCALL_FLEET_KEY"):
        fleet.key()
    monkeypatch.setenv("PLAYCALL_FLEET_KEY", "short")
    with pytest.raises(FleetError, match="at least 16"):
        fleet.key()
    monkeypatch.setenv("PLAYCALL_FLEET_KEY", "x" * 32)
    assert fleet.key() == b"x" * 32


def test_key_file(tmp_path: Path) -> None:
    (tmp_path / "fleet.key").write_text("k" * 40 + "\n", encoding="utf-8")
    text = fleet_yaml().replace(f'key: "{KEY}"', "key_file: fleet.key")
    path = tmp_path / "f.yaml"
    path.write_text(text, encoding="utf-8")
    assert load_fleet(path).key() == b"k" * 40


BAD = f"""\
fleet: test
key: "short"
vehicles:
  uav-1: {{playbook: {ISR_PLAYBOOK}, start: [15, 8]}}
  uav-2: {{playbok: {ISR_PLAYBOOK}, start: [5, 8]}}
  uav-9: {{playbook: {ISR_PLAYBOOK}, start: [5, 8]}}
teams:
  bc-team: [uav-1, uav-7]
world:
  speed: -1
  faults:
    - {{at: 3, vehicle: uav-1, fail: Fule}}
    - {{at: 3, vehicle: uav-4, leak: 1}}
zenoh:
  listen: [127.0.0.1:7447]
script:
  - {{at: 1, call: Nope, vehicle: uav-1}}
speed: 3
"""


def test_every_error_at_once() -> None:
    with pytest.raises(InputError) as info:
        parse_fleet(BAD, "bad.yaml")
    by_code: dict[str, list[str]] = {}
    for d in info.value.diagnostics:
        by_code.setdefault(d.code, []).append(d.location.field)
        assert d.fix, d.render()
        assert d.location.file.endswith(("bad.yaml", "playbook.yaml"))
    assert "weak-key" in by_code
    assert "vehicles.uav-1.start" in by_code["start-outside-region"]  # (15, 8) is in R_F
    assert "vehicles.uav-2.playbok" in by_code["unknown-key"]
    assert "vehicle-not-in-playbook" in by_code  # uav-9
    assert "unknown-vehicle" in by_code  # uav-7 in the team, uav-4 in a fault
    assert "out-of-range" in by_code  # speed -1
    assert "world.faults[0].fail" in by_code["unknown-sensor"]
    assert "bad-endpoint" in by_code
    assert "unknown-play" in by_code
    assert "speed" in by_code["unknown-key"]
    rendered = info.value.render()
    assert "did you mean 'playbook'?" in rendered
    assert "did you mean Fuel?" in rendered
    assert "not in the playbook's start region R_o: it is in region R_F" in rendered
    # positions are exact: the bad start is on line 4, where "[15, 8]" begins
    start = next(d for d in info.value.diagnostics if d.code == "start-outside-region")
    assert (start.location.line, start.location.column) == (4, BAD.splitlines()[3].index("[") + 1)
    # sorted by position
    lines = [d.location.line for d in info.value.diagnostics if d.location.file == "bad.yaml"]
    assert lines == sorted(lines)


@pytest.mark.parametrize(
    ("text", "code"),
    [
        ("fleet: t\nvehicles: {}\n", "empty"),
        ("vehicles:\n  a: {playbook: x.yaml, start: [0, 0]}\n", "missing-key"),
        ("fleet: t\nfleet: u\nvehicles: {}\n", "duplicate-key"),
        ("fleet: 'a/b'\nvehicles: {}\n", "bad-name"),
        ("fleet: t\nvehicles:\n  team: {playbook: x.yaml}\n", "reserved-name"),
        ("fleet: t\nvehicles:\n  a: {playbook: missing.yaml, start: [0, 0]}\n", "file-not-found"),
        ("fleet: t\nvehicles: [a, b]\n", "wrong-type"),
        ("- a\n- b\n", "fleet-shape"),
        ("fleet: t\n  vehicles: x\n", "yaml-syntax"),
        ("fleet: t\nkey: 'aaaaaaaaaaaaaaaaaa'\nkey_env: X\nvehicles: {}\n", "key-conflict"),
    ],
)
def test_single_errors(text: str, code: str) -> None:
    with pytest.raises(InputError) as info:
        parse_fleet(text, "f.yaml")
    codes = [d.code for d in info.value.diagnostics]
    assert code in codes, info.value.render()


def test_missing_file() -> None:
    with pytest.raises(InputError, match="fleet file not found"):
        load_fleet("no/such/fleet.yaml")


def test_playbook_errors_are_reported_with_the_playbook(tmp_path: Path) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text(ISR_PLAYBOOK.read_text().replace("start: R_o", "start: R_x"))
    text = f"fleet: t\nvehicles:\n  uav-1: {{playbook: {broken}, start: [5, 6]}}\n"
    with pytest.raises(InputError) as info:
        parse_fleet(text, "f.yaml")
    assert any(d.location.file == str(broken) for d in info.value.diagnostics)


def test_fault_and_random_settings() -> None:
    extra = (
        "  faults:\n"
        "    - {at: 2, vehicle: uav-1, fail: Sensor, for: 3}\n"
        "    - {at: 4, vehicle: uav-2, leak: 2.5}\n"
        "    - {at: 9, vehicle: uav-1, restore: Sensor}\n"
        "  random_faults: {rate: 0.1, kinds: [leak, Fuel], seed: 3}\n"
    )
    fleet = parse_fleet(fleet_yaml(extra_world=extra), "f.yaml")
    kinds = [(f.kind, f.sensor, f.rate, f.duration) for f in fleet.world.faults]
    assert kinds == [
        ("fail", "Sensor", 0.0, 3.0),
        ("leak", None, 2.5, None),
        ("restore", "Sensor", 0.0, None),
    ]
    assert fleet.world.random_faults is not None
    assert fleet.world.random_faults.kinds == ("leak", "Fuel")
    assert fleet.world.random_faults.seed == 3


# --- operators ----------------------------------------------------------------------------


def _with_operators(block: str) -> str:
    return fleet_yaml() + block


def test_operators_each_with_a_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "bob.key").write_text("b" * 32 + "\n", encoding="utf-8")
    path = tmp_path / "f.yaml"
    path.write_text(
        _with_operators(
            "operators:\n"
            "  - {name: alice, key_env: ALICE_KEY}\n"
            "  - {name: bob, key_file: bob.key}\n"
            '  - {name: carol, key: "carol-key-0123456789abcdef"}\n'
        ),
        encoding="utf-8",
    )
    fleet = load_fleet(path)
    assert fleet.operator_names == ("alice", "bob", "carol")
    assert fleet.default_operator == "alice"
    assert fleet.operators[1].key_source.location is not None
    assert fleet.operators[1].key_source.location.line == fleet_yaml().count("\n") + 3
    monkeypatch.delenv("ALICE_KEY", raising=False)
    with pytest.raises(FleetError, match=r"operator alice's key.*ALICE_KEY"):
        fleet.operator_keys()
    assert fleet.operator_key("bob") == b"b" * 32  # only the key asked for is read
    monkeypatch.setenv("ALICE_KEY", "a" * 32)
    assert fleet.operator_keys() == {
        "alice": b"a" * 32,
        "bob": b"b" * 32,
        "carol": b"carol-key-0123456789abcdef",
    }
    monkeypatch.setenv("ALICE_KEY", "b" * 32)  # alice's key read from the environment is bob's
    with pytest.raises(FleetError, match=r"alice and bob .* the same key"):
        fleet.operator_keys()
    with pytest.raises(FleetError, match="'mallory' is not an operator"):
        fleet.operator_key("mallory")


def test_without_operators_the_fleet_key_is_operator_operator() -> None:
    fleet = parse_fleet(fleet_yaml(), "f.yaml")
    assert fleet.operators == ()
    assert fleet.operator_names == ("operator",)
    assert fleet.operator_keys() == {"operator": KEY.encode()}
    with pytest.raises(FleetError, match="lists no operators"):
        fleet.operator_key("alice")


OPERATORS_BAD = """\
operators:
  - {name: alice, key_env: ALICE_KEY}
  - {name: alice, key_env: ALICE2_KEY}
  - {nmae: carol, key_env: CAROL_KEY}
  - {name: dave, key: "short"}
  - {name: erin}
  - {name: frank, key: "frank-key-0123456789abcd", key_env: FRANK_KEY}
  - {name: gina, key: "frank-key-0123456789abcd"}
  - {name: "h/i", key_file: no-such.key}
  - {name: jo, key_env: "not a variable"}
"""


def test_operator_errors_at_once_with_lines_and_fixes() -> None:
    text = _with_operators(OPERATORS_BAD)
    first = fleet_yaml().count("\n") + 2  # the line of the first operator
    with pytest.raises(InputError) as info:
        parse_fleet(text, "f.yaml")
    found = {
        (d.location.line - first, d.code, d.location.field)
        for d in info.value.diagnostics
        if d.location.line >= first
    }
    assert found == {
        (1, "duplicate-entry", "operators[1].name"),
        (2, "unknown-key", "operators[2].nmae"),
        (2, "missing-key", "operators[2].name"),
        (3, "weak-key", "operators[3].key"),
        (4, "missing-key", "operators[4].key_env"),
        (5, "key-conflict", "operators[5].key_env"),
        (6, "same-key", "operators[6].key"),
        (7, "bad-name", "operators[7].name"),
        (7, "file-not-found", "operators[7].key_file"),
        (8, "bad-name", "operators[8].key_env"),
    }
    rendered = info.value.render()
    assert "did you mean 'name'?" in rendered
    assert "operator alice is listed twice (first at line" in rendered
    assert "operator dave's key is 5 bytes" in rendered
    assert all(d.fix for d in info.value.diagnostics)


@pytest.mark.parametrize(
    ("block", "code"),
    [
        ("operators: []\n", "empty"),
        ("operators: {alice: x}\n", "wrong-type"),
        ("operators:\n  - alice\n", "wrong-type"),
        ("operators:\n  - {name: alice, key_env: A}\noperator: x\n", "unknown-key"),
    ],
)
def test_single_operator_errors(block: str, code: str) -> None:
    with pytest.raises(InputError) as info:
        parse_fleet(_with_operators(block), "f.yaml")
    codes = [d.code for d in info.value.diagnostics]
    assert code in codes, info.value.render()


def test_the_fleet_key_is_read_as_every_operator_key_is(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One reader (KeySource.read) for the fleet key and the operators' keys: the same
    messages, naming the key, the variable or file, and the fix."""
    monkeypatch.delenv("PLAYCALL_TEST_NO_SUCH_KEY", raising=False)
    fleet = parse_fleet(
        f"fleet: t\nkey_env: PLAYCALL_TEST_NO_SUCH_KEY\nvehicles:\n"
        f"  uav-1: {{playbook: {ISR_PLAYBOOK}, start: [5, 6]}}\n",
        str(tmp_path / "f.yaml"),
    )
    with pytest.raises(FleetError, match="cannot read the operator key: the environment "
                       "variable PLAYCALL_TEST_NO_SUCH_KEY is not set"):
        fleet.key()
    monkeypatch.setenv("PLAYCALL_TEST_NO_SUCH_KEY", "short")
    with pytest.raises(FleetError, match=r"the operator key of fleet .* is 5 bytes; use at least"):
        fleet.key()
    monkeypatch.setenv("PLAYCALL_TEST_NO_SUCH_KEY", "k" * 32)
    assert fleet.key() == b"k" * 32


def test_a_playbook_named_twice_is_loaded_once_and_checked_for_every_vehicle() -> None:
    """Two spellings of one playbook's path: one playbook, and the second vehicle's
    fault and script are checked against it as the first vehicle's are."""
    other = ISR_PLAYBOOK.parent / ".." / ISR_PLAYBOOK.parent.name / ISR_PLAYBOOK.name
    text = (
        f"fleet: t\nvehicles:\n  uav-1: {{playbook: {ISR_PLAYBOOK}, start: [5, 6]}}\n"
        f"  uav-2: {{playbook: {other}, start: [5, 8]}}\n"
        "world:\n  faults:\n    - {at: 1, vehicle: uav-2, fail: Fule}\n"
        "script:\n  - {at: 1, call: Nope, vehicle: uav-2}\n"
    )
    with pytest.raises(InputError) as info:
        parse_fleet(text, "f.yaml")
    found = {(d.code, d.location.field) for d in info.value.diagnostics}
    assert found == {
        ("unknown-sensor", "world.faults[0].fail"),
        ("unknown-play", "script[0].call"),
    }, info.value.render()
    fleet = parse_fleet(text.split("world:")[0], "f.yaml")
    assert [path for path, _ in fleet.playbooks] == [ISR_PLAYBOOK]
