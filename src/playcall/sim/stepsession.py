"""The command language of ``playcall step`` and its answers as text.

A :class:`StepSession` reads one command line at a time (typed at the prompt, or read
from a ``--script`` file), carries it out on a :class:`~playcall.runtime.stepper.Stepper`
and returns a :class:`Reply`: the text to show, whether the session ends, and for ``save``
the scenario file to write (:func:`~playcall.sim.scenario.dump_scenario`; the CLI writes
it, atomically, and prints). Nothing here prints or writes files. The commands (``help``
lists them)::

    call PLAY | call none      call a play at the next step / cancel the play
    set NAME true|false ...    turn sensors (or a play's command) on or off
    next [N]                   take one (or N) reaction steps
    back [N]                   undo the last (N) steps
    why                        the goal, its distance, what forces or forbids the next move
    options                    every move that keeps the vehicle in its winning region
    state                      where the session is
    save FILE                  the session's calls and sets as a scenario file
    help, quit

A step is shown as a row of ``playcall simulate``'s table (the same columns and sensor
convention: mission sensors that are true, failed health sensors as ``!Name``).
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from playcall.controller.model import StateView
from playcall.ltl.printers import to_ascii
from playcall.runtime.executor import AssumptionBroken, Fallback, RuntimeEvent
from playcall.runtime.stepper import (
    MAX_STEPS,
    FormulaRef,
    GoalInfo,
    Move,
    Options,
    OutputReason,
    Snapshot,
    Stepper,
    StepperError,
    Why,
)
from playcall.sim.scenario import Scenario, ScenarioEvent, dump_scenario
from playcall.spec.model import GR1Spec, Part
from playcall.spec.render import full_formula

__all__ = ["COMMANDS", "HELP", "Reply", "SaveRequest", "StepSession"]

COMMANDS = ("call", "set", "next", "back", "why", "options", "state", "save", "help", "quit")
ALIASES = {"exit": "quit", "show": "state", "?": "help"}
MAX_REPEAT = 10_000

HELP = """\
commands:
  call PLAY            call PLAY at the next step (it replaces the current play)
  call none            cancel the play at the next step
  set NAME VALUE ...   turn a sensor (or a play's command) on or off: set Fuel false
  next [N]             take one reaction step (or N) with the pending inputs
  back [N]             undo the last step (or N): its calls and sets are pending again
  why                  the goal the controller pursues, its distance, and which formulas
                       force or forbid each output of the next move
  options              every move that keeps the vehicle in its winning region
                       (* the controller's move, + the strategy's moves for its goal)
  state                the vehicle's state, the controller's state and goal, the pending inputs
  save FILE            write the session's calls and sets as a scenario file
                       (playcall simulate PLAYBOOK FILE replays the same steps)
  help                 this list
  quit                 end the session (also Ctrl-D)"""

TRUE_WORDS = {"true": True, "on": True, "1": True, "yes": True}
FALSE_WORDS = {"false": False, "off": False, "0": False, "no": False}


@dataclass(frozen=True, slots=True)
class SaveRequest:
    """A scenario file to write: ``path`` (as the user wrote it) and its text."""

    path: Path
    text: str


@dataclass(frozen=True, slots=True)
class Reply:
    """What a command line produced: ``text`` to show (may be empty), ``quit`` when the
    session ends, ``save`` a file to write before showing ``text``."""

    text: str
    quit: bool = False
    save: SaveRequest | None = None


class StepSession:
    """Runs command lines on a :class:`Stepper` (see the module docstring).

    ``playbook``: the file the controller came from, a playbook or a controller file (the
    saved scenario's ``playbook:`` key points to it); ``None``: no key."""

    def __init__(self, stepper: Stepper, *, playbook: Path | None = None) -> None:
        self.stepper = stepper
        self.playbook = playbook
        self._columns = _Columns.of(stepper.spec)

    # --- what the prompt shows ---------------------------------------------------------

    def prompt(self) -> str:
        """The prompt: the step the next ``next`` takes."""
        return f"step {self.stepper.steps}> "

    def banner(self) -> str:
        spec = self.stepper.spec
        lines = [
            f"{spec.name}: stepping the controller by hand; `help` lists the commands",
            self._columns.header(),
            *self._position(self.stepper.snapshot()),
        ]
        return "\n".join(lines)

    def completion_tree(self) -> dict[str, Any]:
        """The completions of every command, as nested dictionaries (a command, then its
        arguments; ``None`` ends a branch)."""
        values: dict[str, Any] = {"true": None, "false": None}
        return {
            "call": {**{p: None for p in self.stepper.plays}, "none": None},
            "set": {name: values for name in (*self.stepper.sensors, *self.stepper.plays)},
            "next": None,
            "back": None,
            "why": None,
            "options": None,
            "state": None,
            "save": None,
            "help": None,
            "quit": None,
        }

    # --- commands ----------------------------------------------------------------------

    def run(self, line: str) -> Reply:
        """Carry out one command line. Raises :class:`StepperError` for a command that
        cannot be carried out (nothing changes then)."""
        words = line.split()
        if not words or words[0].startswith("#"):
            return Reply("")
        command = ALIASES.get(words[0].lower(), words[0].lower())
        args = words[1:]
        if command == "call":
            _arity(command, args, 1, "call PLAY, or call none")
            play = None if args[0].lower() in ("none", "null", "-") else args[0]
            return Reply(self._pending(self.stepper.call(play)))
        if command == "set":
            return self._set(args)
        if command == "next":
            count = _count(command, args)
            if self.stepper.steps + count > MAX_STEPS:
                raise StepperError(
                    f"a session takes at most {MAX_STEPS} steps ({self.stepper.steps} taken)",
                    "save the scenario and start a new session",
                    "step-limit",
                )
            rows: list[str] = []
            for _ in range(count):
                rows.extend(self._row_lines(self.stepper.next()))
            return Reply("\n".join(rows + self._pending_lines(self.stepper.snapshot())))
        if command == "back":
            count = _count(command, args)
            if count > self.stepper.steps:
                raise StepperError(
                    f"cannot go back {count} steps: {self.stepper.steps} taken",
                    f"use back {self.stepper.steps} or fewer",
                    "step-nothing-to-undo",
                )
            snapshot = self.stepper.snapshot()
            for _ in range(count):
                snapshot = self.stepper.back()
            where = "the initial state" if snapshot.step is None else f"after step {snapshot.step}"
            return Reply("\n".join([f"back to {where}:", *self._position(snapshot)]))
        if command == "why":
            _arity(command, args, 0, "why")
            return Reply(render_why(self.stepper.why(), self.stepper.spec))
        if command == "options":
            _arity(command, args, 0, "options")
            return Reply(render_options(self.stepper.options()))
        if command == "state":
            _arity(command, args, 0, "state")
            return Reply("\n".join(self._position(self.stepper.snapshot())))
        if command == "save":
            return self._save(line.split(None, 1)[1].strip() if args else "")
        if command == "help":
            return Reply(HELP)
        if command == "quit":
            return Reply("", quit=True)
        close = difflib.get_close_matches(command, COMMANDS, n=1)
        raise StepperError(
            f"unknown command {words[0]!r}",
            f"commands are: {', '.join(COMMANDS)}"
            + (f" (did you mean {close[0]}?)" if close else ""),
            "step-unknown-command",
        )

    def _set(self, args: list[str]) -> Reply:
        if not args or len(args) % 2:
            raise StepperError(
                "set needs a name and a value, e.g. `set Fuel false`",
                "write set NAME true|false (several pairs may follow)",
                "step-usage",
            )
        pairs: list[tuple[str, bool]] = []
        for name, word in zip(args[::2], args[1::2], strict=True):
            lowered = word.lower()
            if lowered not in TRUE_WORDS and lowered not in FALSE_WORDS:
                raise StepperError(
                    f"{word!r} is not a value for {name}",
                    "write true or false (or on/off)",
                    "step-usage",
                )
            pairs.append((name, TRUE_WORDS.get(lowered, False)))
        for name, _ in pairs:  # every name is checked before anything changes
            self.stepper.check_settable(name)
        snapshot = self.stepper.snapshot()
        for name, value in pairs:
            snapshot = self.stepper.set(name, value)
        return Reply(self._pending(snapshot))

    def _save(self, target: str) -> Reply:
        if not target:
            raise StepperError(
                "save needs a file name", "write save FILE, e.g. save session.yaml", "step-usage"
            )
        path = Path(target)
        playbook = None
        if self.playbook is not None:
            playbook = os.path.relpath(self.playbook.resolve(), path.resolve().parent)
        events = tuple(
            ScenarioEvent(e.at, e.call, e.has_call, e.set) for e in self.stepper.scenario_events()
        )
        if not self.stepper.steps:
            raise StepperError(
                "nothing to save: no step has been taken",
                "take at least one step with `next` before `save`",
                "step-nothing-to-save",
            )
        scenario = Scenario(
            title=f"{self.stepper.spec.name}: stepped by hand",
            steps=self.stepper.steps,
            events=events,
            description="written by `playcall step`: the calls and sets of a session",
        )
        text = dump_scenario(scenario, playbook=playbook)
        count = len(events)
        dropped = len(self.stepper.snapshot().pending)
        note = (
            f"; the {dropped} change{'s' if dropped != 1 else ''} pending after the last step "
            "are not in it (no step answers them)"
            if dropped
            else ""
        )
        message = (
            f"wrote {target}: {self.stepper.steps} step{'s' if self.stepper.steps != 1 else ''}, "
            f"{count} event{'s' if count != 1 else ''}{note}"
        )
        return Reply(message, save=SaveRequest(path, text))

    # --- pieces of text ----------------------------------------------------------------

    def _position(self, snapshot: Snapshot) -> list[str]:
        return [*self._row_lines(snapshot), *self._pending_lines(snapshot)]

    def _row_lines(self, snapshot: Snapshot) -> list[str]:
        spec = self.stepper.spec
        lines = [self._columns.row(snapshot.step, snapshot.view, snapshot.events)]
        lines.extend(f"{'':>6}{text}" for e in snapshot.events for text in _event_lines(spec, e))
        lines.append(f"{'':>6}controller: {_controller_text(snapshot)}")
        return lines

    def _pending_lines(self, snapshot: Snapshot) -> list[str]:
        if not snapshot.pending:
            return []
        changes = ", ".join(c.describe() for c in snapshot.pending)
        return [
            f"pending for step {snapshot.next_step}: {changes}",
            f"  inputs at step {snapshot.next_step}: "
            f"{_inputs_text(self.stepper.spec, snapshot.next_plays, snapshot.next_sensors)}",
        ]

    def _pending(self, snapshot: Snapshot) -> str:
        return "\n".join(self._pending_lines(snapshot))


# --- rendering ---------------------------------------------------------------------------


def _health(spec: GR1Spec) -> set[str]:
    return {v.name for v in spec.inputs if v.role == "health"}


def _sensor_text(sensors: Iterable[tuple[str, bool]], health: set[str]) -> str:
    """The sensors as ``simulate`` shows them: what differs from the nominal world (mission
    sensors that are true, failed health sensors as ``!Name``); ``-`` when all is
    nominal."""
    pairs = list(sensors)
    shown = [n for n, v in pairs if v and n not in health]
    shown += [f"!{n}" for n, v in pairs if not v and n in health]
    return ",".join(shown) or "-"


@dataclass(frozen=True, slots=True)
class _Columns:
    """The columns of ``simulate``'s table, as wide as the spec's longest names (a
    session does not know its rows in advance)."""

    play: int
    sensors: int
    region: int
    health: frozenset[str]

    @classmethod
    def of(cls, spec: GR1Spec) -> _Columns:
        health = _health(spec)
        plays = [v.name for v in spec.inputs if v.role == "command"]
        sensors = [v.name for v in spec.inputs if v.role in ("mission", "health")]
        regions = [n for v in spec.outputs if v.role == "region" for n in v.values]
        every = _sensor_text(((n, n not in health) for n in sensors), health)
        return cls(
            play=max([len("play"), *map(len, plays)]),
            sensors=max(len("sensors"), len(every)),
            region=max([len("region"), *map(len, regions)]),
            health=frozenset(health),
        )

    def header(self) -> str:
        return (
            f"{'step':>4}  {'play':<{self.play}}  {'sensors':<{self.sensors}}  "
            f"{'region':<{self.region}}  behaviors"
        )

    def row(self, step: int | None, view: StateView, events: tuple[RuntimeEvent, ...]) -> str:
        """A step as a row of ``simulate``'s table (``init`` for the initial state);
        variables without a playbook role (an imported spec) follow as ``name=value``."""
        sensors = _sensor_text(view.sensors, set(self.health))
        kinds = "".join(f" {n}={v}" for n, v in view.other)
        kinds += f"  [{', '.join(e.kind for e in events)}]" if events else ""
        label = "init" if step is None else str(step)
        return (
            f"{label:>4}  {view.play or '-':<{self.play}}  {sensors:<{self.sensors}}  "
            f"{view.region or '-':<{self.region}}  {', '.join(view.behaviors) or '-'}{kinds}"
        )


def _event_lines(spec: GR1Spec, event: RuntimeEvent) -> list[str]:
    """An executor event as ``simulate`` shows it under its step."""
    if isinstance(event, AssumptionBroken) and event.labels:
        out: list[str] = []
        for formula, label, where in zip(
            event.formulas, event.labels, event.descriptions, strict=True
        ):
            part: Part = "env_init" if formula in spec.env_init else "env_safety"
            text = to_ascii(full_formula(part, formula.formula))
            out.append(f"assumption broken: {label}  {text}")
            out.append(f"  ← {where}")
        return out
    if isinstance(event, Fallback):
        return [f"{event.kind}: {event.reason}"]
    message = event.describe().removeprefix(f"step {event.step}: ")
    return [f"{event.kind}: {message}"]


def _goal_name(goal: GoalInfo) -> str:
    return f"goal {goal.index + 1} of {goal.count}"


def _controller_text(snapshot: Snapshot) -> str:
    if snapshot.state is None or snapshot.goal is None:
        return "fallback (not following the controller)"
    return f"state {snapshot.state}, {_goal_name(snapshot.goal)} ({snapshot.goal.label})"


def _inputs_text(spec: GR1Spec, plays: tuple[str, ...], sensors: Iterable[tuple[str, bool]]) -> str:
    play = "+".join(plays) if plays else "none"
    shown = _sensor_text(sensors, _health(spec))
    return f"play {play}; sensors {'nominal' if shown == '-' else shown}"


def _distance_text(goal: GoalInfo) -> str:
    if goal.distance is None:
        return "outside the winning region"
    if goal.holds:
        return "distance 0 (the goal holds)"
    if goal.distance == 0:
        return "distance 0 (held off: the environment keeps one of its goals false)"
    return f"distance {goal.distance} (ring {goal.distance} of 0-{goal.rings - 1})"


def _formula_lines(ref: FormulaRef, indent: str) -> list[str]:
    head = f"{indent}{ref.label}  {ref.formula}".rstrip()
    return [head, f"{indent}  ← {ref.describe()}"]


def _move_text(move: Move) -> str:
    behaviors = ", ".join(move.behaviors) or "-"
    other = "".join(f", {n}={v}" for n, v in move.other)
    return f"region {move.region or '-'}, behaviors {behaviors}{other}"


def _goal_lines(goal: GoalInfo) -> list[str]:
    return [
        f"{_goal_name(goal)}: {goal.label}",
        f"  {goal.formula.formula}",
        f"  ← {goal.formula.describe()}",
        f"  {_distance_text(goal)}",
    ]


STATUS_TEXT = {
    "strategy": "the strategy allows it too",
    "safe": "safe and stays winning, but not a move of the strategy for this goal",
    "losing": "safe for this step, but leaves the winning region",
}


def _output_lines(output: OutputReason, *, following: bool) -> list[str]:
    forced = ", forced by the safety formulas" if output.forced and output.alternatives else ""
    lines = [f"  {output.name} {output.chosen}{forced}"]
    # group the other values by what the spec says about them
    groups: dict[tuple[str, int | None, tuple[str, ...]], list[str]] = {}
    refs: dict[tuple[str, ...], tuple[FormulaRef, ...]] = {}
    for alt in output.alternatives:
        key = (alt.status, alt.distance, tuple(r.label for r in alt.blockers))
        groups.setdefault(key, []).append(alt.value)
        refs[key[2]] = alt.blockers
    for (status, distance, labels), names in groups.items():
        which = ", ".join(names)
        if status == "forbidden":
            lines.append(f"    {which}: forbidden by")
            for ref in refs[labels]:
                lines.extend(_formula_lines(ref, "      "))
        else:
            far = f" (distance {distance})" if distance is not None else ""
            text = (
                STATUS_TEXT[status] if following or status != "safe" else "safe and stays winning"
            )
            lines.append(f"    {which}: {text}{far}")
    if output.unexamined:
        lines.append(f"    ({output.unexamined} more values not examined)")
    return lines


def render_why(why: Why, spec: GR1Spec) -> str:
    """The answer of ``why`` as text."""
    lines = [f"why, before step {why.step}:"]
    if why.goal is None:
        lines.append("goal: none (the executor is in fallback, not following the controller)")
    else:
        lines.extend(_goal_lines(why.goal))
    lines.append(f"next inputs: {_inputs_text(spec, why.next_plays, why.next_sensors)}")
    if why.violations:
        lines.append("the next inputs break the environment's assumptions:")
        for ref in why.violations:
            lines.extend(_formula_lines(ref, "  "))
    toward = (
        f" (distance {why.move.distance} toward {_goal_name(why.after)})"
        if why.after is not None and why.move.distance is not None
        else ""
    )
    lines.append(f"next move: {_move_text(why.move)}{toward}")
    for event in why.move_events:
        lines.extend(f"  {text}" for text in _event_lines(spec, event))
    if why.after is not None:
        lines.append(
            f"  after it: {_goal_name(why.after)} ({why.after.label}), {_distance_text(why.after)}"
        )
    for output in why.outputs:
        lines.extend(_output_lines(output, following=why.goal is not None))
    return "\n".join(lines)


def render_options(options: Options) -> str:
    """The answer of ``options`` as text: one line per move."""
    lines = [f"options before step {options.step}:"]
    if options.violations:
        lines.append("the next inputs break the environment's assumptions (no strategy move):")
        for ref in options.violations:
            lines.extend(_formula_lines(ref, "  "))
    count = f"{options.total} move{'s' if options.total != 1 else ''}"
    lines.append(f"{count} keep the vehicle in its winning region")
    marks = ["* the controller's move"]
    if options.goal is not None:
        marks.append(f"+ the strategy's moves for {_goal_name(options.goal)}")
    if options.after is not None:
        marks.append(f"distance: ring toward {_goal_name(options.after)} after the move")
    lines.append("(" + "; ".join(marks) + ")")
    for move in options.moves:
        mark = ("*" if move.chosen else " ") + ("+" if move.strategy else " ")
        behaviors = ",".join(move.behaviors) or "-"
        other = "".join(f" {n}={v}" for n, v in move.other)
        distance = "-" if move.distance is None else str(move.distance)
        lines.append(
            f"  {mark} {move.region or '-':<10} {behaviors + other:<32} distance {distance}"
        )
    if options.total > len(options.moves):
        lines.append(f"  ... and {options.total - len(options.moves)} more")
    return "\n".join(lines)


# --- arguments ---------------------------------------------------------------------------


def _arity(command: str, args: list[str], count: int, usage: str) -> None:
    if len(args) != count:
        raise StepperError(
            f"{command} takes {count or 'no'} argument{'s' if count != 1 else ''}",
            f"write {usage}",
            "step-usage",
        )


def _count(command: str, args: list[str]) -> int:
    if not args:
        return 1
    if len(args) == 1 and args[0].isdigit() and 1 <= int(args[0]) <= MAX_REPEAT:
        return int(args[0])
    raise StepperError(
        f"{command} takes an optional number of steps, not {' '.join(args)!r}",
        f"write {command} or {command} N with 1 <= N <= {MAX_REPEAT}",
        "step-usage",
    )
