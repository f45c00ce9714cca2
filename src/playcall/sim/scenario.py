"""Scenario files: the operator's play calls and the world's sensor changes over steps.

::

    title: "Fig. 2: TrackTargetBC, no target"     # optional
    playbook: ../playbook.yaml                     # optional, relative to this file
    steps: 24                                      # number of reaction steps
    events:
      - {at: 0, call: TrackTargetBC}               # the operator calls a play
      - {at: 5, set: {Target: true}}               # the world changes sensors
      - {at: 20, call: null}                       # the operator cancels the play
      - {at: 22, set: {SearchForest: true}}        # a play's command, set directly

Semantics (docs/runtime.md): the controller starts in its initial state (no play, mission
sensors false, health sensors true, in the start region). Steps are numbered from 0; at
step t the environment's inputs are the world after every event with ``at <= t``, and
the vehicle answers with its outputs for step t. One play is called at a time: a call
replaces the previous one. ``set`` may also name a play: it turns that play's command on
or off and leaves the others alone, so setting a second play on while one is called
breaks assumption (5) (to test the executor's fallback).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.playbook.yamlsrc import compose, describe, node_location, scalar_value


@dataclass(frozen=True, slots=True)
class ScenarioEvent:
    at: int
    call: str | None = None  # a command, or None when the event cancels the play
    has_call: bool = False
    set: tuple[tuple[str, bool], ...] = ()
    location: SourceLocation | None = None


@dataclass(frozen=True, slots=True)
class Scenario:
    title: str
    steps: int
    events: tuple[ScenarioEvent, ...]
    playbook: Path | None = None
    source: str = "<scenario>"


_KEYS = {"title", "playbook", "steps", "events", "description"}
_EVENT_KEYS = {"at", "call", "set"}


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source
        self.errors: list[Diagnostic] = []

    def error(self, node: Node, field: str, message: str, fix: str, code: str) -> None:
        self.errors.append(Diagnostic(node_location(node, self.source, field), message, fix, code))


def parse_scenario(
    text: str,
    source: str = "<scenario>",
    *,
    commands: tuple[str, ...] | None = None,
    sensors: tuple[str, ...] | None = None,
) -> Scenario:
    """Parse and validate a scenario; ``commands``/``sensors`` (from the playbook) let it
    check every name. Raises InputError with every problem found."""
    composed = compose(text, source)
    if composed.error is not None:
        raise InputError([composed.error])
    root = composed.root
    reader = _Reader(source)
    if not isinstance(root, MappingNode):
        where = SourceLocation(source, 1, 1, "")
        raise InputError(
            [
                Diagnostic(
                    where,
                    "a scenario must be a mapping with steps and events",
                    "start with `steps: N` and `events: [...]`",
                    "scenario-shape",
                )
            ]
        )
    fields: dict[str, Node] = {}
    for key_node, value in root.value:
        key = str(key_node.value)
        if key not in _KEYS:
            reader.error(
                key_node,
                key,
                f"unknown key {key!r}",
                f"use one of {', '.join(sorted(_KEYS))}",
                "scenario-unknown-key",
            )
        fields[key] = value
    title = ""
    if "title" in fields and isinstance(fields["title"], ScalarNode):
        title = str(fields["title"].value)
    steps = 0
    if "steps" not in fields:
        reader.errors.append(
            Diagnostic(
                SourceLocation(source, 1, 1, "steps"),
                "missing `steps`",
                "add `steps: N`, the number of steps to simulate",
                "scenario-missing",
            )
        )
    else:
        node = fields["steps"]
        value = scalar_value(node) if isinstance(node, ScalarNode) else None
        if not isinstance(value, int) or isinstance(value, bool) or value < 1 or value > 100000:
            reader.error(
                node,
                "steps",
                f"steps must be a positive integer, not {describe(node)}",
                "write for example `steps: 24`",
                "scenario-type",
            )
        else:
            steps = value
    playbook = None
    if "playbook" in fields and isinstance(fields["playbook"], ScalarNode):
        base = Path(source).parent if source != "<scenario>" else Path(".")
        playbook = base / str(fields["playbook"].value)
    events: list[ScenarioEvent] = []
    events_node = fields.get("events")
    if events_node is not None and not isinstance(events_node, SequenceNode):
        reader.error(
            events_node,
            "events",
            f"events must be a list, not {describe(events_node)}",
            "write `events: [{at: 0, call: PLAY}, ...]`",
            "scenario-type",
        )
    elif events_node is not None:
        for index, item in enumerate(events_node.value):
            event = _event(reader, item, index, steps, commands, sensors)
            if event is not None:
                events.append(event)
    if reader.errors:
        raise InputError(reader.errors)
    events.sort(key=lambda e: e.at)
    return Scenario(title, steps, tuple(events), playbook, source)


def _event(
    reader: _Reader,
    item: Node,
    index: int,
    steps: int,
    commands: tuple[str, ...] | None,
    sensors: tuple[str, ...] | None,
) -> ScenarioEvent | None:
    field = f"events[{index}]"
    if not isinstance(item, MappingNode):
        reader.error(
            item,
            field,
            f"an event must be a mapping, not {describe(item)}",
            "write `{at: 5, set: {Target: true}}` or `{at: 0, call: PLAY}`",
            "scenario-type",
        )
        return None
    parts: dict[str, Node] = {}
    for key_node, value in item.value:
        key = str(key_node.value)
        if key not in _EVENT_KEYS:
            reader.error(
                key_node,
                f"{field}.{key}",
                f"unknown event key {key!r}",
                "an event has `at` and `call` and/or `set`",
                "scenario-unknown-key",
            )
        parts[key] = value
    at_node = parts.get("at")
    at = scalar_value(at_node) if isinstance(at_node, ScalarNode) else None
    if at_node is None or not isinstance(at, int) or isinstance(at, bool) or at < 0:
        reader.error(
            at_node or item,
            f"{field}.at",
            "an event needs `at`, a step number >= 0",
            "write `at: 5`",
            "scenario-type",
        )
        return None
    if steps and at >= steps:
        reader.error(
            at_node,
            f"{field}.at",
            f"step {at} is past the end (steps: {steps})",
            f"use a step below {steps} or raise `steps`",
            "scenario-range",
        )
    call: str | None = None
    has_call = "call" in parts
    if has_call:
        call_node = parts["call"]
        value = scalar_value(call_node) if isinstance(call_node, ScalarNode) else "?"
        if value is None:
            call = None
        elif not isinstance(value, str):
            reader.error(
                call_node,
                f"{field}.call",
                f"call must be a play name, not {describe(call_node)}",
                "write `call: PLAY` or `call: null` to cancel",
                "scenario-type",
            )
        else:
            call = value
            if commands is not None and value not in commands:
                reader.error(
                    call_node,
                    f"{field}.call",
                    f"unknown play {value!r}",
                    f"plays are: {', '.join(commands)}",
                    "scenario-unknown-play",
                )
    settings: list[tuple[str, bool]] = []
    if "set" in parts:
        set_node = parts["set"]
        if not isinstance(set_node, MappingNode):
            reader.error(
                set_node,
                f"{field}.set",
                f"set must be a mapping, not {describe(set_node)}",
                "write `set: {Target: true}`",
                "scenario-type",
            )
        else:
            for key_node, value_node in set_node.value:
                name = str(key_node.value)
                value = scalar_value(value_node) if isinstance(value_node, ScalarNode) else None
                settable = (*sensors, *(commands or ())) if sensors is not None else None
                if settable is not None and name not in settable:
                    plays = f"; plays are: {', '.join(commands)}" if commands else ""
                    reader.error(
                        key_node,
                        f"{field}.set.{name}",
                        f"unknown sensor {name!r}",
                        f"sensors are: {', '.join(sensors or ()) or 'none'}{plays}",
                        "scenario-unknown-sensor",
                    )
                if not isinstance(value, bool):
                    reader.error(
                        value_node,
                        f"{field}.set.{name}",
                        f"a sensor value must be true or false, not {describe(value_node)}",
                        "write true or false",
                        "scenario-type",
                    )
                    continue
                settings.append((name, value))
    if not has_call and "set" not in parts:
        reader.error(
            item,
            field,
            "an event must `call` a play or `set` sensors",
            "add `call: PLAY` or `set: {SENSOR: true}`",
            "scenario-empty-event",
        )
    return ScenarioEvent(at, call, has_call, tuple(settings), node_location(item, reader.source))


def load_scenario(
    path: str | Path,
    *,
    commands: tuple[str, ...] | None = None,
    sensors: tuple[str, ...] | None = None,
) -> Scenario:
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(file)),
                    f"cannot read the scenario: {error.strerror}",
                    "check the path",
                    "file-unreadable",
                )
            ]
        ) from None
    return parse_scenario(text, str(file), commands=commands, sensors=sensors)
