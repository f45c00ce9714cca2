"""Discrete simulation: run a controller through a scenario and record the trace.

The discrete abstraction of the paper: one step is one move of the controller (the
vehicle changes region at most to a neighbour and switches behaviors). See
:mod:`playcall.sim.scenario` for the step semantics.
"""

from __future__ import annotations

from playcall.controller.model import view_valuation
from playcall.controller.symbolic import AnyController
from playcall.ltl.printers import to_ascii
from playcall.runtime.executor import AssumptionBroken, Fallback, RuntimeEvent, StepResult
from playcall.runtime.symbolic import make_executor
from playcall.sim.classifier import Classifier
from playcall.sim.scenario import Scenario
from playcall.sim.trace import Lanes, Trace, TraceEvent, TraceStep
from playcall.spec.model import GR1Spec
from playcall.spec.render import full_formula


def lanes_of(controller: AnyController) -> Lanes:
    """The timeline lanes of a controller's playbook."""
    return lanes_of_spec(controller.spec)


def lanes_of_spec(spec: GR1Spec) -> Lanes:
    """The timeline lanes of a specification: plays, sensors, behaviors, regions."""
    plays = tuple(v.name for v in spec.variables if v.role == "command")
    missions = tuple(v.name for v in spec.variables if v.role == "mission")
    healths = tuple(v.name for v in spec.variables if v.role == "health")
    behaviors: list[str] = []
    regions: tuple[str, ...] = ()
    for var in spec.variables:
        if var.role == "behavior":
            behaviors.extend(var.values[1:] if var.kind == "enum" else (var.name,))
        elif var.role == "region" and var.kind == "enum":
            regions = var.values
    return Lanes(plays, missions, healths, tuple(behaviors), regions)


def trace_event(spec: GR1Spec, event: RuntimeEvent) -> TraceEvent:
    """An executor's event in the trace's terms (its message without the executor's own
    step number, which counts from the reset, not from the scenario's first step)."""
    message = event.describe().removeprefix(f"step {event.step}: ")
    if isinstance(event, AssumptionBroken):
        formulas = tuple(
            to_ascii(full_formula("env_init" if f in spec.env_init else "env_safety", f.formula))
            for f in event.formulas
        )
        return TraceEvent(event.kind, message, event.labels, event.descriptions, formulas)
    if isinstance(event, Fallback):
        return TraceEvent(event.kind, message, reason=event.reason)
    return TraceEvent(event.kind, message)


def trace_step(controller: AnyController, result: StepResult, step: int) -> TraceStep:
    values = dict(result.values)
    view = view_valuation(controller.spec, values)
    return TraceStep(
        step=step,
        play=view.play,
        sensors=view.sensors,
        region=view.region or "",
        behaviors=view.behaviors,
        state=result.state,
        goal=result.goal,
        events=tuple(e.kind for e in result.events),
        details=tuple(trace_event(controller.spec, e) for e in result.events),
        values=tuple((v.name, int(values[v.name])) for v in controller.spec.variables),
    )


def simulate(controller: AnyController, scenario: Scenario) -> tuple[Trace, TraceStep]:
    """Run ``scenario``; return the trace (one step per reaction) and the initial state.

    With a classifier (the scenario's ``classifier:``) the events set the true sensor
    values and the controller reads them through it, one sample per step; the trace shows
    what the controller read."""
    executor = make_executor(controller)
    start = executor.reset()
    initial = trace_step(controller, start, -1)
    world = executor.default_initial_inputs()
    commands = [v.name for v in controller.spec.variables if v.role == "command"]
    pending = list(scenario.events)
    steps: list[TraceStep] = []
    sensors = [
        v.name for v in controller.spec.variables if v.owner == "env" and v.role != "command"
    ]
    classifier = Classifier(scenario.classifier, scenario.seed) if scenario.classifier else None
    for t in range(scenario.steps):
        while pending and pending[0].at <= t:
            event = pending.pop(0)
            if event.has_call:
                for command in commands:
                    world[command] = 0
                if event.call is not None:
                    world[event.call] = 1
            for name, value in event.set:
                world[name] = int(value)
        inputs = dict(world)
        if classifier is not None:
            inputs.update(classifier.sample({n: bool(world[n]) for n in sensors}))
        result = executor.step(inputs)
        steps.append(trace_step(controller, result, t))
    title = scenario.title or controller.name
    return Trace(title, lanes_of(controller), tuple(steps)), initial
