"""The symbolic executor (BDD strategy, no explicit machine) behaves like the explicit one."""

from __future__ import annotations

import random

from playcall.pipeline import load_spec, synthesize
from playcall.runtime.executor import AssumptionBroken, Executor, Fallback, Resynchronized
from playcall.runtime.symbolic import SymbolicExecutor
from playcall.spec.evaluate import holds_safety

from .conftest import ISR


def _pair() -> tuple[Executor, SymbolicExecutor]:
    result = synthesize(load_spec(ISR).spec, explicit=True)
    assert result.controller is not None and result.explicit is not None
    return Executor(result.explicit), SymbolicExecutor(result.controller)


def test_same_outputs_as_the_explicit_machine_on_admissible_runs() -> None:
    explicit, symbolic = _pair()
    rng = random.Random(7)
    spec = explicit.spec
    commands = [v.name for v in spec.variables if v.role == "command"]
    sensors = [v.name for v in spec.variables if v.role in ("mission", "health")]
    for _run in range(20):
        a, b = explicit.reset(), symbolic.reset()
        assert a.values == b.values and a.goal == b.goal
        for _ in range(40):
            current = explicit.values
            for _try in range(50):
                nxt = {k: current[k] for k in commands + sensors}
                if rng.random() < 0.3:
                    for c in commands:
                        nxt[c] = 0
                    pick = rng.choice([*commands, None])
                    if pick:
                        nxt[pick] = 1
                for s in sensors:
                    if rng.random() < 0.15:
                        nxt[s] = 1 - nxt[s]
                full = dict(current)
                full.update(nxt)
                if all(
                    holds_safety(f.formula, current, full, explicit.enums) for f in spec.env_safety
                ):
                    break
            else:
                nxt = {k: current[k] for k in commands + sensors}
            a, b = explicit.step(nxt), symbolic.step(nxt)
            assert not a.events and not b.events
            assert a.values == b.values and a.goal == b.goal


def test_symbolic_executor_detects_violations_and_falls_back_safely() -> None:
    _, symbolic = _pair()
    symbolic.reset()
    base = {v.name: 0 for v in symbolic.spec.variables if v.owner == "env"}
    base.update(Fuel=1, Sensor=1)
    symbolic.step({**base, "TrackTargetBC": 1})
    before = symbolic.values
    result = symbolic.step({**base, "TrackTargetBC": 1, "SearchForest": 1})
    kinds = {type(e) for e in result.events}
    assert {AssumptionBroken, Fallback} <= kinds and result.state is None
    after = symbolic.values
    assert all(
        holds_safety(f.formula, before, after, symbolic.enums) for f in symbolic.spec.sys_safety
    )
    again = symbolic.step({**base, "TrackTargetBC": 1})
    assert any(isinstance(e, Resynchronized) for e in again.events)
    assert symbolic.view().region == "R_BC" and symbolic.view().behaviors == ("SearchArea",)
