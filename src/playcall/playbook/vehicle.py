"""Read a vehicle model (:class:`~playcall.playbook.model.VehicleModel`) from YAML nodes.

One reader for both places a model is written: a playbook's ``vehicle:`` section and a
fleet file's ``vehicle_types:`` (docs/derive.md, docs/fleet.md). Every problem is
reported through the caller's :class:`~playcall.nodereader.NodeReader`, with the
file, line, column, field path and a fix, like the rest of the file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from yaml.nodes import MappingNode, Node, ScalarNode

from playcall.errors import InputError, SourceLocation
from playcall.limits import read_text
from playcall.nodereader import (
    STR_TAG,
    Entry,
    NodeReader,
    join_path,
    node_location,
    plain_number,
    scalar_text,
    suggest,
)
from playcall.playbook.model import VehicleModel

__all__ = [
    "MODEL_KEYS",
    "NUMBERS",
    "THRESHOLDS_FORMAT",
    "THRESHOLDS_VERSION",
    "read_vehicle_model",
]

THRESHOLDS_FORMAT = "playcall-fuel-thresholds"
"""The ``format`` of the file ``playcall derive -o FILE`` writes (docs/derive.md)."""

THRESHOLDS_VERSION = 1
"""Its ``version``."""

CHECKED = ("speed", "fuel_capacity", "fuel_burn", "margin", "refuel_rate")
"""The model's numbers a thresholds file is derived from: when the playbook's
``vehicle:`` sets one to another value than the file records, the file is stale."""

Warn = Callable[[Node, str, str, str, str], None]
"""How a reader reports a warning: node, field path, code, message, fix."""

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

MODEL_KEYS: tuple[str, ...] = (
    *NUMBERS,
    "burn",
    "fuel_sensor",
    "charging_region",
    "fuel_thresholds",
)
"""The keys of a vehicle model."""


def _number(reader: NodeReader, node: Node, path: str, key: str, code: str) -> float | None:
    """The number ``key`` of a vehicle model, in the range :data:`NUMBERS` gives it (out of
    range: a ``code`` error that says what the number is)."""
    low, high, strict, example, what = NUMBERS.get(key, (0.0, None, False, "1.0", "a rate"))
    leaf = path.rsplit(".", 1)[-1]
    number = reader.number(node, path, path, example)
    if number is None:
        return None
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
    text = reader.name(node, path, path, known[0] if known else "Fuel")
    if text is None:
        return None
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


def _threshold_value(value: object) -> float | None:
    """A fuel amount of a thresholds file's JSON: a finite number, at least 0."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    number = float(value)
    return number if math.isfinite(number) and number >= 0 else None


def _inline_thresholds(
    reader: NodeReader, node: MappingNode, path: str, regions: Sequence[str] | None, code: str
) -> tuple[tuple[str, float], ...]:
    pairs: list[tuple[str, float]] = []
    for region, item in (reader.mapping(node, path, path, "{R_CS: 0.2, R_F: 9.3}") or {}).items():
        item_path = join_path(path, region)
        name = _name(reader, item.key_node, item_path, "region", regions, "unknown-region")
        number = _threshold_value(plain_number(item.value))
        if number is None:
            reader.error(
                item.value,
                item_path,
                code,
                f"{item_path} must be a non-negative number of fuel units",
                f"{region}: 9.3 (or write the file playcall derive -o FILE writes)",
            )
        elif name is not None:
            pairs.append((name, number))
    return tuple(pairs)


def _file_thresholds(
    reader: NodeReader,
    node: ScalarNode,
    path: str,
    source: str,
    playbook: str | None,
    regions: Sequence[str] | None,
    given: dict[str, object],
    warn: Warn | None,
) -> tuple[tuple[str, float], ...] | None:
    """The thresholds of the file ``playcall derive -o FILE`` wrote, named at ``node``
    (relative to the playbook's folder), checked against the playbook."""
    text = scalar_text(node)
    folder = Path(source).parent if source and not source.startswith("<") else Path()
    file = Path(text) if Path(text).is_absolute() else folder / text
    rerun = f"run playcall derive {source} -o {text}"
    try:
        doc: Any = json.loads(read_text(file, "fuel thresholds", 1 << 20))
    except InputError as error:
        message = error.diagnostics[0].message if error.diagnostics else str(error)
        reader.error(node, path, "thresholds-file", f"{path}: {message} ({file})", rerun)
        return None
    except ValueError as error:
        reader.error(
            node, path, "thresholds-file", f"{path}: {file} is not JSON ({error})", rerun
        )
        return None
    if (
        not isinstance(doc, dict)
        or doc.get("format") != THRESHOLDS_FORMAT
        or doc.get("version") != THRESHOLDS_VERSION
    ):
        reader.error(
            node,
            path,
            "thresholds-file",
            f"{path}: {file} is not a fuel thresholds file of version {THRESHOLDS_VERSION} "
            f"(format {THRESHOLDS_FORMAT})",
            rerun,
        )
        return None
    if playbook is not None and doc.get("playbook") != playbook:
        reader.error(
            node,
            path,
            "thresholds-file",
            f"{path}: {file} was derived for playbook {doc.get('playbook')}, not {playbook}",
            rerun,
        )
        return None
    if doc.get("ok") is not True:
        reader.error(
            node,
            path,
            "thresholds-file",
            f"{path}: the derivation in {file} found that the fuel sensor cannot work "
            "(its problems), so its thresholds are not safe to fly with",
            f"fix the problems playcall derive {source} names, then {rerun}",
        )
        return None
    table = doc.get("thresholds")
    pairs: list[tuple[str, float]] = []
    bad: list[str] = []
    for region, value in (table.items() if isinstance(table, dict) else ()):
        number = _threshold_value(value)
        if not isinstance(region, str) or number is None:
            bad.append(f"{region}: {value!r}")
        elif regions is not None and region not in regions:
            bad.append(f"{region} (not a region of the playbook)")
        else:
            pairs.append((region, number))
    if bad or not isinstance(table, dict) or not pairs:
        reader.error(
            node,
            path,
            "thresholds-file",
            f"{path}: the thresholds of {file} are not a mapping of the playbook's regions "
            "to non-negative fuel amounts" + (f" ({', '.join(bad)})" if bad else ""),
            rerun,
        )
        return None
    model = doc.get("model")
    recorded: dict[str, Any] = model if isinstance(model, dict) else {}
    stale: list[str] = []
    for key in CHECKED:
        then, now = recorded.get(key), given.get(key)
        if isinstance(then, int | float) and isinstance(now, float) and abs(then - now) > 1e-12:
            stale.append(f"{key} {then:g} (now {now:g})")
    if stale and warn is not None:
        warn(
            node,
            path,
            "stale-fuel-thresholds",
            f"{file} was derived for {', '.join(stale)}: its thresholds may be too low",
            rerun,
        )
    return tuple(pairs)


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
    playbook: str | None = None,
    warn: Warn | None = None,
) -> tuple[VehicleModel, dict[str, Entry]] | None:
    """The model written at ``node`` (a mapping) and its entries (for ``extra_keys``, which
    the caller reads), or None when it is not a mapping. Names are checked against
    ``regions``, ``behaviors`` and ``health_sensors`` when those are given (a fleet's
    vehicle type checks them against its vehicles' playbooks later). Out-of-range numbers
    are reported with ``range_code`` (the file format's code for it).

    ``fuel_thresholds`` is either a mapping of regions to fuel amounts or the name of the
    file ``playcall derive -o FILE`` wrote (relative to ``source``'s folder), which must
    have been derived for ``playbook`` (when given) without problems; ``warn`` hears
    about a file derived for other numbers than the model's."""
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
    if (written := entries.get("fuel_thresholds")) is not None:
        field = join_path(path, "fuel_thresholds")
        table: tuple[tuple[str, float], ...] | None = None
        if isinstance(written.value, MappingNode):
            table = _inline_thresholds(reader, written.value, field, regions, range_code)
        elif isinstance(written.value, ScalarNode) and written.value.tag == STR_TAG:
            table = _file_thresholds(
                reader, written.value, field, source, playbook, regions, values, warn
            )
            if table is not None:
                values["thresholds_source"] = scalar_text(written.value)
        else:
            reader.wrong_type(written.value, field, field, "mapping", "fuel.json")
        if table is not None:
            values["fuel_thresholds"] = table
    given = tuple(k for k in values if values[k] is not None)
    model = VehicleModel(
        **{k: v for k, v in values.items() if v is not None},  # type: ignore[arg-type]
        name=name,
        source=source,
        given=given,
        locations=tuple(locations),
    )
    return model, entries
