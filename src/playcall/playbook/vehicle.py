"""Read a vehicle model (:class:`~playcall.playbook.model.VehicleModel`) from YAML nodes.

One reader for both places a model is written: a playbook's ``vehicle:`` section and a
fleet file's ``vehicle_types:`` (docs/derive.md, docs/fleet.md). Every problem is
reported through the caller's :class:`~playcall.playbook.yamlsrc.NodeReader`, with the
file, line, column, field path and a fix, like the rest of the file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from yaml.nodes import Node, ScalarNode

from playcall.errors import SourceLocation
from playcall.playbook.model import VehicleModel
from playcall.playbook.yamlsrc import (
    FLOAT_TAG,
    INT_TAG,
    STR_TAG,
    Entry,
    NodeReader,
    join_path,
    node_location,
    scalar_text,
    scalar_value,
    suggest,
)

__all__ = ["MODEL_KEYS", "NUMBERS", "read_vehicle_model"]

NUMBERS: dict[str, tuple[float, float | None, bool, str, str]] = {
    # key: (low, high, low is excluded, example, what it is)
    "speed": (0.0, None, True, "2.0", "map units per second"),
    "fuel_capacity": (0.0, None, True, "100", "fuel units"),
    "fuel_burn": (0.0, None, False, "0.5", "fuel per second in transit"),
    "fuel_reserve": (0.0, 1.0, False, "0.2", "a fraction of the capacity"),
    "refuel_rate": (0.0, None, True, "25", "fuel per second while refuelling"),
    "storage_fill": (0.0, None, False, "0.05", "a fraction of the storage per second"),
    "deliver_rate": (0.0, None, True, "0.5", "a fraction of the storage per second"),
    "margin": (0.0, 10.0, False, "0.1", "a fraction of the route's length"),
}
"""The numeric fields of a vehicle model and their allowed ranges."""

MODEL_KEYS: tuple[str, ...] = (*NUMBERS, "burn", "fuel_sensor", "charging_region")
"""The keys of a vehicle model (a fleet's vehicle type adds ``fuel_thresholds``)."""


def _number(reader: NodeReader, node: Node, path: str, key: str, code: str) -> float | None:
    low, high, strict, example, what = NUMBERS.get(key, (0.0, None, False, "1.0", "a rate"))
    leaf = path.rsplit(".", 1)[-1]
    value: object = None
    if isinstance(node, ScalarNode) and node.tag in (INT_TAG, FLOAT_TAG):
        value = scalar_value(node)
    if not isinstance(value, int | float) or isinstance(value, bool):
        reader.wrong_type(node, path, path, "number", example)
        return None
    number = float(value)
    if not math.isfinite(number):
        reader.error(node, path, code, f"{path} must be a finite number", f"{leaf}: {example}")
        return None
    too_low = number <= low if strict else number < low
    if too_low or (high is not None and number > high):
        bounds = [f"{'above' if strict else 'at least'} {low:g}"]
        if high is not None:
            bounds.append(f"at most {high:g}")
        reader.error(
            node,
            path,
            code,
            f"{path} is {number:g}; it must be {' and '.join(bounds)} ({what})",
            f"write a {'positive' if strict else 'non-negative'} value, for example "
            f"{leaf}: {example}",
        )
        return None
    return number


def _name(
    reader: NodeReader,
    node: Node,
    path: str,
    kind: str,
    known: Sequence[str] | None,
    code: str,
) -> str | None:
    if not isinstance(node, ScalarNode) or node.tag not in (STR_TAG, INT_TAG):
        reader.wrong_type(node, path, path, "name", known[0] if known else "Fuel")
        return None
    text = scalar_text(node)
    if known is not None and text not in known:
        close = suggest(text, known)
        reader.error(
            node,
            path,
            code,
            f"{path} names {text}, which is not a {kind} of the playbook"
            + (f"; did you mean {close}?" if close else ""),
            f"use one of: {', '.join(known)}" if known else f"declare the {kind} first",
        )
        return None
    return text


def read_vehicle_model(
    reader: NodeReader,
    node: Node,
    path: str,
    *,
    source: str,
    name: str = "",
    extra_keys: Sequence[str] = (),
    regions: Sequence[str] | None = None,
    behaviors: Sequence[str] | None = None,
    health_sensors: Sequence[str] | None = None,
    range_code: str = "invalid-value",
) -> tuple[VehicleModel, dict[str, Entry]] | None:
    """The model written at ``node`` (a mapping) and its entries (for ``extra_keys``, which
    the caller reads), or None when it is not a mapping. Names are checked against
    ``regions``, ``behaviors`` and ``health_sensors`` when those are given (a fleet's
    vehicle type checks them against its vehicles' playbooks later). Out-of-range numbers
    are reported with ``range_code`` (the file format's code for it)."""
    entries = reader.mapping(
        node, path, path, "{speed: 2.0, fuel_capacity: 100, fuel_burn: 0.5}", null_ok=True
    )
    if entries is None:
        return None
    reader.check_keys(entries, (*MODEL_KEYS, *extra_keys), path, path)
    values: dict[str, object] = {}
    locations: list[tuple[str, SourceLocation]] = [("", node_location(node, source, path))]
    for key, entry in entries.items():
        field = join_path(path, key)
        if key in MODEL_KEYS:
            locations.append((key, node_location(entry.value, source, field)))
        if key in NUMBERS:
            number = _number(reader, entry.value, field, key, range_code)
            if number is not None:
                values[key] = number
        elif key == "burn":
            burns = reader.mapping(entry.value, field, field, "{SearchArea: 0.8}", null_ok=True)
            pairs: list[tuple[str, float]] = []
            for behavior, item in (burns or {}).items():
                item_path = join_path(field, behavior)
                if behavior_name := _name(
                    reader, item.key_node, item_path, "behavior", behaviors, "unknown-behavior"
                ):
                    rate = _number(reader, item.value, item_path, "fuel_burn", range_code)
                    if rate is not None:
                        pairs.append((behavior_name, rate))
                        locations.append(
                            (f"burn.{behavior}", node_location(item.value, source, item_path))
                        )
            values["burn"] = tuple(pairs)
        elif key == "fuel_sensor":
            values[key] = _name(
                reader, entry.value, field, "health sensor", health_sensors, "unknown-sensor"
            )
        elif key == "charging_region":
            values[key] = _name(reader, entry.value, field, "region", regions, "unknown-region")
    given = tuple(k for k in values if values[k] is not None)
    model = VehicleModel(
        **{k: v for k, v in values.items() if v is not None},  # type: ignore[arg-type]
        name=name,
        source=source,
        given=given,
        locations=tuple(locations),
    )
    return model, entries
