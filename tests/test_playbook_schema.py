"""The JSON Schema of playbook files agrees with the loader."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

from playcall.errors import InputError
from playcall.playbook import parse_playbook, playbook_json_schema
from playcall.playbook.loader import (
    BEHAVIOR_KEYS,
    CONTINGENCY_KEYS,
    OPTION_KEYS,
    PLAY_KEYS,
    REGION_KEYS,
    RESERVED,
    SENSOR_KEYS,
    TOP_KEYS,
)

HERE = Path(__file__).parent
ISR = HERE / "playbooks" / "isr.yaml"
EXAMPLE = HERE.parent / "examples" / "isr" / "playbook.yaml"

VALIDATOR = jsonschema.Draft202012Validator(playbook_json_schema())


def schema_errors(data: Any) -> list[str]:
    return [e.message for e in VALIDATOR.iter_errors(data)]


def test_schema_is_a_valid_draft_2020_12_schema() -> None:
    schema = playbook_json_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)


def test_schema_file_is_shipped_and_fresh_per_call() -> None:
    path = Path(__file__).parents[1] / "src" / "playcall" / "playbook" / "schema.json"
    assert json.loads(path.read_text(encoding="utf-8")) == playbook_json_schema()
    first = playbook_json_schema()
    first["title"] = "changed"
    assert playbook_json_schema()["title"] != "changed"


@pytest.mark.parametrize("path", [ISR, EXAMPLE, HERE / "playbooks" / "geometry.yaml"])
def test_good_examples_validate(path: Path) -> None:
    if not path.exists():
        pytest.skip("example not present")
    assert schema_errors(yaml.safe_load(path.read_text(encoding="utf-8"))) == []


def test_schema_keys_match_the_loader() -> None:
    schema = playbook_json_schema()
    defs = schema["$defs"]
    assert set(schema["properties"]) == set(TOP_KEYS)
    assert set(defs["region"]["properties"]) == set(REGION_KEYS)
    assert set(defs["behavior"]["anyOf"][1]["properties"]) == set(BEHAVIOR_KEYS)
    assert set(defs["sensor"]["anyOf"][1]["properties"]) == set(SENSOR_KEYS)
    assert set(defs["play"]["properties"]) == set(PLAY_KEYS)
    assert set(defs["contingency"]["properties"]) == set(CONTINGENCY_KEYS)
    assert set(defs["options"]["properties"]) == set(OPTION_KEYS)
    assert defs["name"]["not"]["enum"] == list(RESERVED)


def _isr() -> dict[str, Any]:
    data = yaml.safe_load(ISR.read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


def _drop(key: str) -> Any:
    def edit(d: dict[str, Any]) -> None:
        del d[key]

    return edit


def _set(*path_and_value: Any) -> Any:
    *path, value = path_and_value

    def edit(d: dict[str, Any]) -> None:
        target = d
        for p in path[:-1]:
            target = target[p]
        target[path[-1]] = value

    return edit


BAD_EDITS = [
    ("missing-key", _drop("plays")),
    ("missing-key", _drop("vehicles")),
    ("missing-key", lambda d: d.pop("hub")),  # star needs a hub
    ("unknown-key", _set("colour", "red")),
    ("unknown-key", _set("plays", "TrackTargetBC", "regoin_1", "R_BC")),
    ("wrong-type", _set("regions", ["R_o", "R_CS"])),
    ("wrong-type", _set("plays", "SearchForest", "health", "Fuel")),
    ("wrong-type", _set("options", "merge_behaviors", "yes")),
    ("no-plays", _set("plays", {})),
    ("no-vehicles", _set("vehicles", [])),
    ("duplicate-vehicle", _set("vehicles", ["uav-1", "uav-1"])),
    ("reserved-name", lambda d: d["regions"].update({"one": {}})),
    ("invalid-name", lambda d: d["regions"].update({"R-X": {}})),
    ("missing-behavior-2", lambda d: d["plays"]["SearchForest"].pop("behavior_2")),
    ("missing-mission-sensor", lambda d: d["plays"]["SearchForest"].pop("mission_sensor")),
    (
        "region-2-without-behavior-2",
        _set("plays", "X", {"behavior_1": "Refuel", "region_2": "R_o", "health": []}),
    ),
    ("empty-contingency", _set("contingencies", 0, "health_false", [])),
    ("invalid-value", _set("options", "contingency", "printed")),
    ("invalid-value", _set("adjacency", "ring")),
    ("invalid-polygon", _set("regions", "R_CS", "polygon", [[0, 0], [1, 1]])),
]


@pytest.mark.parametrize(("code", "edit"), BAD_EDITS, ids=[c for c, _ in BAD_EDITS])
def test_schema_and_loader_both_reject(code: str, edit: Any) -> None:
    data = _isr()
    edit(data)
    assert schema_errors(data), "the schema accepts it"
    with pytest.raises(InputError) as info:
        parse_playbook(yaml.safe_dump(data, sort_keys=False))
    assert code in {d.code for d in info.value.diagnostics}, info.value.render()


def test_references_are_for_the_loader_only() -> None:
    """The schema checks shape, not references: an unknown region passes the schema and is
    caught by the loader."""
    data = _isr()
    data["plays"]["TrackTargetBC"]["region_1"] = "R_B"
    assert schema_errors(data) == []
    with pytest.raises(InputError) as info:
        parse_playbook(yaml.safe_dump(data, sort_keys=False))
    assert [d.code for d in info.value.diagnostics] == ["unknown-region"]
