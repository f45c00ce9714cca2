"""The independent checker accepts synthesized controllers and catches corruptions."""

from __future__ import annotations

import random
from dataclasses import replace

from playcall.controller.model import Controller, ControllerState
from playcall.verify.checker import verify_controller

from .test_demo_figures import isr_controller


def test_isr_controller_verifies() -> None:
    result = verify_controller(isr_controller())
    assert result.ok, [v.message for v in result.violations]
    assert result.states > 10
    assert "GR(1) liveness (no fair cycle misses a goal)" in result.checked


def _with_states(c: Controller, states: list[ControllerState]) -> Controller:
    return replace(c, states=tuple(states))


def _with_successors(c: Controller, succ: list[tuple[int, ...]]) -> Controller:
    return replace(c, successors=tuple(succ))


def test_flipped_output_is_caught() -> None:
    c = isr_controller()
    rng = random.Random(1)
    outputs = [i for i, v in enumerate(c.spec.variables) if v.owner == "sys" and v.kind == "bool"]
    for _ in range(20):
        sid = rng.randrange(len(c.states))
        pos = rng.choice(outputs)
        states = list(c.states)
        values = list(states[sid].values)
        values[pos] = 1 - values[pos]
        states[sid] = replace(states[sid], values=tuple(values))
        result = verify_controller(_with_states(c, states))
        assert not result.ok
        violation = result.violations[0]
        assert violation.kind in ("safety", "initial")
        assert violation.counterexample is not None and violation.counterexample.views
        assert violation.formulas  # names the broken formula with its provenance


def test_dropped_transition_is_caught() -> None:
    c = isr_controller()
    rng = random.Random(2)
    for _ in range(20):
        sid = rng.randrange(len(c.states))
        succ = list(c.successors)
        dropped = list(succ[sid])
        dropped.pop(rng.randrange(len(dropped)))
        succ[sid] = tuple(dropped)
        result = verify_controller(_with_successors(c, succ))
        assert not result.ok
        assert result.violations[0].kind == "missing-successor"
        assert result.violations[0].counterexample is not None


def test_redirected_successor_is_caught() -> None:
    c = isr_controller()
    rng = random.Random(3)
    inputs = c.input_positions
    for _ in range(20):
        sid = rng.randrange(len(c.states))
        succ = list(c.successors)
        row = list(succ[sid])
        k = rng.randrange(len(row))
        old = c.states[row[k]]
        # a target with other inputs: the original inputs lose their successor
        other = next(
            s.id
            for s in c.states
            if tuple(s.values[p] for p in inputs) != tuple(old.values[p] for p in inputs)
        )
        row[k] = other
        succ[sid] = tuple(row)
        result = verify_controller(_with_successors(c, succ))
        assert not result.ok
        assert result.violations[0].counterexample is not None


def test_liveness_corruption_is_caught_with_a_cycle() -> None:
    """A vehicle that hovers in R_o forever while TrackTargetBC is called and it is
    healthy breaks the play's liveness goal; only the cycle check can see it."""
    c = isr_controller()
    stuck = next(
        s.id
        for s in c.states
        if c.view(s.id).region == "R_o"
        and c.view(s.id).play == "TrackTargetBC"
        and dict(c.view(s.id).sensors)
        == {"Target": False, "DataOut": False, "Fuel": True, "Sensor": True}
    )
    key = tuple(c.states[stuck].values[p] for p in c.input_positions)
    succ = list(c.successors)
    succ[stuck] = tuple(
        stuck if tuple(c.states[t].values[p] for p in c.input_positions) == key else t
        for t in succ[stuck]
    )
    result = verify_controller(_with_successors(c, succ))
    assert not result.ok
    violation = result.violations[0]
    assert violation.kind == "liveness"
    assert "TrackTargetBC" in violation.message
    assert violation.counterexample is not None and stuck in violation.counterexample.cycle
