"""Uncertain classifiers: sensors that err, sampled with a seed (docs/evaluate.md).

A sensor of a playbook is a classifier: it reads the world and sometimes reads it wrong.
A classifier file gives, per sensor::

    classifier: camera-and-gauges      # optional name
    period: 1.0                        # seconds between two samples (continuous simulator)
    sensors:
      Target: {false_positive: 0.05, false_negative: 0.02, latency: 1, flicker: 2}
      Fuel:   {false_negative: 0.01}
    default: {false_positive: 0.0}     # optional: every sensor not listed

* ``false_positive``: the chance, at each sample where the truth is false, that a run of
  wrong (true) readings starts; ``false_negative`` the same where the truth is true.
  For a health sensor "true" means healthy, so its false positive hides a failure.
* ``latency``: the classifier reads the truth of ``latency`` samples ago (0: the current
  one): a detection comes that many samples late, and so does its end.
* ``flicker``: the mean length, in samples, of a run of wrong readings (geometric, 1: a
  single wrong reading). A run of wrong readings longer than ``confirm: k`` gets through.

One sample is one step of a scenario (:mod:`playcall.sim.discrete`) and one reading every
``period`` seconds in the continuous simulator (:mod:`playcall.sim.continuous`). A
:class:`Classifier` draws its errors from its own seeded random streams, one per sensor,
so a run is reproduced exactly by its seed.

Bad files raise :class:`~playcall.errors.InputError` naming file, line and field with a
fix (exit 2 in the CLI), like every input of playcall.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar

from yaml.nodes import MappingNode, Node, ScalarNode

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.nodereader import (
    NodeReader,
    describe,
    leaf_of,
    plain_int,
    scalar_value,
    suggest,
)
from playcall.playbook.yamlsrc import compose, read_source

CODES: dict[str, str] = {
    "classifier-shape": "the file is not a mapping with sensors",
    "classifier-unknown-key": "a key the format does not define (with a did-you-mean)",
    "classifier-duplicate-key": "a key appears twice in one mapping",
    "classifier-type": "a value has the wrong type",
    "classifier-range": "a rate outside [0, 1], a negative latency, a flicker below 1",
    "classifier-unknown-sensor": "a sensor the playbook does not declare (did-you-mean)",
}
"""The stable codes of classifier diagnostics (``Diagnostic.code``); never rename one."""

MAX_LATENCY = 1000
"""The largest ``latency:`` in samples."""

_KEYS = ("classifier", "description", "period", "sensors", "default")
_SENSOR_KEYS = ("false_positive", "false_negative", "latency", "flicker")


@dataclass(frozen=True, slots=True)
class SensorError:
    """How one sensor errs (see the module docstring); the default is a perfect sensor."""

    false_positive: float = 0.0
    false_negative: float = 0.0
    latency: int = 0
    flicker: float = 1.0

    @property
    def perfect(self) -> bool:
        return self.false_positive == 0 and self.false_negative == 0 and self.latency == 0

    def to_json(self) -> dict[str, Any]:
        return {
            "false_positive": self.false_positive,
            "false_negative": self.false_negative,
            "latency": self.latency,
            "flicker": self.flicker,
        }


PERFECT = SensorError()


@dataclass(frozen=True, slots=True)
class ClassifierModel:
    """A classifier file, validated: per-sensor errors, a default for the others, the
    sampling period of the continuous simulator."""

    sensors: tuple[tuple[str, SensorError], ...] = ()
    default: SensorError = PERFECT
    period: float = 1.0
    name: str = ""
    description: str = ""
    source: str = "<classifier>"

    def of(self, sensor: str) -> SensorError:
        for name, error in self.sensors:
            if name == sensor:
                return error
        return self.default

    def with_sensor(self, sensor: str, error: SensorError) -> ClassifierModel:
        """This model with ``sensor``'s errors replaced."""
        rest = tuple((n, e) for n, e in self.sensors if n != sensor)
        return replace(self, sensors=(*rest, (sensor, error)))

    def to_json(self) -> dict[str, Any]:
        return {
            "classifier": self.name,
            "period": self.period,
            "sensors": {name: error.to_json() for name, error in self.sensors},
            "default": self.default.to_json(),
            "source": self.source,
        }


class _SensorStream:
    """The readings of one sensor: a delay line for the latency and runs of errors."""

    def __init__(self, error: SensorError, seed: str, first: bool) -> None:
        self.error = error
        self._start = random.Random(f"{seed}/start")
        self._length = random.Random(f"{seed}/length")
        self._history: deque[bool] = deque([first] * (error.latency + 1), error.latency + 1)
        self._wrong_left = 0

    def sample(self, truth: bool) -> bool:
        self._history.append(truth)
        seen = self._history[0]
        draw = self._start.random()  # one draw per sample, whatever the state
        if self._wrong_left > 0:
            self._wrong_left -= 1
            return not seen
        rate = self.error.false_negative if seen else self.error.false_positive
        if draw < rate:
            length = 1
            stay = 1.0 - 1.0 / self.error.flicker
            while self._length.random() < stay:
                length += 1
            self._wrong_left = length - 1
            return not seen
        return seen


class Classifier:
    """The sampled readings of a set of sensors under a :class:`ClassifierModel`.

    :meth:`sample` takes the true values of the sensors and returns what the classifier
    reads (one sample); sensors without errors read the truth. ``seed`` fixes every draw;
    each sensor has its own random streams, so adding a sensor's errors does not change
    another's."""

    def __init__(self, model: ClassifierModel, seed: int | str = 0) -> None:
        self.model = model
        self.seed = seed
        self._streams: dict[str, _SensorStream] = {}
        self.samples = 0
        self.wrong = 0  # readings that differed from the truth of the same sample

    def sample(self, truth: Mapping[str, bool]) -> dict[str, bool]:
        out: dict[str, bool] = {}
        self.samples += 1
        for name, value in truth.items():
            error = self.model.of(name)
            if error.perfect:
                out[name] = bool(value)
                continue
            stream = self._streams.get(name)
            if stream is None:
                stream = _SensorStream(error, f"{self.seed}/{name}", bool(value))
                self._streams[name] = stream
            out[name] = stream.sample(bool(value))
            if out[name] != bool(value):
                self.wrong += 1
        return out


# --- reading the file -------------------------------------------------------------------


class _Reader(NodeReader):
    """A classifier file's reader: :class:`~playcall.nodereader.NodeReader` with the
    classifier's codes, and the playbook's sensors (None: not checked)."""

    codes: ClassVar[Mapping[str, str]] = {
        "wrong-type": "classifier-type",
        "duplicate-key": "classifier-duplicate-key",
        "unknown-key": "classifier-unknown-key",
        "yaml-merge-key": "classifier-unknown-key",
        "out-of-range": "classifier-range",
    }

    def __init__(self, source: str, sensors: Sequence[str] | None) -> None:
        super().__init__(source, "a classifier file")
        self.sensors = sensors

    def finite(self, node: Node, field: str, example: str) -> float | None:
        """A finite number, named in messages by its key."""
        return self.number(node, field, leaf_of(field), example, finite=True)

    def sensor_error(self, node: Node, field: str) -> SensorError | None:
        if not isinstance(node, MappingNode):
            self.error(
                node,
                field,
                "classifier-type",
                f"{field} must be a mapping of rates, not {describe(node)}",
                "write for example {false_positive: 0.05, false_negative: 0.02}",
            )
            return None
        values: dict[str, Any] = {}
        entries = self.mapping(node, field, field, "") or {}
        self.check_keys(entries, _SENSOR_KEYS, field, field)
        ok = all(key in _SENSOR_KEYS for key in entries)
        for key, entry in entries.items():
            path, value = f"{field}.{key}", entry.value
            if key not in _SENSOR_KEYS:
                continue
            if key in ("false_positive", "false_negative"):
                number = self.finite(value, path, "0.05")
                if number is None:
                    ok = False
                elif not 0.0 <= number <= 1.0:
                    self.error(
                        value,
                        path,
                        "classifier-range",
                        f"{key} is a probability per sample, from 0 to 1, not {number:g}",
                        f"write a rate such as {key}: 0.05 (5 % of the samples)",
                    )
                    ok = False
                else:
                    values[key] = number
            elif key == "latency":
                raw = plain_int(value)
                if raw is None:
                    self.error(
                        value,
                        path,
                        "classifier-type",
                        f"latency must be a whole number of samples, not {describe(value)}",
                        "write for example latency: 1 (the reading is one sample late)",
                    )
                    ok = False
                elif not 0 <= raw <= MAX_LATENCY:
                    self.error(
                        value,
                        path,
                        "classifier-range",
                        f"latency must be from 0 to {MAX_LATENCY} samples, not {raw}",
                        "write latency: 0 for a sensor without delay",
                    )
                    ok = False
                else:
                    values[key] = raw
            else:
                number = self.finite(value, path, "2")
                if number is None:
                    ok = False
                elif number < 1.0:
                    self.error(
                        value,
                        path,
                        "classifier-range",
                        f"flicker is the mean length of a run of wrong readings, at least 1 "
                        f"sample, not {number:g}",
                        "write flicker: 1 (single wrong readings) or more",
                    )
                    ok = False
                else:
                    values[key] = number
        return SensorError(**values) if ok else None


def parse_classifier(
    text: str, source: str = "<classifier>", *, sensors: Sequence[str] | None = None
) -> ClassifierModel:
    """Parse and validate a classifier file; ``sensors`` (the playbook's sensor names)
    lets it check the names. Raises InputError with every problem found."""
    composed = compose(text, source)
    if composed.error is not None:
        raise InputError([composed.error])
    root = composed.root
    reader = _Reader(source, sensors)
    if not isinstance(root, MappingNode):
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(source, 1, 1, ""),
                    "a classifier file must be a mapping with `sensors:`",
                    "start with `sensors: {Target: {false_positive: 0.05}}`",
                    "classifier-shape",
                )
            ]
        )
    top = reader.mapping(root, "", "the classifier", "") or {}
    reader.check_keys(top, _KEYS, "", "the classifier")
    fields = {key: entry.value for key, entry in top.items() if key in _KEYS}
    name = description = ""
    for key in ("classifier", "description"):
        if key in fields:
            text_node = fields[key]
            value = scalar_value(text_node) if isinstance(text_node, ScalarNode) else None
            if not isinstance(value, str):
                reader.error(
                    text_node,
                    key,
                    "classifier-type",
                    f"{key} must be text, not {describe(text_node)}",
                    f'write {key}: "..."',
                )
            elif key == "classifier":
                name = value
            else:
                description = value
    period = 1.0
    if "period" in fields:
        number = reader.finite(fields["period"], "period", "1.0")
        if number is not None and number <= 0:
            reader.error(
                fields["period"],
                "period",
                "classifier-range",
                f"period is the time between two samples, positive, not {number:g}",
                "write period: 1.0 (one reading a second)",
            )
        elif number is not None:
            period = number
    default = PERFECT
    if "default" in fields:
        found = reader.sensor_error(fields["default"], "default")
        default = found if found is not None else PERFECT
    errors: list[tuple[str, SensorError]] = []
    sensors_node = fields.get("sensors")
    if sensors_node is None:
        if "default" not in fields:
            reader.error(
                SourceLocation(source, 1, 1),
                "sensors",
                "classifier-shape",
                "missing `sensors`: the classifier says nothing about any sensor",
                "add `sensors: {SENSOR: {false_positive: 0.05}}` (or a `default:`)",
            )
    elif not isinstance(sensors_node, MappingNode):
        reader.error(
            sensors_node,
            "sensors",
            "classifier-type",
            f"sensors must be a mapping of sensor names, not {describe(sensors_node)}",
            "write `sensors: {Target: {false_positive: 0.05}}`",
        )
    else:
        listed = reader.mapping(sensors_node, "sensors", "sensors", "") or {}
        for sensor, item in listed.items():
            key_node, entry, field = item.key_node, item.value, f"sensors.{sensor}"
            if sensors is not None and sensor not in sensors:
                close = suggest(sensor, sensors)
                message = f"unknown sensor '{sensor}'" + (
                    f"; did you mean '{close}'?" if close else ""
                )
                message += f" (the playbook's sensors: {', '.join(sensors) or 'none'})"
                reader.error(
                    key_node,
                    field,
                    "classifier-unknown-sensor",
                    message,
                    f"write '{close}'" if close else "use one of the playbook's sensors",
                )
                continue
            found = reader.sensor_error(entry, field)
            if found is not None:
                errors.append((sensor, found))
    if reader.errors:
        raise InputError(reader.errors)
    return ClassifierModel(tuple(errors), default, period, name, description, source)


def load_classifier(path: str | Path, *, sensors: Sequence[str] | None = None) -> ClassifierModel:
    """Read and validate the classifier file at ``path`` (see :func:`parse_classifier`)."""
    file = Path(path)
    return parse_classifier(read_source(file, "classifier"), str(file), sensors=sensors)


__all__ = [
    "CODES",
    "PERFECT",
    "Classifier",
    "ClassifierModel",
    "SensorError",
    "load_classifier",
    "parse_classifier",
]
