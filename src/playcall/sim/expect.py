"""Expectations: what a scenario says the vehicle must do, checked on a simulated run.

A scenario's ``expect:`` list turns it into a test of the playbook (docs/testing.md)::

    expect:
      - {by: 12, region: R_CS}                  # reached at some step <= 12
      - {at: 5, behaviors: [TrackTarget]}       # at step 5, TrackTarget is on (others may be)
      - {always: {not_region: R_F}}             # at every step
      - {never: fallback}                       # the executor never leaves the controller
      - {after: 4, by: 10, goal: TrackTargetBC} # the play's goal is met in steps 4..10

An expectation has one *mode* and one *condition*. Modes: ``at: N`` (the condition holds
at step N), ``by: N`` (at some step from ``after``, default 0, to N), ``always: COND`` and
``never: COND`` (at every / no step from ``after`` to ``until``, default the whole run).
For ``at`` and ``by`` the condition's keys sit beside the step; for ``always`` and
``never`` they are its value, a mapping, or an event kind (``never: fallback``).

A condition is the conjunction of its keys, all about the step's state as the trace shows
it: ``play`` (the play called, ``null`` for none), ``region`` / ``not_region`` (a region or
a list: in one of them / in none), ``behaviors`` (each listed behavior is on; *contains*,
others may be on too), ``not_behaviors`` (none of them is on), ``only_behaviors``
(exactly these are on; ``[]``: no behavior), ``event`` (the executor reported each listed
event kind at the step) and ``goal`` (the liveness goal of a play or contingency, or
``guarantee N``, holds at the step: the body J of its □◇J as compiled).

Everything here returns values; :mod:`playcall.cli` prints them.

Why one module of this size: the expectation language (reading, validating, evaluating
over a trace) shares its condition types between its three parts.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, SourceLocation
from playcall.ltl.ast import Formula, has_next
from playcall.nodereader import unknown_key
from playcall.playbook.yamlsrc import describe, node_location, scalar_value, suggest
from playcall.sim.trace import Trace
from playcall.spec.evaluate import EnumTable, evaluate
from playcall.spec.model import GR1Spec, SpecFormula

Mode = Literal["at", "by", "always", "never"]
MODES: tuple[Mode, ...] = ("at", "by", "always", "never")
EVENT_KINDS = ("assumption-violation", "fallback", "unsafe-fallback", "resynchronized")
CONDITION_KEYS = (
    "play",
    "region",
    "not_region",
    "behaviors",
    "not_behaviors",
    "only_behaviors",
    "event",
    "goal",
)
WINDOW_KEYS = ("after", "until")
EXPECTATION_KEYS = (*MODES, *WINDOW_KEYS, *CONDITION_KEYS)


# --- names ------------------------------------------------------------------------------


def goal_name(formula: SpecFormula) -> str:
    """How an expectation names a system liveness goal: the play or contingency that made
    it, ``guarantee N`` for a user guarantee, else its label."""
    for prov in formula.provenance:
        if prov.kind in ("play", "contingency") and prov.name:
            return prov.name
        if prov.kind == "guarantee" and prov.name:
            return f"guarantee {prov.name}"
    return formula.label


def goals_of(spec: GR1Spec) -> dict[str, tuple[Formula, ...]]:
    """Every goal name of ``spec`` and the liveness bodies it stands for (a name made of
    several formulas means all of them)."""
    out: dict[str, tuple[Formula, ...]] = {}
    for item in spec.sys_liveness:
        name = goal_name(item)
        out[name] = (*out.get(name, ()), item.formula)
    return out


@dataclass(frozen=True, slots=True)
class Vocabulary:
    """The names a scenario may use, read off the playbook's specification, so that every
    play, sensor, region, behavior and goal it names is checked (with a did-you-mean)."""

    commands: tuple[str, ...]
    sensors: tuple[str, ...]
    regions: tuple[str, ...]
    behaviors: tuple[str, ...]
    goals: tuple[str, ...]

    @classmethod
    def of(cls, spec: GR1Spec) -> Vocabulary:
        behaviors: list[str] = []
        regions: tuple[str, ...] = ()
        for var in spec.variables:
            if var.role == "behavior":
                behaviors.extend(var.values[1:] if var.kind == "enum" else (var.name,))
            elif var.role == "region" and var.kind == "enum":
                regions = var.values
        return cls(
            tuple(v.name for v in spec.variables if v.role == "command"),
            tuple(v.name for v in spec.variables if v.role in ("mission", "health")),
            regions,
            tuple(behaviors),
            tuple(goals_of(spec)),
        )


# --- the model --------------------------------------------------------------------------


_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
# what YAML does not allow raw in a double-quoted scalar, or reads as a line break
_UNPRINTABLE = re.compile(
    "[^\t\n\r\x20-\x7e\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]|[\x85\u2028\u2029]"
)


def yaml_quoted(text: str) -> str:
    """``text`` as a YAML double-quoted scalar that reads back as exactly ``text``
    (JSON's escapes, plus ``\\uXXXX`` for what YAML would reject or fold)."""
    quoted = json.dumps(text, ensure_ascii=False)
    return _UNPRINTABLE.sub(lambda m: f"\\u{ord(m.group()):04x}", quoted)


def yaml_scalar(value: str | int | bool | None) -> str:
    """``value`` as a YAML flow scalar that reads back as itself: plain when YAML would
    read it as the same string (``R_CS``), else quoted (``"yes"``, ``"a: b"``)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if _PLAIN.fullmatch(value):
        try:
            if yaml.safe_load(value) == value:
                return value
        except yaml.YAMLError:  # pragma: no cover - an identifier always parses
            pass
    return yaml_quoted(value)


def _flow_list(names: Sequence[str]) -> str:
    return "[" + ", ".join(yaml_scalar(n) for n in names) + "]"


@dataclass(frozen=True, slots=True)
class Condition:
    """What must hold at one step: every part that is given (see the module docstring).
    ``has_play`` tells ``play: null`` (no play called) from no ``play`` key."""

    play: str | None = None
    has_play: bool = False
    region: tuple[str, ...] = ()
    not_region: tuple[str, ...] = ()
    behaviors: tuple[str, ...] = ()
    not_behaviors: tuple[str, ...] = ()
    only_behaviors: tuple[str, ...] | None = None
    event: tuple[str, ...] = ()
    goal: tuple[str, ...] = ()

    def items(self) -> list[tuple[str, str]]:
        """The condition's keys and values as YAML flow text, in a stable order."""
        out: list[tuple[str, str]] = []
        if self.has_play:
            out.append(("play", yaml_scalar(self.play)))
        for key in ("region", "not_region"):
            names: tuple[str, ...] = getattr(self, key)
            if names:
                out.append((key, yaml_scalar(names[0]) if len(names) == 1 else _flow_list(names)))
        for key in ("behaviors", "not_behaviors"):
            if getattr(self, key):
                out.append((key, _flow_list(getattr(self, key))))
        if self.only_behaviors is not None:
            out.append(("only_behaviors", _flow_list(self.only_behaviors)))
        for key in ("event", "goal"):
            names = getattr(self, key)
            if names:
                out.append((key, yaml_scalar(names[0]) if len(names) == 1 else _flow_list(names)))
        return out

    def flow(self) -> str:
        """As a YAML flow mapping (``{not_region: R_F}``), or ``fallback`` for a lone
        event kind."""
        items = self.items()
        if len(items) == 1 and items[0][0] == "event" and len(self.event) == 1:
            return items[0][1]
        return "{" + ", ".join(f"{k}: {v}" for k, v in items) + "}"

    @property
    def empty(self) -> bool:
        return not self.items()


@dataclass(frozen=True, slots=True)
class Expectation:
    """One entry of ``expect:``: a mode (``at``/``by`` with its ``step``, ``always``,
    ``never``), a condition, the window (``after``, ``until``; None: the run's end) and
    where it is written."""

    mode: Mode
    condition: Condition
    step: int | None = None
    after: int = 0
    until: int | None = None
    location: SourceLocation | None = None

    def flow(self) -> str:
        """The expectation as a YAML flow mapping, e.g. ``{by: 12, region: R_CS}``: what
        :func:`playcall.sim.scenario.dump_scenario` writes and messages quote."""
        parts: list[str] = []
        if self.after:
            parts.append(f"after: {self.after}")
        if self.mode in ("at", "by"):
            parts.append(f"{self.mode}: {self.step}")
            parts.extend(f"{k}: {v}" for k, v in self.condition.items())
        else:
            if self.until is not None:
                parts.append(f"until: {self.until}")
            parts.append(f"{self.mode}: {self.condition.flow()}")
        return "{" + ", ".join(parts) + "}"

    def window(self, steps: int) -> tuple[int, int]:
        """The first and last step the expectation looks at, in a run of ``steps``."""
        if self.mode == "at":
            assert self.step is not None
            return self.step, self.step
        if self.mode == "by":
            assert self.step is not None
            return self.after, min(self.step, steps - 1)
        last = steps - 1 if self.until is None else min(self.until, steps - 1)
        return self.after, last


@dataclass(frozen=True, slots=True)
class Outcome:
    """The result of checking one expectation on a run. ``step``: where it failed (the
    deadline of ``by``, the step of ``at``, the first step that breaks ``always`` or
    ``never``), or where a passing ``at``/``by`` was met (None for ``always``/``never``).
    ``observed``: what the vehicle did there, in words (empty when it passed)."""

    expectation: Expectation
    passed: bool
    step: int | None
    observed: str = ""

    @property
    def where(self) -> str:
        location = self.expectation.location
        return str(location) if location is not None else "<scenario>"

    def headline(self) -> str:
        """``file:line: expect {…}`` then where and what failed, one line."""
        text = f"{self.where}: expect {self.expectation.flow()}"
        if self.passed:
            return text + (f" (met at step {self.step})" if self.step is not None else "")
        return text + f" failed at step {self.step}: {self.observed}"

    def to_json(self) -> dict[str, Any]:
        location = self.expectation.location
        return {
            "expectation": self.expectation.flow(),
            "file": location.file if location is not None else None,
            "line": location.line if location is not None else None,
            "passed": self.passed,
            "step": self.step,
            "observed": self.observed or None,
        }


# --- reading ``expect:`` -----------------------------------------------------------------


@dataclass
class _Read:
    source: str
    steps: int
    vocabulary: Vocabulary | None
    errors: list[Diagnostic] = field(default_factory=list)

    def error(self, node: Node, path: str, message: str, fix: str, code: str) -> None:
        self.errors.append(Diagnostic(node_location(node, self.source, path), message, fix, code))

    def step_number(self, node: Node, path: str, key: str) -> int | None:
        value = scalar_value(node) if isinstance(node, ScalarNode) else None
        if not isinstance(value, int) or isinstance(value, bool):
            self.error(
                node,
                path,
                f"`{key}` must be a step number, not {describe(node)}",
                f"write a step number from 0, e.g. `{key}: 5`",
                "scenario-type",
            )
            return None
        if value < 0:
            self.error(
                node,
                path,
                f"`{key}: {value}` is before the first step (steps count from 0)",
                f"write `{key}: 0` for the first step, or a later step",
                "scenario-range",
            )
            return None
        if self.steps and value >= self.steps:
            self.error(
                node,
                path,
                f"step {value} is past the end (steps: {self.steps}, the last is {self.steps - 1})",
                f"use a step below {self.steps} or raise `steps`",
                "scenario-range",
            )
            return None
        return value

    def names(
        self, node: Node, path: str, key: str, kind: str, known: tuple[str, ...] | None
    ) -> tuple[str, ...] | None:
        """A name or a list of names of ``kind``, each checked against ``known``."""
        items = node.value if isinstance(node, SequenceNode) else [node]
        out: list[str] = []
        ok = True
        for index, item in enumerate(items):
            where = f"{path}[{index}]" if isinstance(node, SequenceNode) else path
            value = scalar_value(item) if isinstance(item, ScalarNode) else None
            if not isinstance(value, str):
                self.error(
                    item,
                    where,
                    f"`{key}` must name a {kind} or list {kind}s, not {describe(item)}",
                    f"write for example `{key}: {(known or ('NAME',))[0]}`",
                    "scenario-type",
                )
                ok = False
                continue
            if known is not None and value not in known:
                self.unknown(item, where, kind, value, known)
                ok = False
                continue
            out.append(value)
        return tuple(out) if ok else None

    def unknown(self, node: Node, path: str, kind: str, name: str, known: Sequence[str]) -> None:
        message, fix = unknown_name(kind, name, known)
        code = "scenario-unknown-" + kind.split()[-1]
        self.error(node, path, message, fix, code)


def unknown_name(kind: str, name: str, known: Sequence[str]) -> tuple[str, str]:
    """The message and fix for an unknown ``kind`` (play, sensor, region...) ``name``, with
    a did-you-mean when a known name is close (as the playbook loader does)."""
    close = suggest(name, known)
    message = f"unknown {kind} '{name}'"
    if close:
        message += f"; did you mean '{close}'?"
    plural = "es" if kind.endswith("s") else "s"
    listed = ", ".join(known) if known else "(none)"
    owner = "the executor's" if kind == "event kind" else "the playbook's"
    message += f" ({owner} {kind}{plural}: {listed})"
    fix = f"write '{close}'" if close else f"use one of {owner} {kind}{plural}"
    return message, fix


def read_expectations(
    node: Node, source: str, steps: int, vocabulary: Vocabulary | None
) -> tuple[tuple[Expectation, ...], tuple[Diagnostic, ...]]:
    """The expectations of an ``expect:`` node and every problem found in them (each
    with file, line, field and a fix). ``steps`` (0: unknown) bounds the step numbers;
    ``vocabulary`` (None: unchecked) the names."""
    read = _Read(source, steps, vocabulary)
    if not isinstance(node, SequenceNode):
        read.error(
            node,
            "expect",
            f"expect must be a list, not {describe(node)}",
            "write `expect: [{by: 12, region: R_CS}, {never: fallback}]`",
            "scenario-type",
        )
        return (), tuple(read.errors)
    out: list[Expectation] = []
    for index, item in enumerate(node.value):
        expectation = _expectation(read, item, f"expect[{index}]")
        if expectation is not None:
            out.append(expectation)
    return tuple(out), tuple(read.errors)


def _entries(read: _Read, node: MappingNode, path: str, what: str) -> dict[str, tuple[Node, Node]]:
    out: dict[str, tuple[Node, Node]] = {}
    for key_node, value in node.value:
        key = str(key_node.value)
        if key in out:
            first = out[key][0].start_mark.line + 1
            read.error(
                key_node,
                f"{path}.{key}",
                f"'{key}' appears twice in {what} (first at line {first})",
                f"remove one of the two '{key}' entries",
                "scenario-duplicate-key",
            )
            continue
        out[key] = (key_node, value)
    return out


def _expectation(read: _Read, item: Node, path: str) -> Expectation | None:
    example = "write `{by: 12, region: R_CS}`, `{always: {not_region: R_F}}` or `{never: fallback}`"
    if not isinstance(item, MappingNode):
        read.error(
            item,
            path,
            f"an expectation must be a mapping, not {describe(item)}",
            example,
            "scenario-type",
        )
        return None
    entries = _entries(read, item, path, "an expectation")
    bad = False
    for key, (key_node, _value) in entries.items():
        if key not in EXPECTATION_KEYS:
            message, fix = unknown_key(key, EXPECTATION_KEYS, "an expectation")
            read.error(key_node, f"{path}.{key}", message, fix, "scenario-unknown-key")
            bad = True
    modes = [m for m in MODES if m in entries]
    location = node_location(item, read.source, path)
    if len(modes) != 1:
        message = (
            "an expectation needs one of at, by, always, never"
            if not modes
            else f"an expectation has one mode, not {' and '.join(modes)}"
        )
        read.error(
            item, path, message, example + " (one expectation per entry)", "scenario-expect-shape"
        )
        return None
    mode = modes[0]
    step: int | None = None
    after = 0
    until: int | None = None
    inline = {k: v for k, v in entries.items() if k in CONDITION_KEYS}
    if mode in ("at", "by"):
        step = read.step_number(entries[mode][1], f"{path}.{mode}", mode)
        condition = _condition(read, inline, path)
        if condition is not None and condition.empty and step is not None:
            read.error(
                item,
                path,
                f"`{mode}: {step}` says when but not what",
                f"add what must hold, e.g. `{{{mode}: {step}, region: R}}`",
                "scenario-expect-shape",
            )
            return None
        if mode == "at" and "after" in entries:
            read.error(
                entries["after"][0],
                f"{path}.after",
                "`after` has no meaning with `at`",
                "remove `after` (at names one step), or use `by` with `after`",
                "scenario-expect-shape",
            )
            bad = True
        if "until" in entries:
            read.error(
                entries["until"][0],
                f"{path}.until",
                f"`until` has no meaning with `{mode}`",
                f"remove `until` (`{mode}` names the last step itself)",
                "scenario-expect-shape",
            )
            bad = True
    else:
        for key, (key_node, _value) in inline.items():
            read.error(
                key_node,
                f"{path}.{key}",
                f"with `{mode}`, the condition goes inside it",
                f"write `{{{mode}: {{{key}: ...}}}}`",
                "scenario-expect-shape",
            )
            bad = True
        condition = _mode_condition(read, entries[mode][1], f"{path}.{mode}", mode)
        if "until" in entries:
            until = read.step_number(entries["until"][1], f"{path}.until", "until")
            bad = bad or until is None
    if "after" in entries and mode != "at":
        value = read.step_number(entries["after"][1], f"{path}.after", "after")
        if value is None:
            bad = True
        else:
            after = value
            last = step if mode == "by" else until
            if last is not None and after > last:
                which = "by" if mode == "by" else "until"
                read.error(
                    entries["after"][1],
                    f"{path}.after",
                    f"the window is empty: after {after} is past {which} {last}",
                    f"make `after` at most {last}, or move `{which}` later",
                    "scenario-range",
                )
                bad = True
    if bad or condition is None or (mode in ("at", "by") and step is None):
        return None
    return Expectation(mode, condition, step, after, until, location)


def _mode_condition(read: _Read, node: Node, path: str, mode: str) -> Condition | None:
    """The value of ``always``/``never``: a condition mapping, or event kind(s)."""
    if isinstance(node, MappingNode):
        entries = _entries(read, node, path, f"`{mode}`")
        for key, (key_node, _value) in entries.items():
            if key not in CONDITION_KEYS:
                message, fix = unknown_key(key, CONDITION_KEYS, f"a condition of `{mode}`")
                read.error(key_node, f"{path}.{key}", message, fix, "scenario-unknown-key")
                return None
        condition = _condition(read, entries, path)
        if condition is not None and condition.empty:
            read.error(
                node,
                path,
                f"`{mode}` needs a condition",
                f"write `{mode}: {{not_region: R}}` or `{mode}: fallback`",
                "scenario-expect-shape",
            )
            return None
        return condition
    events = read.names(node, path, mode, "event kind", EVENT_KINDS)
    if events is None:
        return None
    return Condition(event=events)


def _condition(
    read: _Read, entries: Mapping[str, tuple[Node, Node]], path: str
) -> Condition | None:
    vocab = read.vocabulary
    values: dict[str, Any] = {}
    ok = True
    for key, (_key_node, node) in entries.items():
        where = f"{path}.{key}"
        if key == "play":
            value = scalar_value(node) if isinstance(node, ScalarNode) else "?"
            if value is None:
                values["play"] = None
            elif not isinstance(value, str) or not isinstance(node, ScalarNode):
                read.error(
                    node,
                    where,
                    f"`play` must name a play, not {describe(node)}",
                    "write `play: PLAY`, or `play: null` for no play",
                    "scenario-type",
                )
                ok = False
                continue
            elif vocab is not None and value not in vocab.commands:
                read.unknown(node, where, "play", value, vocab.commands)
                ok = False
                continue
            else:
                values["play"] = value
            values["has_play"] = True
            continue
        if key in ("region", "not_region"):
            names = read.names(node, where, key, "region", vocab.regions if vocab else None)
        elif key in ("behaviors", "not_behaviors", "only_behaviors"):
            if key == "only_behaviors" and isinstance(node, SequenceNode) and not node.value:
                values[key] = ()
                continue
            names = read.names(node, where, key, "behavior", vocab.behaviors if vocab else None)
        elif key == "event":
            names = read.names(node, where, key, "event kind", EVENT_KINDS)
        else:  # goal
            names = read.names(node, where, key, "goal", vocab.goals if vocab else None)
        if names is None:
            ok = False
            continue
        if not names:
            read.error(
                node,
                where,
                f"`{key}` lists nothing",
                f"name at least one, or remove `{key}`",
                "scenario-type",
            )
            ok = False
            continue
        values[key] = names
    return Condition(**values) if ok else None


# --- checking ---------------------------------------------------------------------------


class _Checker:
    """Evaluates conditions on the steps of one trace."""

    def __init__(self, trace: Trace, spec: GR1Spec | None) -> None:
        self.steps = trace.steps
        self.spec = spec
        self.goals = goals_of(spec) if spec is not None else {}
        self.enums = EnumTable(spec) if spec is not None else None

    def goal_holds(self, name: str, index: int) -> bool:
        if self.spec is None:
            raise ValueError("checking a `goal` expectation needs the specification")
        step = self.steps[index]
        if not step.values:
            raise ValueError("checking a `goal` expectation needs the steps' valuations")
        current = dict(step.values)
        nxt = dict(self.steps[index + 1].values) if index + 1 < len(self.steps) else None
        for body in self.goals[name]:
            if has_next(body) and nxt is None:
                return False  # a goal about the next step cannot hold at the last one
            if not evaluate(body, current, nxt, self.enums):
                return False
        return True

    def holds(self, condition: Condition, index: int) -> bool:
        step = self.steps[index]
        if condition.has_play and step.play != condition.play:
            return False
        if condition.region and step.region not in condition.region:
            return False
        if condition.not_region and step.region in condition.not_region:
            return False
        on = set(step.behaviors)
        if condition.behaviors and not set(condition.behaviors) <= on:
            return False
        if condition.not_behaviors and on & set(condition.not_behaviors):
            return False
        if condition.only_behaviors is not None and on != set(condition.only_behaviors):
            return False
        if condition.event and not set(condition.event) <= set(step.events):
            return False
        return all(self.goal_holds(name, index) for name in condition.goal)

    def observed(self, condition: Condition, index: int) -> str:
        """What the condition looks at, as it was at the step."""
        step = self.steps[index]
        parts: list[str] = []
        if condition.has_play:
            parts.append(f"play {step.play or 'none'}")
        if condition.region or condition.not_region or condition.goal:
            parts.append(f"region {step.region}")
        if (
            condition.behaviors
            or condition.not_behaviors
            or condition.only_behaviors is not None
            or condition.goal
        ):
            parts.append(f"behaviors {', '.join(step.behaviors) or 'none'}")
        if condition.event or not parts:
            parts.append(f"events {', '.join(step.events) or 'none'}")
        if condition.goal:
            unmet = [g for g in condition.goal if not self.goal_holds(g, index)]
            if unmet:
                parts.append(f"goal {', '.join(unmet)} not met")
        return "; ".join(parts)

    def over(self, condition: Condition, first: int, last: int) -> str:
        """What the condition looks at over steps first..last (for a missed ``by``)."""
        window = self.steps[first : last + 1]
        parts: list[str] = []
        if condition.has_play:
            parts.append("plays " + _sequence(s.play or "none" for s in window))
        if condition.region or condition.not_region or condition.goal:
            parts.append("regions " + _sequence(s.region for s in window))
        if (
            condition.behaviors
            or condition.not_behaviors
            or condition.only_behaviors is not None
            or condition.goal
        ):
            parts.append("behaviors " + _sequence(", ".join(s.behaviors) or "none" for s in window))
        if condition.event or not parts:
            parts.append("events " + (_sequence(e for s in window for e in s.events) or "none"))
        return "; ".join(parts)


SEQUENCE_LIMIT = 8
"""How many values :func:`_sequence` shows before it cuts the sequence short."""


def _sequence(values: Iterable[str]) -> str:
    """Values in order with consecutive repeats collapsed: ``R_o → R_BC``; after
    :data:`SEQUENCE_LIMIT` values, ``→ … (N changes)``."""
    out: list[str] = []
    for value in values:
        if not out or out[-1] != value:
            out.append(value)
    shown = " → ".join(f"[{v}]" if ", " in v else v for v in out[:SEQUENCE_LIMIT])
    if len(out) > SEQUENCE_LIMIT:
        shown += f" → … ({len(out) - 1} changes)"
    return shown


def check_expectations(
    trace: Trace, expectations: Iterable[Expectation], spec: GR1Spec | None = None
) -> tuple[Outcome, ...]:
    """Check each expectation on ``trace``; one :class:`Outcome` each, in order.

    ``spec`` (the controller's specification) is needed for ``goal`` conditions, which
    also need the steps' valuations (:attr:`TraceStep.values`, which
    :func:`playcall.sim.discrete.simulate` records)."""
    checker = _Checker(trace, spec)
    n = len(trace.steps)
    out: list[Outcome] = []
    for expectation in expectations:
        condition = expectation.condition
        if n == 0:
            out.append(
                Outcome(
                    expectation,
                    expectation.mode == "never",
                    None,
                    "" if expectation.mode == "never" else "the run has no steps",
                )
            )
            continue
        first, last = expectation.window(n)
        if first > last or first >= n:
            out.append(
                Outcome(
                    expectation,
                    False,
                    None,
                    f"the run has only {n} steps, the window starts at {first}",
                )
            )
            continue
        if expectation.mode == "at":
            if checker.holds(condition, first):
                out.append(Outcome(expectation, True, first))
            else:
                out.append(Outcome(expectation, False, first, checker.observed(condition, first)))
        elif expectation.mode == "by":
            met = next((i for i in range(first, last + 1) if checker.holds(condition, i)), None)
            if met is not None:
                out.append(Outcome(expectation, True, met))
            else:
                span = f"step {first}" if first == last else f"steps {first}-{last}"
                observed = f"not met in {span}; observed {checker.over(condition, first, last)}"
                out.append(Outcome(expectation, False, last, observed))
        else:
            want = expectation.mode == "always"
            broken = next(
                (i for i in range(first, last + 1) if checker.holds(condition, i) != want), None
            )
            if broken is None:
                out.append(Outcome(expectation, True, None))
            else:
                observed = checker.observed(condition, broken)
                out.append(Outcome(expectation, False, broken, observed))
    return tuple(out)


def first_failure(outcomes: Iterable[Outcome]) -> Outcome | None:
    """The first failed outcome in the scenario's order, or None when all passed."""
    return next((o for o in outcomes if not o.passed), None)
