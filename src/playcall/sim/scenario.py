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
    expect:                                        # optional: what the vehicle must do
      - {by: 3, region: R_BC}                      # (playcall.sim.expect, docs/testing.md)
      - {never: fallback}
    classifier: ../camera.yaml                     # optional: sensors that err (docs/evaluate.md)
    seed: 7                                        # optional: the classifier's draws

With a ``classifier:`` the events set the world's *true* sensor values and the controller
reads them through the classifier (:mod:`playcall.sim.classifier`), one sample per step,
drawn with ``seed`` (default 0): the same file and seed give the same run.

Semantics (docs/runtime.md): the controller starts in its initial state (no play, mission
sensors false, health sensors true, in the start region). Steps are numbered from 0; at
step t the environment's inputs are the world after every event with ``at <= t``, and
the vehicle answers with its outputs for step t. One play is called at a time: a call
replaces the previous one (two calls at one step: the later one in the file wins, with a
warning). ``set`` may also name a play: it turns that play's command on or off and leaves
the others alone, so setting a second play on while one is called breaks assumption (5)
(to test the executor's fallback).

:func:`dump_scenario` writes a scenario back as text that :func:`parse_scenario` reads
as the same scenario (``playcall explain --scenario`` and the stepper's ``save`` use it).

Why one module of this size: a scenario file's reader, its validation against the
controller's vocabulary and its writer (``dump_scenario``) share the event types.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.limits import LIMITS_DOC, MAX_SCENARIO_STEPS
from playcall.nodereader import (
    NodeReader,
    describe,
    node_location,
    plain_int,
    scalar_value,
    suggest,
)
from playcall.playbook.yamlsrc import compose, read_source
from playcall.sim.classifier import ClassifierModel, load_classifier
from playcall.sim.expect import (
    Expectation,
    Vocabulary,
    read_expectations,
    unknown_name,
    yaml_quoted,
    yaml_scalar,
)

CODES: dict[str, str] = {
    "scenario-shape": "the file is not a mapping with steps and events",
    "scenario-missing": "a required key (steps) is missing",
    "scenario-unknown-key": "a key the format does not define (with a did-you-mean)",
    "scenario-duplicate-key": "a key appears twice in one mapping",
    "scenario-type": "a value has the wrong type",
    "scenario-range": "a step number is negative or past the end",
    "scenario-empty-event": "an event neither calls a play nor sets a sensor",
    "scenario-unknown-play": "a play the playbook does not define (with a did-you-mean)",
    "scenario-unknown-sensor": "a sensor the playbook does not define (with a did-you-mean)",
    "scenario-unknown-region": "a region the playbook does not define (with a did-you-mean)",
    "scenario-unknown-behavior": "a behavior the playbook does not define (did-you-mean)",
    "scenario-unknown-goal": "a goal that is no play, contingency or guarantee N",
    "scenario-unknown-kind": "an event kind that the executor does not report",
    "scenario-expect-shape": "an expectation without a mode, with two, or without a condition",
    "scenario-playbook": "the `playbook:` key names no readable file",
    "scenario-classifier": "the `classifier:` key names no readable file",
}
"""The stable codes of scenario diagnostics (``Diagnostic.code``); never rename one."""

WARNING_CODES: dict[str, str] = {
    "scenario-two-calls": "two events call a play at the same step (the later one wins)",
}


@dataclass(frozen=True, slots=True)
class ScenarioEvent:
    """What changes at step ``at``: the play called (``has_call``; ``call`` None cancels)
    and sensors (or play commands) set to a value."""

    at: int
    call: str | None = None  # a command, or None when the event cancels the play
    has_call: bool = False
    set: tuple[tuple[str, bool], ...] = ()
    location: SourceLocation | None = None


@dataclass(frozen=True, slots=True)
class Scenario:
    """A parsed scenario file. ``playbook`` is the ``playbook:`` key resolved against the
    file's folder (None without the key), ``playbook_ref`` the key as written and
    ``playbook_location`` where; ``expect`` the expectations; ``warnings`` diagnostics
    that do not stop the run (rendered like errors, as warnings)."""

    title: str
    steps: int
    events: tuple[ScenarioEvent, ...]
    playbook: Path | None = None
    source: str = "<scenario>"
    expect: tuple[Expectation, ...] = ()
    warnings: tuple[Diagnostic, ...] = ()
    description: str = ""
    playbook_ref: str | None = None
    playbook_location: SourceLocation | None = None
    classifier: ClassifierModel | None = None
    classifier_ref: str | None = None
    seed: int = 0


_KEYS = ("title", "description", "playbook", "steps", "events", "expect", "classifier", "seed")
_EVENT_KEYS = ("at", "call", "set")


class _Reader(NodeReader):
    """A scenario's reader: :class:`~playcall.nodereader.NodeReader` with the scenario's
    codes."""

    codes: ClassVar[Mapping[str, str]] = {
        "wrong-type": "scenario-type",
        "duplicate-key": "scenario-duplicate-key",
        "unknown-key": "scenario-unknown-key",
        "yaml-merge-key": "scenario-unknown-key",
    }

    def __init__(self, source: str) -> None:
        super().__init__(source, "a scenario")


def parse_scenario(
    text: str,
    source: str = "<scenario>",
    *,
    commands: tuple[str, ...] | None = None,
    sensors: tuple[str, ...] | None = None,
    vocabulary: Vocabulary | None = None,
) -> Scenario:
    """Parse and validate a scenario. ``vocabulary`` (:meth:`Vocabulary.of` the playbook's
    spec) lets it check every name: plays, sensors, and the regions, behaviors and goals of
    ``expect``; ``commands``/``sensors`` alone check the events' names only. Raises
    InputError with every problem found."""
    if vocabulary is not None:
        commands, sensors = vocabulary.commands, vocabulary.sensors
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
    top = reader.mapping(root, "", "the scenario", "") or {}
    reader.check_keys(top, _KEYS, "", "a scenario")
    fields = {key: entry.value for key, entry in top.items()}
    title = _text(reader, fields, "title")
    description = _text(reader, fields, "description")
    steps = 0
    if "steps" not in fields:
        reader.error(
            SourceLocation(source, 1, 1),
            "steps",
            "scenario-missing",
            "missing `steps`",
            "add `steps: N`, the number of steps to simulate",
        )
    else:
        node = fields["steps"]
        count = plain_int(node)
        if count is None or count < 1:
            reader.error(
                node,
                "steps",
                "scenario-type",
                f"steps must be a positive integer, not {describe(node)}",
                "write for example `steps: 24`",
            )
        elif count > MAX_SCENARIO_STEPS:
            reader.error(
                node,
                "steps",
                "scenario-range",
                f"steps: {count} is more than {MAX_SCENARIO_STEPS}, the limit ({LIMITS_DOC})",
                "simulate fewer steps, e.g. `steps: 1000`",
            )
        else:
            steps = count
    playbook = None
    playbook_ref = None
    playbook_location = None
    if "playbook" in fields:
        node = fields["playbook"]
        if (found := _path(reader, node, "playbook", "playbook", "../playbook.yaml")) is not None:
            playbook_ref, playbook = found
            playbook_location = node_location(node, source, "playbook")
    events: list[ScenarioEvent] = []
    events_node = fields.get("events")
    if events_node is not None and not isinstance(events_node, SequenceNode):
        reader.error(
            events_node,
            "events",
            "scenario-type",
            f"events must be a list, not {describe(events_node)}",
            "write `events: [{at: 0, call: PLAY}, ...]`",
        )
    elif events_node is not None:
        for index, item in enumerate(events_node.value):
            event = _event(reader, item, index, steps, commands, sensors)
            if event is not None:
                events.append(event)
    expect: tuple[Expectation, ...] = ()
    if "expect" in fields:
        expect, problems = read_expectations(fields["expect"], source, steps, vocabulary)
        reader.errors.extend(problems)
    classifier: ClassifierModel | None = None
    classifier_ref: str | None = None
    if "classifier" in fields:
        node = fields["classifier"]
        found = _path(reader, node, "classifier", "classifier file", "../camera.yaml")
        if found is not None:
            value, file = found
            if not file.is_file():
                reader.error(
                    node,
                    "classifier",
                    "scenario-classifier",
                    f"classifier {value!r} does not exist: resolved against the scenario's "
                    f"folder it is {file}",
                    "the path is relative to the scenario file's folder; write the "
                    "classifier file's path from there",
                )
            else:
                try:
                    classifier = load_classifier(file, sensors=sensors)
                    classifier_ref = value
                except InputError as error:
                    reader.errors.extend(error.diagnostics)
    seed = 0
    if "seed" in fields:
        node = fields["seed"]
        number = plain_int(node)
        if number is None:
            reader.error(
                node,
                "seed",
                "scenario-type",
                f"seed must be a whole number, not {describe(node)}",
                "write for example `seed: 7`",
            )
        else:
            seed = number
    if reader.errors:
        raise InputError(reader.errors)
    events.sort(key=lambda e: e.at)
    reader.warnings.extend(_two_calls(events, source))
    return Scenario(
        title,
        steps,
        tuple(events),
        playbook,
        source,
        expect,
        tuple(w.as_warning() for w in reader.warnings),
        description,
        playbook_ref,
        playbook_location,
        classifier,
        classifier_ref,
        seed,
    )


def _path(
    reader: _Reader, node: Node, key: str, what: str, example: str
) -> tuple[str, Path] | None:
    """The path ``key`` as written and resolved against the scenario's folder."""
    value = scalar_value(node) if isinstance(node, ScalarNode) else None
    if not isinstance(value, str) or not value.strip():
        reader.error(
            node,
            key,
            "scenario-type",
            f"{key} must be a path, not {describe(node)}",
            f"write the {what}'s path relative to this file, e.g. `{key}: {example}`",
        )
        return None
    base = Path(reader.source).parent if reader.source != "<scenario>" else Path(".")
    return value, Path(os.path.normpath(base / value))


def _text(reader: _Reader, fields: dict[str, Node], key: str) -> str:
    node = fields.get(key)
    if node is None:
        return ""
    value = scalar_value(node) if isinstance(node, ScalarNode) else None
    if value is None:
        return ""
    if not isinstance(value, str | int | float) or isinstance(value, bool):
        reader.error(
            node,
            key,
            "scenario-type",
            f"{key} must be text, not {describe(node)}",
            f'write `{key}: "..."`',
        )
        return ""
    return str(value)


def _two_calls(events: list[ScenarioEvent], source: str) -> list[Diagnostic]:
    """A warning for every step with more than one call (only the last one counts)."""
    out: list[Diagnostic] = []
    by_step: dict[int, list[ScenarioEvent]] = {}
    for event in events:
        if event.has_call:
            by_step.setdefault(event.at, []).append(event)
    for at, calls in sorted(by_step.items()):
        if len(calls) < 2:
            continue
        lines = [str(e.location.line) for e in calls if e.location is not None]
        last = calls[-1]
        kept = last.call if last.call is not None else "null"
        where = last.location or SourceLocation(source)
        out.append(
            Diagnostic(
                SourceLocation(where.file, where.line, where.column, "events"),
                f"{len(calls)} calls at step {at} (lines {', '.join(lines)}): one play is "
                f"called at a time, so only the last one, `call: {kept}`, counts",
                "keep one call per step: remove the others, or move them to other steps",
                "scenario-two-calls",
            )
        )
    return out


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
            "scenario-type",
            f"an event must be a mapping, not {describe(item)}",
            "write `{at: 5, set: {Target: true}}` or `{at: 0, call: PLAY}`",
        )
        return None
    entries = reader.mapping(item, field, "an event", "") or {}
    reader.check_keys(entries, _EVENT_KEYS, field, "an event")
    parts = {key: entry.value for key, entry in entries.items()}
    at_node = parts.get("at")
    at = plain_int(at_node) if at_node is not None else None
    if at_node is None or at is None:
        reader.error(
            at_node or item,
            f"{field}.at",
            "scenario-type",
            "an event needs `at`, a step number >= 0"
            + (f", not {describe(at_node)}" if at_node is not None else ""),
            "write the step it happens at, e.g. `at: 5` (steps count from 0)",
        )
        return None
    if at < 0:
        reader.error(
            at_node,
            f"{field}.at",
            "scenario-range",
            f"`at: {at}` is before the first step (steps count from 0)",
            "write `at: 0` for something true from the first step on, or a later step",
        )
    elif steps and at >= steps:
        reader.error(
            at_node,
            f"{field}.at",
            "scenario-range",
            f"step {at} is past the end (steps: {steps}, the last is {steps - 1})",
            f"use a step below {steps} or raise `steps`",
        )
    call: str | None = None
    has_call = "call" in parts
    if has_call:
        call_node = parts["call"]
        value = scalar_value(call_node) if isinstance(call_node, ScalarNode) else "?"
        if value is None:
            call = None
        elif not isinstance(value, str) or not isinstance(call_node, ScalarNode):
            reader.error(
                call_node,
                f"{field}.call",
                "scenario-type",
                f"call must be a play name, not {describe(call_node)}",
                "write `call: PLAY` or `call: null` to cancel",
            )
        else:
            call = value
            if commands is not None and value not in commands:
                message, fix = unknown_name("play", value, commands)
                reader.error(
                    call_node,
                    f"{field}.call",
                    "scenario-unknown-play",
                    message,
                    fix + ", or `call: null` to cancel",
                )
    settings: list[tuple[str, bool]] = []
    if "set" in parts:
        set_node = parts["set"]
        if not isinstance(set_node, MappingNode):
            reader.error(
                set_node,
                f"{field}.set",
                "scenario-type",
                f"set must be a mapping, not {describe(set_node)}",
                "write `set: {Target: true}`",
            )
        else:
            settings_entries = reader.mapping(set_node, f"{field}.set", "`set`", "") or {}
            for name, entry in settings_entries.items():
                key_node, value_node = entry.key_node, entry.value
                value = scalar_value(value_node) if isinstance(value_node, ScalarNode) else None
                if sensors is not None:
                    settable = (*sensors, *(commands or ()))
                    if name not in settable:
                        close = suggest(name, settable)
                        message = f"unknown sensor '{name}'"
                        if close:
                            message += f"; did you mean '{close}'?"
                        message += f" (sensors are: {', '.join(sensors) or 'none'}"
                        if commands:
                            message += f"; plays are: {', '.join(commands)}"
                        message += ")"
                        fix = f"write '{close}'" if close else "use one of the playbook's sensors"
                        fix += " (`set` may also name a play, to turn its command on or off)"
                        reader.error(
                            key_node, f"{field}.set.{name}", "scenario-unknown-sensor", message, fix
                        )
                if not isinstance(value, bool):
                    reader.error(
                        value_node,
                        f"{field}.set.{name}",
                        "scenario-type",
                        f"a sensor value must be true or false, not {describe(value_node)}",
                        f"write `{name}: true` or `{name}: false`",
                    )
                    continue
                settings.append((name, value))
    if not has_call and "set" not in parts:
        reader.error(
            item,
            field,
            "scenario-empty-event",
            "an event must `call` a play or `set` sensors",
            "add `call: PLAY` or `set: {SENSOR: true}`",
        )
    return ScenarioEvent(at, call, has_call, tuple(settings), node_location(item, reader.source))


def _read_text(file: Path) -> str:
    """The scenario's text; a missing, unreadable, non-regular (FIFO, device), too large
    (over 1 MiB) or non-UTF-8 file is an InputError (playcall.limits.read_text)."""
    return read_source(file, "scenario")


def load_scenario(
    path: str | Path,
    *,
    commands: tuple[str, ...] | None = None,
    sensors: tuple[str, ...] | None = None,
    vocabulary: Vocabulary | None = None,
) -> Scenario:
    """Read and validate the scenario file at ``path`` (see :func:`parse_scenario`)."""
    file = Path(path)
    return parse_scenario(
        _read_text(file), str(file), commands=commands, sensors=sensors, vocabulary=vocabulary
    )


def scenario_playbook(scenario: Scenario) -> Path:
    """The playbook of a scenario: the file its ``playbook:`` key names (relative to the
    scenario's folder), else, for a scenario in a folder named ``scenarios``, the
    ``playbook.yaml`` beside that folder.

    Raises InputError at the key (file, line, field) when the key names no file, with the
    path it was resolved to, or at the top of the file when there is no playbook."""
    if scenario.playbook is None or scenario.playbook_ref is None:
        folder = Path(scenario.source).parent
        beside = folder.parent / "playbook.yaml"
        if folder.name == "scenarios" and beside.is_file():
            return beside
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(scenario.source, 1, 1, "playbook"),
                    "the scenario names no playbook",
                    "add `playbook: PATH` (relative to the scenario file, e.g. "
                    "`playbook: ../playbook.yaml`), or pass the playbook first: "
                    "`playcall simulate PLAYBOOK SCENARIO`",
                    "scenario-playbook",
                )
            ]
        )
    where = scenario.playbook_location or SourceLocation(scenario.source, 0, 0, "playbook")
    if not scenario.playbook.is_file():
        what = "is a folder" if scenario.playbook.is_dir() else "does not exist"
        folder = Path(scenario.source).parent
        parent = scenario.playbook.parent
        near = sorted(p.name for p in parent.glob("*.y*ml")) if parent.is_dir() else []
        close = suggest(scenario.playbook.name, near)
        message = (
            f"playbook {scenario.playbook_ref!r} {what}: resolved against the scenario's "
            f"folder it is {scenario.playbook}"
        )
        fix = (
            f"the path is relative to the scenario file's folder ({folder}); write the "
            "playbook's path from there, e.g. `playbook: ../playbook.yaml`"
        )
        if close:
            ref = Path(scenario.playbook_ref).with_name(close).as_posix()
            message += f"; did you mean '{ref}'?"
            fix = f"write `playbook: {ref}` (paths are relative to {folder})"
        elif near:
            message += f" ({parent} has: {', '.join(near)})"
        raise InputError([Diagnostic(where, message, fix, "scenario-playbook")])
    return scenario.playbook


# --- writing -----------------------------------------------------------------------------


def _event_flow(event: ScenarioEvent) -> str:
    parts = [f"at: {event.at}"]
    if event.has_call:
        parts.append(f"call: {yaml_scalar(event.call)}")
    if event.set:
        settings = ", ".join(f"{yaml_scalar(n)}: {yaml_scalar(v)}" for n, v in event.set)
        parts.append(f"set: {{{settings}}}")
    return "{" + ", ".join(parts) + "}"


def dump_scenario(scenario: Scenario, *, playbook: str | Path | None = None) -> str:
    """The scenario as the text of a scenario file, one flow mapping per event and per
    expectation; :func:`parse_scenario` reads it back as the same scenario.

    The ``playbook:`` key is ``playbook`` when given (written as is: relative to the file
    the text is written to), else the key as it was read, else ``scenario.playbook``
    relative to the folder of ``scenario.source``; no key when there is none."""
    lines: list[str] = []
    if scenario.title:
        lines.append(f"title: {yaml_quoted(scenario.title)}")
    if scenario.description:
        lines.append(f"description: {yaml_quoted(scenario.description)}")
    ref: str | None
    if playbook is not None:
        ref = Path(playbook).as_posix()
    elif scenario.playbook_ref is not None:
        ref = scenario.playbook_ref
    elif scenario.playbook is not None:
        base = Path(scenario.source).parent if scenario.source != "<scenario>" else Path(".")
        ref = Path(os.path.relpath(scenario.playbook, base)).as_posix()
    else:
        ref = None
    if ref is not None:
        lines.append(f"playbook: {yaml_quoted(ref)}")
    lines.append(f"steps: {scenario.steps}")
    if scenario.events:
        lines.append("events:")
        lines.extend(f"  - {_event_flow(e)}" for e in scenario.events)
    else:
        lines.append("events: []")
    if scenario.expect:
        lines.append("expect:")
        lines.extend(f"  - {e.flow()}" for e in scenario.expect)
    if scenario.classifier_ref is not None:
        lines.append(f"classifier: {yaml_quoted(scenario.classifier_ref)}")
    if scenario.seed:
        lines.append(f"seed: {scenario.seed}")
    return "\n".join(lines) + "\n"


__all__ = [
    "CODES",
    "WARNING_CODES",
    "Scenario",
    "ScenarioEvent",
    "Vocabulary",
    "dump_scenario",
    "load_scenario",
    "parse_scenario",
    "scenario_playbook",
]
