"""The symbolic verifier accepts synthesized BDD controllers and catches corruptions.

Real BDDs throughout: controllers are synthesized, corrupted by rewriting their BDDs
(``dataclasses.replace`` on the frozen controller), and every witness the verifier reports
is checked against the spec with the explicit evaluator (:mod:`playcall.spec.evaluate`),
which shares no code with it. The explicit checker (:mod:`playcall.verify.checker`) is
run next to it on small controllers, on the engine's explicit machine and on the machine
the executor runs from a (corrupted) symbolic controller.
"""

from __future__ import annotations

import itertools
import random
import sys
from collections.abc import Iterator, Mapping
from dataclasses import replace
from functools import cache
from pathlib import Path

import pytest

from playcall.controller.build import controller_from_machine, symbolic_controller
from playcall.controller.model import Controller, ControllerState
from playcall.controller.symbolic import SymbolicController
from playcall.ltl.ast import Arith, Compare, IntConst, IntVar, Next, Not, Or, Var, conj
from playcall.pipeline import load_spec
from playcall.spec.evaluate import EnumTable, evaluate, holds_safety
from playcall.spec.model import GR1Spec, SpecFormula, Variable
from playcall.symbolic.backend import Node
from playcall.symbolic.context import SymbolicContext
from playcall.synthesis import explicit_machine, solve
from playcall.verify.checker import verify_controller
from playcall.verify.symbolic import (
    CHECKS,
    SymbolicVerificationError,
    SymbolicVerificationResult,
    SymbolicViolation,
    _Encoder,
    verify_symbolic,
)

from .conftest import ROOT
from .support.randspec import random_spec

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.generators import amba, arbiter, genbuf

ISR = ROOT / "examples" / "isr" / "playbook.yaml"
HARBOR = ROOT / "examples" / "harbor" / "playbook.yaml"
PLAYBOOKS = [
    ISR,
    HARBOR,
    ROOT / "tests" / "playbooks" / "isr.yaml",
    ROOT / "tests" / "playbooks" / "geometry.yaml",
]

Values = dict[str, int]


# --- helpers ---------------------------------------------------------------------------


@cache
def _spec(path: Path) -> GR1Spec:
    return load_spec(path).spec


def _controller(spec: GR1Spec, semantics: str = "slugs") -> SymbolicController:
    solution = solve(spec, semantics=semantics)  # type: ignore[arg-type]
    assert solution.realizable
    return symbolic_controller(solution)


@cache
def _isr(semantics: str = "slugs") -> SymbolicController:
    return _controller(_spec(ISR), semantics)


def _domain(var: Variable) -> range:
    return range(var.low, var.high + 1)


def _valuations(variables: tuple[Variable, ...]) -> Iterator[Values]:
    names = [v.name for v in variables]
    for combo in itertools.product(*(_domain(v) for v in variables)):
        yield dict(zip(names, combo, strict=True))


def _safe(spec: GR1Spec, part: tuple[SpecFormula, ...], cur: Values, nxt: Values) -> bool:
    enums = EnumTable(spec)
    return all(holds_safety(f.formula, cur, nxt, enums) for f in part)


def _admissible(spec: GR1Spec, cur: Values) -> list[Values]:
    """The next input valuations the environment's safety allows in ``cur`` (env safety
    mentions next inputs only in these specs)."""
    out = []
    for inputs in _valuations(spec.inputs):
        nxt = {**cur, **inputs}
        if _safe(spec, spec.env_safety, cur, nxt):
            out.append(inputs)
    return out


def _cube(c: SymbolicController, values: Mapping[str, int], names: list[str], *, nxt: bool) -> Node:
    return c.context.minterm({n: values[n] for n in names}, next=nxt)


def _names(spec: GR1Spec) -> list[str]:
    return [v.name for v in spec.variables]


def _inputs(spec: GR1Spec) -> list[str]:
    return [v.name for v in spec.inputs]


def _outputs(spec: GR1Spec) -> list[str]:
    return [v.name for v in spec.outputs]


def _with_moves(c: SymbolicController, j: int, node: Node) -> SymbolicController:
    moves = list(c.moves)
    moves[j] = node
    return replace(c, moves=tuple(moves))


def _walk(c: SymbolicController, seed: int, steps: int) -> list[tuple[Values, int]]:
    """States (values, goal counter) the executor visits on a random admissible run."""
    spec = c.spec
    rng = random.Random(seed)
    first = None
    for inputs in _valuations(spec.inputs):
        first = c.initial_state(inputs)
        if first is not None:
            break
    if first is None:  # no admissible initial input: the spec holds vacuously
        return []
    values, goal = first
    out = [(values, goal)]
    for _ in range(steps):
        admissible = _admissible(spec, values)
        if not admissible:  # the environment cannot move: every run ends here
            break
        step = c.successor(values, goal, rng.choice(admissible))
        assert step is not None
        values, goal = step
        out.append((values, goal))
    return out


def _kinds(result: SymbolicVerificationResult) -> set[str]:
    return {v.kind for v in result.violations}


def _only(result: SymbolicVerificationResult, kind: str) -> SymbolicViolation:
    assert not result.ok
    found = [v for v in result.violations if v.kind == kind]
    assert found, [v.message for v in result.violations]
    return found[0]


def _formula(spec: GR1Spec, described: str) -> SpecFormula:
    """The spec formula a violation's description names (``label (provenance)``)."""
    for _, part in spec.parts():
        for f in part:
            if described == f.label or described.startswith(f.label + " ("):
                return f
    raise AssertionError(f"no formula {described!r}")


def _is_move(c: SymbolicController, j: int, cur: Values, nxt: Values) -> bool:
    return c.context.evaluate(c.moves[j], cur, nxt)


def _goal_holds(spec: GR1Spec, j: int, cur: Values, nxt: Values) -> bool:
    if not spec.sys_liveness:
        return True
    return evaluate(spec.sys_liveness[j].formula, cur, nxt, EnumTable(spec))


# --- synthesized controllers verify ------------------------------------------------------


@pytest.mark.parametrize("path", PLAYBOOKS, ids=lambda p: p.name)
@pytest.mark.parametrize("semantics", ["slugs", "robotics"])
def test_playbook_controllers_verify(path: Path, semantics: str) -> None:
    spec = _spec(path)
    solution = solve(spec, semantics=semantics)  # type: ignore[arg-type]
    if not solution.realizable:
        pytest.skip("unrealizable under these semantics")
    result = verify_symbolic(symbolic_controller(solution))
    assert result.ok, [v.message for v in result.violations]
    assert result.checked == CHECKS
    assert result.move_nodes > 0 and len(result.goal_move_nodes) == result.goals
    assert result.summary().startswith("verified symbolically: moves ")
    assert result.summary().endswith("GR(1) liveness (no fair cycle avoids a goal)")
    assert result.seconds >= sum(t for _, t in result.phases) * 0.5


@pytest.mark.parametrize(
    "spec", [arbiter(4), genbuf(3), amba(2)], ids=["arbiter4", "genbuf3", "amba2"]
)
@pytest.mark.parametrize("semantics", ["slugs", "robotics"])
def test_benchmark_controllers_verify(spec: GR1Spec, semantics: str) -> None:
    solution = solve(spec, semantics=semantics)  # type: ignore[arg-type]
    if not solution.realizable:
        pytest.skip("unrealizable under these semantics")
    result = verify_symbolic(symbolic_controller(solution))
    assert result.ok, [v.message for v in result.violations]


def test_random_controllers_verify_under_both_semantics() -> None:
    verified = {"slugs": 0, "robotics": 0, "step goals": 0}
    seed = 0
    while min(verified["slugs"], verified["robotics"]) < 30 or verified["step goals"] < 10:
        liveness_next = seed % 3 == 0
        spec = random_spec(5000 + seed, liveness_next=liveness_next)
        seed += 1
        for semantics in ("slugs", "robotics"):
            solution = solve(spec, semantics=semantics)
            if not solution.realizable:
                continue
            c = symbolic_controller(solution)
            result = verify_symbolic(c)
            assert result.ok, (spec.name, semantics, [v.message for v in result.violations])
            verified[semantics] += 1
            verified["step goals"] += any(c.goal_has_next)
        assert seed < 400


# --- the encoder agrees with the explicit evaluator --------------------------------------


def test_formula_encoding_agrees_with_the_evaluator() -> None:
    for seed in range(6):
        spec = random_spec(7000 + seed, liveness_next=True)
        ctx = SymbolicContext(spec.variables)
        enums = EnumTable(spec)
        names = _names(spec)
        by_values = _Encoder(ctx, spec)
        by_bits = _Encoder(ctx, spec, enumerate_limit=0)
        pairs = list(itertools.product(_valuations(spec.variables), repeat=2))
        sample = random.Random(seed).sample(pairs, min(len(pairs), 300))
        for _, part in spec.parts():
            for f in part:
                nodes = (by_values.encode(f.formula), by_bits.encode(f.formula))
                for cur, nxt in sample:
                    expected = evaluate(f.formula, cur, nxt, enums)
                    cube = ctx.minterm({n: cur[n] for n in names}) & ctx.minterm(
                        {n: nxt[n] for n in names}, next=True
                    )
                    for node in nodes:
                        assert ctx.holds(node, cube) == expected, (spec.name, f.label, cur, nxt)


def test_integer_terms_beyond_the_enumeration_limit() -> None:
    variables = (
        Variable("a", "env", "int", -7, 40),
        Variable("b", "sys", "int", 3, 90),
    )
    spec = GR1Spec("ints", variables)
    ctx = SymbolicContext(spec.variables)
    enc = _Encoder(ctx, spec)
    formulas = [
        Compare("<=", IntVar("b", primed=True), Arith("+", IntVar("a"), IntConst(5))),
        Compare("=", Arith("-", IntVar("b"), IntVar("a")), IntConst(-4)),
        Compare(">", Arith("+", IntVar("a"), IntVar("b")), IntVar("b", primed=True)),
        Compare("!=", IntVar("a"), IntConst(-7)),
    ]
    rng = random.Random(3)
    for f in formulas:
        node = enc.encode(f)
        for _ in range(300):
            cur = {"a": rng.randint(-7, 40), "b": rng.randint(3, 90)}
            nxt = {"a": rng.randint(-7, 40), "b": rng.randint(3, 90)}
            assert ctx.evaluate(node, cur, nxt) == evaluate(f, cur, nxt), (f, cur, nxt)


# --- corruptions are caught --------------------------------------------------------------


def _flip_candidates(c: SymbolicController) -> Iterator[tuple[int, Values, Values, Values]]:
    """(goal, state, executor's next state, a next state with other outputs that breaks
    system safety) along random runs of ISR."""
    spec = c.spec
    outputs = spec.outputs
    for seed in range(5):
        for values, goal in _walk(c, seed, 12):
            for inputs in _admissible(spec, values)[:4]:
                step = c.successor(values, goal, inputs)
                assert step is not None
                nxt = step[0]
                for other in _valuations(outputs):
                    bad = {**nxt, **other}
                    if bad != nxt and not _safe(spec, spec.sys_safety, values, bad):
                        yield goal, values, nxt, bad
                        break


def test_flipped_output_breaks_safety() -> None:
    c = _isr()
    spec = c.spec
    names, inputs = _names(spec), _inputs(spec)
    checked = 0
    for goal, cur, nxt, bad in itertools.islice(_flip_candidates(c), 0, 40, 5):
        where = _cube(c, cur, names, nxt=False) & _cube(c, nxt, inputs, nxt=True)
        moves = (c.moves[goal] & ~where) | (where & _cube(c, bad, names, nxt=True))
        result = verify_symbolic(_with_moves(c, goal, moves))
        violation = _only(result, "safety")
        assert violation.goal == goal
        witness = violation.witness
        assert witness is not None and witness.view is not None
        assert witness.values() == cur and witness.next_values() == bad
        assert witness.inputs == tuple((n, bad[n]) for n in inputs)
        broken = _formula(spec, violation.formulas[0])
        assert broken in spec.sys_safety
        assert not holds_safety(broken.formula, cur, bad, EnumTable(spec))
        assert broken.label in violation.message
        assert not result.summary().startswith("verified")
        checked += 1
    assert checked >= 5


def test_dropped_transition_is_a_missing_successor() -> None:
    c = _isr()
    spec = c.spec
    names, inputs = _names(spec), _inputs(spec)
    rng = random.Random(4)
    for values, goal in _walk(c, 7, 30)[::6]:
        chosen = rng.choice(_admissible(spec, values))
        where = _cube(c, values, names, nxt=False) & _cube(c, chosen, inputs, nxt=True)
        result = verify_symbolic(_with_moves(c, goal, c.moves[goal] & ~where))
        assert _kinds(result) == {"missing-successor"}, [v.message for v in result.violations]
        witness = result.violations[0].witness
        assert witness is not None
        assert witness.values() == values and dict(witness.inputs) == chosen
        assert result.violations[0].goal == goal
        # the inputs are admissible: the environment's safety allows them
        assert _safe(spec, spec.env_safety, values, {**values, **chosen})


def _self_loop_candidates(c: SymbolicController) -> Iterator[tuple[Values, int]]:
    """States the executor reaches where staying put is safe and admissible and the
    pursued goal does not hold, so that a loop there avoids the goal forever."""
    spec = c.spec
    for seed in range(10):
        for values, goal in _walk(c, seed, 25):
            if (
                not _goal_holds(spec, goal, values, values)
                and _safe(spec, spec.sys_safety, values, values)
                and _safe(spec, spec.env_safety, values, values)
                and all(
                    evaluate(f.formula, values, values, EnumTable(spec)) for f in spec.env_liveness
                )
            ):
                yield values, goal


def _with_self_loop(c: SymbolicController, values: Values, goal: int) -> SymbolicController:
    spec = c.spec
    names, inputs = _names(spec), _inputs(spec)
    here = _cube(c, values, names, nxt=False)
    where = here & _cube(c, values, inputs, nxt=True)
    loop = here & _cube(c, values, names, nxt=True)
    return _with_moves(c, goal, (c.moves[goal] & ~where) | loop)


def _check_fair_cycle(
    c: SymbolicController, corrupted: SymbolicController, violation: SymbolicViolation
) -> None:
    spec = c.spec
    enums = EnumTable(spec)
    witness = violation.witness
    assert witness is not None and violation.goal is not None
    cycle = [dict(v) for v in witness.cycle]
    assert cycle, "a fair cycle is reported"
    j = violation.goal
    steps = list(zip(cycle, cycle[1:] + cycle[:1], strict=True))
    for cur, nxt in steps:
        assert _is_move(corrupted, j, cur, nxt)
        assert _safe(spec, spec.env_safety, cur, nxt)
        assert not _goal_holds(spec, j, cur, nxt)
    for f in spec.env_liveness:
        assert any(evaluate(f.formula, cur, nxt, enums) for cur, nxt in steps)


def test_self_loop_away_from_the_goal_breaks_liveness() -> None:
    c = _isr()
    values, goal = next(_self_loop_candidates(c))
    corrupted = _with_self_loop(c, values, goal)
    result = verify_symbolic(corrupted)
    assert _kinds(result) == {"liveness"}, [v.message for v in result.violations]
    violation = result.violations[0]
    assert violation.goal == goal
    assert c.spec.sys_liveness[goal].label in violation.message
    _check_fair_cycle(c, corrupted, violation)
    assert violation.witness is not None and violation.witness.cycle == (tuple(values.items()),)


def test_liveness_with_environment_goals() -> None:
    c = _controller(_spec(HARBOR))
    assert len(c.spec.env_liveness) == 2
    values, goal = next(_self_loop_candidates(c))
    corrupted = _with_self_loop(c, values, goal)
    result = verify_symbolic(corrupted)
    assert _kinds(result) == {"liveness"}, [v.message for v in result.violations]
    _check_fair_cycle(c, corrupted, result.violations[0])


def test_unfair_loops_are_excused_and_fair_ones_are_not() -> None:
    """In the patrol spec the alarm clears infinitely often. Staying in B for as long as
    the alarm is on never reaches C, but only on runs where the alarm stays on: not a
    violation. A loop between A and B with the alarm off is one."""
    spec = _patrol()
    c = _controller(spec)
    names, inputs = _names(spec), _inputs(spec)
    stay = {"alarm": 1, "region": 1, "siren": 1}
    assert verify_symbolic(_with_self_loop(c, stay, 1)).ok
    a = {"alarm": 0, "region": 0, "siren": 0}
    b = {"alarm": 0, "region": 1, "siren": 0}
    moves = c.moves[1]
    for src, dst in ((a, b), (b, a)):
        here = _cube(c, src, names, nxt=False)
        where = here & _cube(c, dst, inputs, nxt=True)
        moves = (moves & ~where) | (here & _cube(c, dst, names, nxt=True))
    corrupted = _with_moves(c, 1, moves)
    result = verify_symbolic(corrupted)
    assert _kinds(result) == {"liveness"}
    assert result.violations[0].goal == 1
    _check_fair_cycle(c, corrupted, result.violations[0])


def test_corrupted_initial_states() -> None:
    c = _isr()
    spec = c.spec
    names, inputs = _names(spec), _inputs(spec)
    enums = EnumTable(spec)
    first = _walk(c, 0, 0)[0][0]
    # (1) an initial state that breaks the system's initial condition
    bad = dict(first)
    region = spec.variable("region")
    bad["region"] = (first["region"] + 1) % region.domain_size
    result = verify_symbolic(replace(c, initial=c.initial | _cube(c, bad, names, nxt=False)))
    violation = _only(result, "initial")
    assert violation.witness is not None and violation.witness.values() == bad
    broken = _formula(spec, violation.formulas[0])
    assert not evaluate(broken.formula, bad, None, enums)
    # (2) no initial state for admissible initial inputs (slugs semantics)
    x0 = {n: first[n] for n in inputs}
    result = verify_symbolic(replace(c, initial=c.initial & ~_cube(c, x0, inputs, nxt=False)))
    violation = _only(result, "initial")
    assert violation.witness is not None and violation.witness.values() == x0
    assert all(evaluate(f.formula, first, None, enums) for f in spec.env_init)
    # (3) robotics semantics: every state of both initial conditions is initial
    r = _isr("robotics")
    assert verify_symbolic(r).ok
    result = verify_symbolic(replace(r, initial=r.initial & ~_cube(r, first, names, nxt=False)))
    violation = _only(result, "initial")
    assert violation.witness is not None and violation.witness.values() == first
    # (4) an initial state outside the domain of its goal's moves
    goal = c.advance(_cube(c, first, names, nxt=False), 0)
    here = _cube(c, first, names, nxt=False)
    result = verify_symbolic(_with_moves(c, goal, c.moves[goal] & ~here))
    assert "initial" in _kinds(result)


def test_goal_mismatch() -> None:
    c = _isr()
    spec = c.spec
    goals = list(c.goals)
    goals[1] = c.context.true
    result = verify_symbolic(replace(c, goals=tuple(goals)))
    violation = _only(result, "goal-mismatch")
    assert violation.goal == 1 and violation.witness is not None
    state = violation.witness.values()
    assert not evaluate(spec.sys_liveness[1].formula, state, None, EnumTable(spec))
    kinds = list(c.goal_has_next)
    kinds[0] = True
    result = verify_symbolic(replace(c, goal_has_next=tuple(kinds)))
    assert _only(result, "goal-mismatch").goal == 0
    fewer = replace(c, goals=c.goals[:-1], moves=c.moves[:-1], goal_has_next=c.goal_has_next[:-1])
    assert _kinds(verify_symbolic(fewer)) == {"goal-mismatch"}


def test_a_move_into_a_state_without_moves_is_a_closure_violation() -> None:
    """Drop goal 0's moves in one state: the moves that reach it with the counter at 0
    (pursuing "visit A", or passing "visit C" there) leave the controller's domain."""
    spec = _patrol()
    c = _controller(spec)
    names = _names(spec)
    dead = {"alarm": 1, "region": 2, "siren": 1}
    corrupted = _with_moves(c, 0, c.moves[0] & ~_cube(c, dead, names, nxt=False))
    result = verify_symbolic(corrupted)
    assert _kinds(result) == {"closure"}, [v.message for v in result.violations]
    for violation in result.violations:
        witness = violation.witness
        assert witness is not None and violation.goal is not None
        assert witness.next_values() == dead
        assert _is_move(corrupted, violation.goal, witness.values(), dead)
        assert c.advance(_cube(c, dead, names, nxt=False), violation.goal) == 0


def test_misuse_raises() -> None:
    c = _isr()
    with pytest.raises(SymbolicVerificationError):
        verify_symbolic("not a controller")  # type: ignore[arg-type]
    with pytest.raises(SymbolicVerificationError):
        verify_symbolic(replace(c, semantics="paper"))
    with pytest.raises(SymbolicVerificationError):
        verify_symbolic(replace(c, moves=c.moves[:-1]))
    with pytest.raises(SymbolicVerificationError):
        verify_symbolic(replace(c, initial=c.context.prime(c.initial)))


# --- cross-check with the explicit checker -----------------------------------------------


def _patrol() -> GR1Spec:
    """A tiny patrol: regions A - B - C in a line, an alarm the siren must follow, the
    alarm clears infinitely often, and the vehicle visits A and C infinitely often."""
    region = Variable("region", "sys", "enum", 0, 2, ("A", "B", "C"), role="region")
    variables = (Variable("alarm", "env"), region, Variable("siren", "sys"))

    def f(formula: object, label: str) -> SpecFormula:
        return SpecFormula(formula, (), label)  # type: ignore[arg-type]

    def moves(src: str, *dst: str) -> SpecFormula:
        target = Or(tuple(Var(d) for d in dst)) if len(dst) > 1 else Var(dst[0])
        return f(Or((Not(Var(src)), Next(target))), f"map:{src}")

    return GR1Spec(
        "patrol",
        variables,
        env_init=(f(Not(Var("alarm")), "env:init"),),
        env_liveness=(f(Not(Var("alarm")), "alarm clears"),),
        sys_init=(f(conj([Var("A"), Not(Var("siren"))]), "sys:init"),),
        sys_safety=(
            moves("A", "A", "B"),
            moves("B", "A", "B", "C"),
            moves("C", "B", "C"),
            f(Or((Not(Next(Var("alarm"))), Next(Var("siren")))), "siren on"),
            f(Or((Next(Var("alarm")), Not(Next(Var("siren"))))), "siren off"),
        ),
        sys_liveness=(f(Var("A"), "visit A"), f(Var("C"), "visit C")),
    )


def _explicit(spec: GR1Spec) -> Controller:
    return controller_from_machine(spec, explicit_machine(solve(spec)))


def _executor_machine(c: SymbolicController) -> Controller:
    """The machine the executor runs from a symbolic controller: every state it reaches
    with its deterministic choice, for every input valuation."""
    spec = c.spec
    names = _names(spec)
    ids: dict[tuple[tuple[int, ...], int], int] = {}
    states: list[ControllerState] = []
    pending: list[tuple[Values, int]] = []

    def intern(values: Values, goal: int) -> int:
        key = (tuple(values[n] for n in names), goal)
        if key not in ids:
            ids[key] = len(states)
            states.append(ControllerState(len(states), key[0], goal))
            pending.append((values, goal))
        return ids[key]

    initial = []
    for inputs in _valuations(spec.inputs):
        first = c.initial_state(inputs)
        if first is not None:
            initial.append(intern(*first))
    successors: list[tuple[int, ...]] = []
    while pending:
        values, goal = pending.pop(0)
        row = []
        for inputs in _valuations(spec.inputs):
            step = c.successor(values, goal, inputs)
            if step is not None:
                row.append(intern(*step))
        successors.append(tuple(row))
    return Controller(spec.name, spec, tuple(states), tuple(initial), tuple(successors))


def test_explicit_checker_agrees_on_small_controllers() -> None:
    specs = [_patrol(), _spec(ROOT / "tests" / "playbooks" / "geometry.yaml")]
    seed = 0
    while len(specs) < 12:
        spec = random_spec(9000 + seed, liveness_next=seed % 2 == 1)
        seed += 1
        if solve(spec).realizable:
            specs.append(spec)
    for spec in specs:
        explicit = verify_controller(_explicit(spec))
        assert explicit.ok, (spec.name, [v.message for v in explicit.violations])
        c = _controller(spec)
        assert verify_symbolic(c).ok, spec.name
        executed = verify_controller(_executor_machine(c))
        assert executed.ok, (spec.name, [v.message for v in executed.violations])


def test_both_checkers_catch_the_same_corruptions() -> None:
    spec = _patrol()
    c = _controller(spec)
    machine = _explicit(spec)
    names, inputs = _names(spec), _inputs(spec)
    enums = EnumTable(spec)

    # safety: a reachable state with the alarm coming on answers without the siren
    sid, succ = next(
        (s.id, t)
        for s in machine.states
        for t in machine.successors[s.id]
        if machine.valuation(t)["alarm"] == 1
    )
    cur, nxt = machine.valuation(sid), machine.valuation(succ)
    bad = {**nxt, "siren": 0}
    state = machine.states[sid]
    new = ControllerState(
        len(machine.states), tuple(bad[n] for n in names), machine.states[succ].goal
    )
    rows = list(machine.successors)
    rows[sid] = tuple(len(machine.states) if t == succ else t for t in rows[sid])
    rows.append(machine.successors[succ])
    explicit = verify_controller(
        replace(machine, states=(*machine.states, new), successors=tuple(rows))
    )
    assert "safety" in {v.kind for v in explicit.violations}
    where = _cube(c, cur, names, nxt=False) & _cube(c, nxt, inputs, nxt=True)
    moves = (c.moves[state.goal] & ~where) | (where & _cube(c, bad, names, nxt=True))
    symbolic = verify_symbolic(_with_moves(c, state.goal, moves))
    violation = _only(symbolic, "safety")
    broken = _formula(spec, violation.formulas[0])
    assert broken.label == "siren on"
    assert not holds_safety(broken.formula, cur, bad, enums)

    # liveness: a reachable state pursuing "visit C" in B with the alarm off stays put
    loop_state = next(
        s
        for s in machine.states
        if s.goal == 1 and machine.valuation(s.id) == {"alarm": 0, "region": 1, "siren": 0}
    )
    sid = loop_state.id
    values = machine.valuation(sid)
    rows = list(machine.successors)
    rows[sid] = tuple(
        sid if machine.valuation(t)["alarm"] == values["alarm"] else t for t in rows[sid]
    )
    explicit = verify_controller(replace(machine, successors=tuple(rows)))
    assert {v.kind for v in explicit.violations} == {"liveness"}
    symbolic = verify_symbolic(_with_self_loop(c, values, 1))
    assert _kinds(symbolic) == {"liveness"}
    assert symbolic.violations[0].goal == 1


def test_executor_runs_of_corrupted_controllers_are_caught() -> None:
    """Random corruptions of random controllers: whenever the explicit checker finds a
    violation in the machine the executor runs, the symbolic verifier finds one too (it
    checks every move, reachable or not)."""
    rng = random.Random(11)
    caught = 0
    seed = 0
    tried = 0
    while tried < 30:
        spec = random_spec(9500 + seed, liveness_next=seed % 3 == 0)
        seed += 1
        solution = solve(spec)
        if not solution.realizable:
            continue
        c = symbolic_controller(solution)
        names, outputs = _names(spec), _outputs(spec)
        walk = _walk(c, seed, 6)
        if not walk:
            continue
        for _ in range(2):
            tried += 1
            values, goal = rng.choice(walk)
            admissible = _admissible(spec, values)
            if not admissible:
                continue
            chosen = rng.choice(admissible)
            here = _cube(c, values, names, nxt=False)
            where = here & _cube(c, chosen, _inputs(spec), nxt=True)
            roll = rng.random()
            if roll < 0.2:
                moves = c.moves[goal] & ~where
            elif roll < 0.4:  # the state leaves the domain of the goal's moves
                moves = c.moves[goal] & ~here
            else:
                target = {**values, **chosen, **rng.choice(list(_valuations(spec.outputs)))}
                moves = (c.moves[goal] & ~where) | (where & _cube(c, target, outputs, nxt=True))
            corrupted = _with_moves(c, goal, moves)
            symbolic = verify_symbolic(corrupted)
            explicit = verify_controller(_executor_machine(corrupted))
            if not explicit.ok:
                assert not symbolic.ok, (spec.name, [v.message for v in explicit.violations])
                caught += 1
            if symbolic.ok:
                assert explicit.ok
    assert caught >= 4


def test_a_controller_read_from_its_file_verifies() -> None:
    import json

    from playcall.controller.jsonio import controller_from_json, dumps

    c = _controller(_spec(HARBOR))
    loaded = controller_from_json(json.loads(dumps(c)))
    assert isinstance(loaded, SymbolicController) and loaded.context is not c.context
    result = verify_symbolic(loaded)
    assert result.ok and result.move_nodes == verify_symbolic(c).move_nodes
