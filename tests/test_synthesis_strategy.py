"""Strategies on random realizable specs, checked explicitly: the explicit machine
implements the spec (init, safety per transition, goal counter, no bad cycles), the
symbolic strategy steps correctly on random runs, and output is deterministic."""

from __future__ import annotations

import random

import pytest

from playcall.symbolic import ContextOptions
from playcall.synthesis import (
    ExplicitMachine,
    InadmissibleInputs,
    SolverOptions,
    StateLimitExceeded,
    StrategyError,
    SymbolicStrategy,
    counterstrategy,
    explicit_machine,
    play_counterstrategy,
    solve,
)

from .support.checks import SpecChecker, check_losing_run, check_machine, random_runs
from .support.randspec import random_spec


def test_explicit_machines_implement_random_specs() -> None:
    checked = {"slugs": 0, "robotics": 0}
    for seed in range(5000, 5260):
        spec = random_spec(seed, liveness_next=seed % 4 == 0)
        for semantics in ("slugs", "robotics"):
            sol = solve(spec, semantics=semantics)
            if not sol.realizable:
                continue
            machine = explicit_machine(sol)
            check_machine(spec, machine, semantics)
            checked[semantics] += 1
    assert checked["slugs"] > 60 and checked["robotics"] > 100


def test_symbolic_strategy_random_runs() -> None:
    rng = random.Random(11)
    steps = 0
    for seed in range(6000, 6150):
        spec = random_spec(seed)
        sol = solve(spec)
        if sol.realizable:
            steps += random_runs(spec, SymbolicStrategy(sol), rng, runs=4, steps=25)
    assert steps > 2000


def test_losing_runs_of_random_unrealizable_specs() -> None:
    reasons: dict[str, int] = {}
    for seed in range(7000, 7200):
        spec = random_spec(seed)
        for semantics in ("slugs", "robotics"):
            sol = solve(spec, semantics=semantics)
            if sol.realizable:
                continue
            run = play_counterstrategy(counterstrategy(sol))
            check_losing_run(spec, run, semantics)
            reasons[run.reason] = reasons.get(run.reason, 0) + 1
    assert set(reasons) == {"initial", "deadlock", "liveness"}, reasons


def test_goal_counter_progresses_on_runs() -> None:
    rng = random.Random(3)
    runs = 0
    for seed in range(8000, 8900):
        spec = random_spec(seed)
        if len(spec.sys_liveness) < 2 or spec.env_liveness:
            continue
        sol = solve(spec)
        if not sol.realizable:
            continue
        machine = explicit_machine(sol)
        if not machine.initial:
            continue
        chk = SpecChecker(spec)
        n = len(machine.states)
        # without environment liveness every long run visits every goal, late too
        for _ in range(5):
            state = rng.choice(machine.initial)
            path = [state]
            for _ in range(4 * n + 4):
                succ = machine.successors[state]
                if not succ:
                    break
                state = rng.choice(succ)
                path.append(state)
            else:
                tail = [chk.tup(machine.states[k].valuation) for k in path[2 * n:]]
                for j in range(len(spec.sys_liveness)):
                    assert any(chk.sys_goal(j, v) for v in tail), (seed, j)
                runs += 1
    assert runs > 30


def _machine(seed: int, options: SolverOptions | None = None) -> ExplicitMachine:
    return explicit_machine(solve(random_spec(seed), options=options))


def test_machines_are_deterministic_across_orders_and_reordering() -> None:
    variants = [
        SolverOptions(context=ContextOptions(reordering="dynamic")),
        SolverOptions(context=ContextOptions(reordering="sift", variable_order="outputs_first")),
        SolverOptions(cluster_nodes=0, recycle=False),
        SolverOptions(form="combined"),
    ]
    compared = 0
    for seed in range(9000, 9120):
        spec = random_spec(seed)
        if not solve(spec).realizable:
            continue
        reference = _machine(seed)
        assert _machine(seed) == reference
        for options in variants:
            assert _machine(seed, options) == reference, (seed, options)
        compared += 1
    assert compared > 30


def test_state_limit() -> None:
    seed = next(s for s in range(100) if solve(random_spec(s)).realizable
                and len(explicit_machine(solve(random_spec(s)))) > 3)
    with pytest.raises(StateLimitExceeded, match="more than 2 states"):
        explicit_machine(solve(random_spec(seed)), max_states=2)


def test_step_api_validates_inputs() -> None:
    seed = next(s for s in range(200) if solve(random_spec(s)).realizable
                and any(v.owner == "env" for v in random_spec(s).variables))
    sol = solve(random_spec(seed))
    strategy = SymbolicStrategy(sol)
    state = next(iter(strategy.initial_states()))
    assert strategy.initial(dict(state.valuation)) == state
    assert strategy.initial(
        {n: v for n, v in state.valuation if n in strategy.inputs},
        {n: v for n, v in state.valuation if n in strategy.outputs},
    ) == state
    with pytest.raises(StrategyError, match="missing value"):
        strategy.step(state, {})
    allowed = {tuple(sorted(d.items())) for d in strategy.admissible_inputs(state)}
    ctx = sol.context
    every = list(ctx.iter_valuations(ctx.true, strategy.inputs))
    forbidden = [d for d in every if tuple(sorted(d.items())) not in allowed]
    for inputs in forbidden:
        with pytest.raises(InadmissibleInputs):
            strategy.step(state, inputs)
    for inputs in strategy.admissible_inputs(state):
        nxt = strategy.step(state, inputs)
        assert {n: nxt[n] for n in strategy.inputs} == inputs
