"""Known-answer tests: hand-written specs with known verdicts, strategies and losing runs,
and the shortest-path behaviour of the strategy on region maps."""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Mapping

import pytest

from playcall.errors import UnrealizableError
from playcall.ltl.ast import (
    TRUE,
    Compare,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Var,
    conj,
    disj,
    neg,
)
from playcall.spec.model import GR1Spec, SpecFormula, Variable
from playcall.synthesis import counterstrategy as counter
from playcall.synthesis import explicit_machine, play_counterstrategy, solve

from .support.checks import check_losing_run, check_machine


def sf(formula: Formula, label: str = "") -> SpecFormula:
    return SpecFormula(formula, (), label)


def spec(name: str, variables: tuple[Variable, ...], **parts: tuple[Formula, ...]) -> GR1Spec:
    return GR1Spec(
        name,
        variables,
        **{k: tuple(sf(f, f"{k}{i}") for i, f in enumerate(v)) for k, v in parts.items()},  # type: ignore[arg-type]
    )


A, Y, BLOCK, GO = Var("a"), Var("y"), Var("block"), Var("go")


def arbiter() -> GR1Spec:
    vs = (Variable("r1", "env"), Variable("r2", "env"), Variable("g1", "sys"),
          Variable("g2", "sys"))
    return spec(
        "arbiter", vs,
        sys_init=(Not(Var("g1")), Not(Var("g2"))),
        sys_safety=(Next(Not(conj([Var("g1"), Var("g2")]))),),
        sys_liveness=(Implies(Var("r1"), Var("g1")), Implies(Var("r2"), Var("g2"))),
    )


def blocked(with_assumption: bool) -> GR1Spec:
    """The system must go infinitely often, the environment may block it."""
    vs = (Variable("block", "env"), Variable("go", "sys"))
    return spec(
        "blocked", vs,
        sys_safety=(Implies(Next(BLOCK), Next(Not(GO))),),
        sys_liveness=(GO,),
        env_liveness=(Not(BLOCK),) if with_assumption else (),
    )


def bad_start(with_init: bool = True) -> GR1Spec:
    """Initial condition y contradicts the invariant a → ¬y when the env starts with a."""
    vs = (Variable("a", "env"), Variable("y", "sys"))
    return spec(
        "bad-start", vs,
        sys_init=(Y,) if with_init else (),
        sys_safety=(Implies(A, Not(Y)),),
        sys_liveness=(TRUE,),
    )


def sticky() -> GR1Spec:
    """Once y holds it holds forever, yet ¬y must recur: only y = 0 initially wins."""
    vs = (Variable("y", "sys"),)
    return spec("sticky", vs, sys_safety=(Implies(Y, Next(Y)),), sys_liveness=(Not(Y),))


def deadlock() -> GR1Spec:
    vs = (Variable("a", "env"), Variable("y", "sys"))
    return spec(
        "deadlock", vs,
        sys_safety=(Next(Iff(Y, A)), Next(Implies(A, Not(Y)))),
    )


def patrol(with_assumption: bool) -> GR1Spec:
    """A vehicle patrols R_A and R_C on a line R_A - R_B - R_C; a threat closes R_B."""
    regions = ("R_A", "R_B", "R_C")
    vs = (Variable("threat", "env"), Variable("loc", "sys", "enum", 0, 2, regions))
    move = (
        Implies(Var("R_A"), Next(disj([Var("R_A"), Var("R_B")]))),
        Implies(Var("R_B"), Next(disj([Var("R_A"), Var("R_B"), Var("R_C")]))),
        Implies(Var("R_C"), Next(disj([Var("R_B"), Var("R_C")]))),
        Implies(Next(Var("threat")), Next(Not(Var("R_B")))),
    )
    return spec(
        "patrol", vs,
        sys_init=(Var("R_A"),),
        sys_safety=move,
        sys_liveness=(Var("R_A"), Var("R_C")),
        env_liveness=(Not(Var("threat")),) if with_assumption else (),
    )


def test_realizable_arbiter() -> None:
    sol = solve(arbiter())
    assert sol.realizable and sol.stats.form == "separate"
    assert sol.stats.y_iterations and sol.stats.cpre_calls > 0
    assert {name for name, _ in sol.stats.seconds} >= {"encode", "fixpoint", "initial"}
    machine = explicit_machine(sol)
    check_machine(arbiter(), machine)
    assert len(machine.initial) == 4  # one per initial input valuation


def test_unrealizable_only_because_of_liveness() -> None:
    sol = solve(blocked(with_assumption=False))
    assert not sol.realizable
    assert solve(blocked(with_assumption=True)).realizable
    no_liveness = GR1Spec("safe", blocked(False).variables,
                          sys_safety=blocked(False).sys_safety)
    assert solve(no_liveness).realizable
    run = play_counterstrategy(counter(sol))
    assert run.reason == "liveness"
    check_losing_run(sol.spec, run)
    assert all(dict(s)["block"] == 1 and dict(s)["go"] == 0 for s in run.states[1:])


def test_unrealizable_only_because_of_initial_conditions() -> None:
    sol = solve(bad_start())
    assert not sol.realizable
    ctx = sol.context
    assert ctx.count(sol.winning, ["a", "y"]) == 4  # every state is winning
    assert solve(bad_start(with_init=False)).realizable
    run = play_counterstrategy(counter(sol))
    assert run.reason == "initial" and run.initial_inputs == (("a", 1),)
    check_losing_run(sol.spec, run)


def test_semantics_distinction_both_ways() -> None:
    # realizable under robotics only: the one initial state (a=0, y=1) is winning,
    # but for the initial input a=1 no initial output exists
    assert not solve(bad_start(), semantics="slugs").realizable
    assert solve(bad_start(), semantics="robotics").realizable
    # realizable under slugs only: the system may start with y=0, but the initial state
    # y=1 (admissible under θs = true) is losing
    assert solve(sticky(), semantics="slugs").realizable
    robotics = solve(sticky(), semantics="robotics")
    assert not robotics.realizable
    run = play_counterstrategy(counter(robotics))
    assert run.reason == "liveness" and run.states[0] == (("y", 1),)
    check_losing_run(sticky(), run, "robotics")
    machine = explicit_machine(solve(sticky()))
    assert [s.valuation for s in machine.states] == [(("y", 0),)]


def test_deadlock_counterstrategy() -> None:
    sol = solve(deadlock())
    assert not sol.realizable
    run = play_counterstrategy(counter(sol))
    assert run.reason == "deadlock"
    assert run.final_inputs == (("a", 1),)
    check_losing_run(deadlock(), run)


def test_patrol_needs_the_threat_to_clear() -> None:
    assert not solve(patrol(with_assumption=False)).realizable
    sol = solve(patrol(with_assumption=True))
    assert sol.realizable
    machine = explicit_machine(sol)
    check_machine(sol.spec, machine)
    run = play_counterstrategy(counter(solve(patrol(with_assumption=False))))
    assert run.reason == "liveness"
    check_losing_run(patrol(False), run)


def test_sys_choice_in_counterstrategy_play() -> None:
    sol = solve(blocked(with_assumption=False))

    def stubborn(
        current: Mapping[str, int] | None, inputs: Mapping[str, int]
    ) -> Mapping[str, int] | None:
        return {"go": 1}

    run = play_counterstrategy(counter(sol), stubborn)
    assert run.reason == "safety"  # go while blocked violates the system's safety


def test_vacuous_specs() -> None:
    vs = (Variable("a", "env"), Variable("y", "sys"))
    assert solve(spec("no-start", vs, env_init=(conj([A, Not(A)]),),
                      sys_liveness=(Y,), sys_safety=(Next(Not(Y)),))).realizable
    # the environment cannot move at all: the system wins by the assumption's violation
    stuck = spec("env-stuck", vs, env_safety=(Next(conj([A, Not(A)])),), sys_liveness=(Y,),
                 sys_safety=(Next(Not(Y)),))
    sol = solve(stuck)
    assert sol.realizable
    machine = explicit_machine(sol)
    assert all(succ == () for succ in machine.successors)


def test_strategy_requires_realizable_solution() -> None:
    with pytest.raises(UnrealizableError):
        explicit_machine(solve(deadlock()))
    with pytest.raises(ValueError, match="realizable"):
        play_counterstrategy(counter(solve(arbiter())))


# --- shortest paths ------------------------------------------------------------------


def region_spec(names: tuple[str, ...], edges: set[frozenset[str]], start: str,
                goals: tuple[str, ...]) -> GR1Spec:
    vs = (Variable("noise", "env"), Variable("loc", "sys", "enum", 0, len(names) - 1, names))
    moves: list[Formula] = []
    for r in names:
        nbrs = [r, *sorted(x for x in names if frozenset((r, x)) in edges)]
        moves.append(Implies(Var(r), Next(disj(Var(n) for n in nbrs))))
    return spec(
        "map", vs,
        sys_init=(Var(start),),
        sys_safety=tuple(moves),
        sys_liveness=tuple(Var(g) for g in goals),
    )


def distances(names: tuple[str, ...], edges: set[frozenset[str]], source: str) -> dict[str, int]:
    dist = {source: 0}
    queue = deque([source])
    while queue:
        r = queue.popleft()
        for x in names:
            if frozenset((r, x)) in edges and x not in dist:
                dist[x] = dist[r] + 1
                queue.append(x)
    return dist


def first_arrivals(machine_spec: GR1Spec, targets: tuple[str, ...], steps: int) -> list[
    list[int]
]:
    """For every path of the explicit machine (all env choices), the steps at which the
    vehicle first arrives at each target in turn."""
    sol = solve(machine_spec)
    assert sol.realizable
    machine = explicit_machine(sol)
    names = dict(enumerate(machine.variables[1].values))
    out: list[list[int]] = []
    # state, time, next target, hits
    frontier: list[tuple[int, int, int, list[int]]] = [(k, 0, 0, []) for k in machine.initial]
    while frontier:
        state, time, want, hits = frontier.pop()
        loc = names[machine.states[state].values()["loc"]]
        if want < len(targets) and loc == targets[want]:
            hits = [*hits, time]
            want += 1
        if want == len(targets) or time == steps:
            out.append(hits)
            continue
        for nxt in machine.successors[state]:
            frontier.append((nxt, time + 1, want, hits))
    return out


def test_line_map_reaches_the_far_end_in_graph_distance_and_stays() -> None:
    names = tuple(f"R{k}" for k in range(6))
    edges = {frozenset((names[k], names[k + 1])) for k in range(5)}
    arrivals = first_arrivals(region_spec(names, edges, "R0", ("R5",)), ("R5",), 12)
    assert arrivals and all(hits == [5] for hits in arrivals)
    machine = explicit_machine(solve(region_spec(names, edges, "R0", ("R5",))))
    at_goal = [s for s in machine.states if s.values()["loc"] == 5]
    for s in at_goal:  # no wandering: once there, the vehicle stays
        assert all(machine.states[t].values()["loc"] == 5 for t in machine.successors[s.id])


def test_star_map_patrol_takes_shortest_paths_between_goals() -> None:
    names = ("C", "A1", "A2", "A3", "B1", "B2", "D1")
    edges = {frozenset(e) for e in [("C", "A1"), ("A1", "A2"), ("A2", "A3"), ("C", "B1"),
                                    ("B1", "B2"), ("C", "D1")]}
    arrivals = first_arrivals(region_spec(names, edges, "B2", ("A3", "B2")), ("A3", "B2"), 20)
    assert arrivals and all(hits == [5, 10] for hits in arrivals)


def test_random_maps_take_graph_distances() -> None:
    rng = random.Random(5)
    for trial in range(12):
        k = rng.randint(4, 9)
        names = tuple(f"P{i}" for i in range(k))
        edges = {frozenset((names[i], names[rng.randrange(i)])) for i in range(1, k)}
        for _ in range(rng.randint(0, k)):
            a, b = rng.sample(names, 2)
            edges.add(frozenset((a, b)))
        start, g1, g2 = rng.sample(names, 3)
        d1 = distances(names, edges, start)[g1]
        d2 = distances(names, edges, g1)[g2]
        arrivals = first_arrivals(region_spec(names, edges, start, (g1, g2)), (g1, g2), 30)
        assert all(hits == [d1, d1 + d2] for hits in arrivals), (trial, names, edges)


def test_integer_counter_jumps_to_the_lowest_ring() -> None:
    vs = (Variable("push", "env"), Variable("n", "sys", "int", -3, 4))
    moves = Compare("<=", IntVar("n", True), IntVar("n"))
    step = Implies(Next(Var("push")), Compare("=", IntVar("n", True), IntVar("n")))
    s = spec("count", vs, sys_init=(Compare("=", IntVar("n"), IntConst(4)),),
             sys_safety=(moves, step),
             sys_liveness=(Compare("=", IntVar("n"), IntConst(-3)),),
             env_liveness=(neg(Var("push")),))
    sol = solve(s)
    assert sol.realizable
    machine = explicit_machine(sol)
    check_machine(s, machine)
    # with push = 0 the counter drops straight to -3 (lowest ring first)
    state = machine.initial[0]
    seen = [machine.states[state].values()["n"]]
    for _ in range(3):
        state = machine.successors[state][0]  # inputs in order: push = 0 first
        seen.append(machine.states[state].values()["n"])
    assert seen == [4, -3, -3, -3]


def test_specs_without_inputs_or_outputs_and_single_value_domains() -> None:
    only_sys = spec("only-sys", (Variable("y", "sys"), Variable("k", "sys", "int", 3, 3)),
                    sys_liveness=(Y, Not(Y)))
    machine = explicit_machine(solve(only_sys))
    assert [s.valuation for s in machine.states] == [(("y", 0), ("k", 3)), (("y", 1), ("k", 3))]
    assert machine.initial == (0,) and machine.successors == ((1,), (0,))
    assert [s.goal for s in machine.states] == [0, 1]
    only_env = spec("only-env", (Variable("a", "env"),), sys_liveness=(A,))
    sol = solve(only_env)
    assert not sol.realizable
    run = play_counterstrategy(counter(sol))
    assert run.reason == "liveness" and run.states == ((("a", 0),),)
    fair = spec("fair", (Variable("a", "env"),), sys_liveness=(A,), env_liveness=(A,))
    assert explicit_machine(solve(fair)).successors == ((0, 1), (0, 1))
    single = spec("single", (Variable("k", "env", "int", 3, 3),
                             Variable("j", "sys", "enum", 0, 0, ("ONLY",))),
                  sys_liveness=(Var("ONLY"),))
    machine = explicit_machine(solve(single))
    assert machine.states[0].valuation == (("k", 3), ("j", 0))
    assert machine.successors == ((0,),)
