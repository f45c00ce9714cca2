"""A counter-play as a scenario: the failing test that an unrealizable playbook's fix must pass.

``playcall explain PLAYBOOK --scenario FILE`` writes the counter-play of
:func:`playcall.verify.explain.explain` as a scenario file. Its events are the
environment's moves of the counter-play (the operator's calls and the sensor changes,
step by step; a lasso's loop is repeated, see :data:`MIN_STEPS`), and its ``expect:``
says what the vehicle could not do:

* the environment keeps the vehicle from a goal forever (a lasso): ``{after: A, by: N,
  goal: G}``, the blocked goal G met somewhere from the step the loop starts (A) to the
  end of the replay (N);
* the vehicle has no move left (a deadlock) or no initial state: ``{never: fallback}``,
  the vehicle stays under its controller (a controller that has no move falls back).

An unrealizable playbook has no controller, so the scenario is meant for the **fixed**
playbook: its ``playbook:`` key names the playbook file, which the designer then edits
until ``playcall simulate FILE`` (or ``playcall test``) passes. On the counter-play
itself the expectation fails, and :func:`counterplay_trace` gives that run as a
:class:`~playcall.sim.trace.Trace` (the counter-play's own vehicle moves; at a deadlock a
last step in which the vehicle has no move, reported as a fallback), so that
``explain`` can show where it fails. A fix that adds an assumption ruling out this
environment makes the replay break that assumption: the run then reports the broken
assumption at the step where the replay leaves the assumptions.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from playcall.controller.model import view_valuation
from playcall.sim.discrete import lanes_of_spec
from playcall.sim.expect import Condition, Expectation, goal_name
from playcall.sim.scenario import Scenario, ScenarioEvent
from playcall.sim.trace import Trace, TraceEvent, TraceStep
from playcall.spec.model import GR1Spec
from playcall.verify.explain import CounterPlay

MIN_STEPS = 24
"""A lasso's loop is repeated at least three times and until the replay has at least this
many steps from the loop's start, so that a fixed playbook's vehicle, whose moves differ
from the counter-play's, has room to meet the goal."""

Values = tuple[tuple[str, int], ...]


def _inputs(spec: GR1Spec, values: Values | dict[str, int]) -> dict[str, int]:
    given = dict(values)
    return {v.name: int(given[v.name]) for v in spec.variables if v.owner == "env"}


def _schedule(counterplay: CounterPlay) -> tuple[list[int], int]:
    """The counter-play's state (index) answered at each scenario step, and the scenario
    step at which the loop starts (0 when there is no loop)."""
    n = len(counterplay.steps)
    start = counterplay.loop_start
    if start is None or n == 0:
        return list(range(1, n)), 0
    length = n - start
    repeats = max(3, math.ceil(MIN_STEPS / length))
    order = list(range(1, n)) + [start + (k % length) for k in range((repeats - 1) * length)]
    return order, max(0, start - 1)


def _events(
    spec: GR1Spec, previous: dict[str, int], current: dict[str, int], at: int
) -> list[ScenarioEvent]:
    """The events that turn the inputs ``previous`` into ``current`` at step ``at``: one
    call (or cancel) when the plays change, then the changed sensors."""
    commands = [v.name for v in spec.variables if v.role == "command"]
    out: list[ScenarioEvent] = []
    before = {c for c in commands if previous.get(c)}
    after = {c for c in commands if current.get(c)}
    settings: list[tuple[str, bool]] = []
    if before != after:
        if len(after) <= 1:
            out.append(ScenarioEvent(at, next(iter(after), None), True))
        else:  # two plays at once (no one-play-at-a-time assumption): set each command
            settings.extend((c, c in after) for c in commands if (c in before) != (c in after))
    for var in spec.variables:
        changed = previous.get(var.name) != current.get(var.name)
        if var.owner == "env" and var.role != "command" and changed:
            settings.append((var.name, bool(current[var.name])))
    if settings:
        out.append(ScenarioEvent(at, set=tuple(settings)))
    return out


def counterplay_scenario(
    counterplay: CounterPlay,
    spec: GR1Spec,
    playbook: str | Path,
    scenario: str | Path,
) -> Scenario:
    """The scenario that replays ``counterplay`` (of ``spec``, compiled from the playbook
    file ``playbook``), to be written at ``scenario`` (its ``playbook:`` key is the
    playbook's path relative to the scenario's folder). See the module docstring."""
    source = Path(scenario)
    target, folder = Path(playbook).resolve(), source.resolve().parent
    if os.path.commonpath([target, folder]) == target.anchor:  # nothing in common: absolute
        ref = target.as_posix()
    else:
        ref = Path(os.path.relpath(target, folder)).as_posix()
    order, loop_step = _schedule(counterplay)
    first = (
        _inputs(spec, counterplay.steps[0].values)
        if counterplay.steps
        else _inputs(spec, dict(counterplay.initial_inputs))
        if counterplay.initial_inputs
        else {}
    )
    events: list[ScenarioEvent] = []
    previous = first
    for at, index in enumerate(order):
        current = _inputs(spec, counterplay.steps[index].values)
        events.extend(_events(spec, previous, current, at))
        previous = current
    steps = len(order)
    expect: list[Expectation] = []
    goal = _blocked_goal(counterplay, spec)
    if counterplay.reason == "liveness" and goal is not None and steps > 0:
        expect.append(Expectation("by", Condition(goal=(goal,)), steps - 1, loop_step))
    else:
        if counterplay.reason == "deadlock" and counterplay.final_inputs is not None:
            events.extend(_events(spec, previous, _inputs(spec, counterplay.final_inputs), steps))
            steps += 1
        expect.append(Expectation("never", Condition(event=("fallback",))))
    return Scenario(
        title=f"replay of the counter-play of {spec.name}",
        steps=max(1, steps),
        events=tuple(events),
        playbook=source.parent / ref,
        source=str(source),
        expect=tuple(expect),
        description=counterplay.summary,
        playbook_ref=ref,
    )


def _blocked_goal(counterplay: CounterPlay, spec: GR1Spec) -> str | None:
    for formula in spec.sys_liveness:
        if counterplay.blocked_label and formula.label == counterplay.blocked_label:
            return goal_name(formula)
    return None


def counterplay_trace(counterplay: CounterPlay, spec: GR1Spec, scenario: Scenario) -> Trace:
    """The counter-play's own run over the steps of its replay ``scenario`` (made by
    :func:`counterplay_scenario`): the vehicle's moves are the counter-play's; at a
    deadlock the last step holds the outputs and reports a fallback (the vehicle has no
    move), and with no initial state every step does."""
    order, _ = _schedule(counterplay)
    steps: list[TraceStep] = []
    for at, index in enumerate(order):
        values = counterplay.steps[index].values
        steps.append(_step(spec, at, values))
    no_move = TraceEvent(
        "fallback",
        "no move keeps the safety formulas (the counter-play's deadlock)",
        reason="the vehicle has no move",
    )
    final = counterplay.final_inputs
    if counterplay.reason == "deadlock" and final is not None and counterplay.steps:
        held = dict(counterplay.steps[-1].values)
        held.update(dict(final))
        steps.append(_step(spec, len(steps), tuple(held.items()), no_move))
    if counterplay.reason == "initial":
        given = dict(counterplay.initial_inputs)
        for var in spec.variables:
            given.setdefault(var.name, var.low)
        steps = [_step(spec, t, tuple(given.items()), no_move) for t in range(scenario.steps)]
    return Trace(f"counter-play: {counterplay.summary}", lanes_of_spec(spec), tuple(steps))


def _step(spec: GR1Spec, at: int, values: Values, event: TraceEvent | None = None) -> TraceStep:
    given = dict(values)
    view = view_valuation(spec, given)
    details = (event,) if event is not None else ()
    return TraceStep(
        step=at,
        play=view.play,
        sensors=view.sensors,
        region=view.region or "",
        behaviors=view.behaviors,
        events=tuple(e.kind for e in details),
        details=details,
        values=tuple((v.name, int(given[v.name])) for v in spec.variables),
    )
