"""Executor: Mealy stepping, assumption monitoring, safe fallback; random scenarios."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from playcall.runtime.executor import (
    AssumptionBroken,
    Executor,
    ExecutorError,
    Fallback,
    Resynchronized,
)
from playcall.spec.evaluate import EnumTable, evaluate, holds_safety

from .test_demo_figures import isr_controller


def inputs(**on: bool) -> dict[str, int]:
    controller = isr_controller()
    base = {v.name: 0 for v in controller.spec.variables if v.owner == "env"}
    base.update({"Fuel": 1, "Sensor": 1})
    base.update({k: int(v) for k, v in on.items()})
    return base


def test_step_follows_the_controller() -> None:
    ex = Executor(isr_controller())
    first = ex.reset()
    assert first.state is not None and not first.events
    result = ex.step(inputs(TrackTargetBC=True))
    assert result.events == ()
    view = ex.view()
    assert view.region == "R_BC" and view.behaviors == ("SearchArea",)


def test_unknown_and_missing_inputs_are_typed_errors() -> None:
    ex = Executor(isr_controller())
    ex.reset()
    with pytest.raises(ExecutorError, match="unknown input"):
        ex.step({**inputs(), "Bogus": 1})
    partial = inputs()
    del partial["Fuel"]
    with pytest.raises(ExecutorError, match="missing input"):
        ex.step(partial)


def _safe(spec, before, after) -> bool:  # type: ignore[no-untyped-def]
    enums = EnumTable(spec)
    return all(holds_safety(f.formula, before, after, enums) for f in spec.sys_safety)


def test_two_plays_at_once_is_detected_and_falls_back_safely() -> None:
    controller = isr_controller()
    ex = Executor(controller)
    ex.reset()
    ex.step(inputs(TrackTargetBC=True))
    before = ex.values
    result = ex.step(inputs(TrackTargetBC=True, SearchForest=True))
    kinds = [type(e) for e in result.events]
    assert AssumptionBroken in kinds and Fallback in kinds
    violation = next(e for e in result.events if isinstance(e, AssumptionBroken))
    assert any(label.startswith("mutex:") for label in violation.labels)
    assert any("(5)" in d for d in violation.descriptions)
    assert result.state is None
    after = ex.values
    # the fallback never breaks the system's safety formulas; it holds the region
    assert _safe(controller.spec, before, after)
    assert ex.view().region == "R_BC"
    # back to one play: the executor re-enters the controller
    again = ex.step(inputs(TrackTargetBC=True))
    assert any(isinstance(e, Resynchronized) for e in again.events)
    assert again.state is not None
    assert ex.view().behaviors == ("SearchArea",)


def test_dropping_data_out_before_delivery_breaks_the_user_assumption() -> None:
    ex = Executor(isr_controller())
    ex.reset()
    while ex.view().region != "R_F":
        ex.step(inputs(SearchForest=True))
    ex.step(inputs(SearchForest=True, DataOut=True))  # storage full, far from R_CS
    assert "DeliverData" not in ex.view().behaviors
    result = ex.step(inputs(SearchForest=True, DataOut=False))
    violation = next(e for e in result.events if isinstance(e, AssumptionBroken))
    assert violation.labels == ("assumption:1:safety",)


def test_initial_inputs_outside_theta_e_fall_back() -> None:
    ex = Executor(isr_controller())
    result = ex.reset(inputs(TrackTargetBC=True))
    assert any(isinstance(e, AssumptionBroken) for e in result.events)
    assert result.state is None


def _random_admissible(rng: random.Random, ex: Executor, current: dict[str, int]) -> dict[str, int]:
    spec = ex.spec
    enums = ex.enums
    commands = [v.name for v in spec.variables if v.role == "command"]
    sensors = [v.name for v in spec.variables if v.role in ("mission", "health")]
    for _ in range(100):
        nxt = {k: current[k] for k in commands + sensors}
        if rng.random() < 0.3:
            for c in commands:
                nxt[c] = 0
            choice = rng.choice([*commands, None])
            if choice:
                nxt[choice] = 1
        for s in sensors:
            if rng.random() < 0.15:
                nxt[s] = 1 - nxt[s]
        full = dict(current)
        full.update(nxt)
        if all(holds_safety(f.formula, current, full, enums) for f in spec.env_safety):
            return nxt
    return {k: current[k] for k in commands + sensors}


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_scenarios_satisfy_safety_and_reach_goals(seed: int) -> None:
    """Random calls and sensor changes within the assumptions: every step satisfies every
    system safety formula, and a goal whose premise holds for a whole phase is met."""
    rng = random.Random(seed)
    controller = isr_controller()
    ex = Executor(controller)
    ex.reset()
    spec = controller.spec
    enums = EnumTable(spec)
    phase_length = 12
    for _phase in range(6):
        held = _random_admissible(rng, ex, ex.values)
        met = [False] * len(spec.sys_liveness)
        for _ in range(phase_length):
            before = ex.values
            nxt = dict(before)
            nxt.update(held)
            if not all(holds_safety(f.formula, before, nxt, enums) for f in spec.env_safety):
                held = {k: before[k] for k in held}
            result = ex.step(held)
            assert not result.events, [e.describe() for e in result.events]
            assert _safe(spec, before, ex.values)
            for j, goal in enumerate(spec.sys_liveness):
                met[j] = met[j] or evaluate(goal.formula, ex.values, None, enums)
        assert all(met), [g.label for g, m in zip(spec.sys_liveness, met, strict=True) if not m]
