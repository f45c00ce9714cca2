"""Independent checks of controllers and losing runs against a spec (explicit evaluation
with :class:`tests.support.brute.Evaluator`, no BDDs)."""

from __future__ import annotations

import itertools
import random
from collections.abc import Mapping, Sequence

from playcall.ltl.ast import has_next
from playcall.spec.model import GR1Spec
from playcall.synthesis import ExplicitMachine, LosingRun, SymbolicStrategy

from .brute import Eval, Evaluator, Valuation, _on_next


class SpecChecker:
    """Evaluates the parts of a spec on explicit valuations (tuples in spec order)."""

    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        ev = Evaluator(spec.variables)
        self.names = tuple(v.name for v in spec.variables)
        self.domains = [range(v.low, v.high + 1) for v in spec.variables]
        self.env_pos = [k for k, v in enumerate(spec.variables) if v.owner == "env"]
        self.sys_pos = [k for k, v in enumerate(spec.variables) if v.owner == "sys"]

        def split(part: str) -> tuple[list[Eval], list[Eval]]:
            step: list[Eval] = []
            inv: list[Eval] = []
            for sf in spec.part(part):  # type: ignore[arg-type]
                f = ev.formula(sf.formula)
                if has_next(sf.formula):
                    step.append(f)
                else:
                    inv.append(f)
                    step.append(_on_next(f))
            return step, inv

        self.env_step, env_inv = split("env_safety")
        self.sys_step, sys_inv = split("sys_safety")
        self.env_init = [ev.formula(sf.formula) for sf in spec.env_init] + env_inv
        self.sys_init = [ev.formula(sf.formula) for sf in spec.sys_init] + sys_inv
        self.sys_goals = [(ev.formula(sf.formula), has_next(sf.formula)) for sf in
                          spec.sys_liveness]
        self.env_goals = [(ev.formula(sf.formula), has_next(sf.formula)) for sf in
                          spec.env_liveness]

    def tup(self, values: Mapping[str, int] | Sequence[tuple[str, int]]) -> Valuation:
        d = dict(values)
        return tuple(int(d[n]) for n in self.names)

    def theta_e(self, s: Valuation) -> bool:
        return all(f(s, s) for f in self.env_init)

    def theta_s(self, s: Valuation) -> bool:
        return all(f(s, s) for f in self.sys_init)

    def rho_e(self, s: Valuation, t: Valuation) -> bool:
        return all(f(s, t) for f in self.env_step)

    def rho_s(self, s: Valuation, t: Valuation) -> bool:
        return all(f(s, t) for f in self.sys_step)

    def sys_goal(self, j: int, s: Valuation) -> bool:
        f, nxt = self.sys_goals[j]
        assert not nxt
        return f(s, s)

    def env_goal(self, i: int, s: Valuation) -> bool:
        f, nxt = self.env_goals[i]
        assert not nxt
        return f(s, s)

    def all_states(self) -> list[Valuation]:
        return list(itertools.product(*self.domains))

    def env_inputs(self) -> list[Valuation]:
        return list(itertools.product(*(self.domains[k] for k in self.env_pos)))

    def sys_outputs(self) -> list[Valuation]:
        return list(itertools.product(*(self.domains[k] for k in self.sys_pos)))

    def compose(self, x: Valuation, y: Valuation) -> Valuation:
        out = [0] * len(self.names)
        for k, v in zip(self.env_pos, x, strict=True):
            out[k] = v
        for k, v in zip(self.sys_pos, y, strict=True):
            out[k] = v
        return tuple(out)

    def admissible(self, s: Valuation) -> list[Valuation]:
        """Next inputs x' with ∃y'. ρe(s, x'y'), in lexicographic order."""
        ys = self.sys_outputs()
        return [x for x in self.env_inputs() if any(self.rho_e(s, self.compose(x, y))
                                                    for y in ys)]


def check_machine(spec: GR1Spec, machine: ExplicitMachine, semantics: str = "slugs") -> None:
    """Assert that ``machine`` implements ``spec``: initial states, one successor per
    admissible input in order, safety on every transition, goal-counter bookkeeping, and
    (state liveness) no reachable cycle that satisfies every environment goal but avoids a
    system goal."""
    chk = SpecChecker(spec)
    states = [chk.tup(s.valuation) for s in machine.states]
    assert [s.id for s in machine.states] == list(range(len(states)))
    assert len(set(zip(states, (s.goal for s in machine.states), strict=True))) == len(states)
    n_goals = max(1, len(spec.sys_liveness))
    # initial states
    for k in machine.initial:
        s = states[k]
        assert chk.theta_e(s) and chk.theta_s(s), s
    if semantics == "slugs":
        expected = [x for x in chk.env_inputs()
                    if any(chk.theta_e(chk.compose(x, y)) for y in chk.sys_outputs())]
        got = [tuple(states[k][p] for p in chk.env_pos) for k in machine.initial]
        assert got == expected
    else:
        expected_states = sorted(s for s in chk.all_states() if chk.theta_e(s) and chk.theta_s(s))
        assert [states[k] for k in machine.initial] == expected_states
    # transitions
    for k, succ in enumerate(machine.successors):
        s = states[k]
        inputs = chk.admissible(s)
        assert [tuple(states[t][p] for p in chk.env_pos) for t in succ] == inputs
        for t_id in succ:
            t = states[t_id]
            assert chk.rho_s(s, t), (s, t)
            if spec.sys_liveness and not any(nxt for _, nxt in chk.sys_goals):
                a, b = machine.states[k].goal, machine.states[t_id].goal
                g = a
                while g != b:  # every goal the counter skipped holds in t
                    assert chk.sys_goal(g, t), (s, t, a, b)
                    g = (g + 1) % n_goals
    if not spec.sys_liveness or any(nxt for _, nxt in (*chk.sys_goals, *chk.env_goals)):
        return
    # liveness: per goal j, every nontrivial SCC of the goal-j subgraph contains a J_j
    # state or misses some environment goal entirely.
    for j in range(n_goals):
        nodes = [k for k, s in enumerate(machine.states) if s.goal == j]
        node_set = set(nodes)
        edges = {k: [t for t in machine.successors[k] if t in node_set] for k in nodes}
        for scc in _sccs(nodes, edges):
            if len(scc) == 1:
                (only,) = scc
                if only not in edges[only]:
                    continue
            if any(chk.sys_goal(j, states[k]) for k in scc):
                continue
            missing = [i for i in range(len(spec.env_liveness))
                       if not any(chk.env_goal(i, states[k]) for k in scc)]
            assert missing, f"cycle avoiding goal {j} while env goals hold: {sorted(scc)}"


def _sccs(nodes: list[int], edges: dict[int, list[int]]) -> list[set[int]]:
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    stack: list[int] = []
    on: set[int] = set()
    out: list[set[int]] = []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            v, pos = work.pop()
            if pos == 0:
                index[v] = low[v] = counter
                counter += 1
                stack.append(v)
                on.add(v)
            succ = edges[v]
            if pos < len(succ):
                work.append((v, pos + 1))
                w = succ[pos]
                if w not in index:
                    work.append((w, 0))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            if low[v] == index[v]:
                comp: set[int] = set()
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.add(w)
                    if w == v:
                        break
                out.append(comp)
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[v])
    return out


def random_runs(
    spec: GR1Spec, strategy: SymbolicStrategy, rng: random.Random, runs: int, steps: int
) -> int:
    """Play the symbolic strategy against random admissible inputs; assert init and
    safety at every step. Returns the number of steps taken."""
    chk = SpecChecker(spec)
    total = 0
    initial = list(strategy.initial_states())
    for _ in range(runs):
        if not initial:
            return total
        state = rng.choice(initial)
        s = chk.tup(state.valuation)
        assert chk.theta_e(s) and chk.theta_s(s)
        for _ in range(steps):
            inputs = chk.admissible(s)
            assert [tuple(d[n] for n in strategy.inputs)
                    for d in strategy.admissible_inputs(state)] == inputs
            if not inputs:
                break
            x = rng.choice(inputs)
            nxt = strategy.step(state, dict(zip(strategy.inputs, x, strict=True)))
            t = chk.tup(nxt.valuation)
            assert tuple(t[p] for p in chk.env_pos) == x
            assert chk.rho_s(s, t), (s, t)
            state, s = nxt, t
            total += 1
    return total


def check_losing_run(spec: GR1Spec, run: LosingRun, semantics: str = "slugs") -> None:
    """Assert that ``run`` is a valid win of the environment (for state liveness)."""
    chk = SpecChecker(spec)
    states = [chk.tup(s) for s in run.states]
    x0 = tuple(v for _, v in run.initial_inputs)
    if run.reason == "initial":
        assert not states
        assert not any(chk.theta_e(chk.compose(x0, y)) and chk.theta_s(chk.compose(x0, y))
                       for y in chk.sys_outputs())
        return
    assert states
    assert chk.theta_e(states[0]) and chk.theta_s(states[0])
    assert tuple(states[0][p] for p in chk.env_pos) == x0
    for s, t in itertools.pairwise(states):
        assert chk.rho_e(s, t), (s, t)
        assert chk.rho_s(s, t), (s, t)
    if run.reason == "deadlock":
        assert run.final_inputs is not None
        x = tuple(v for _, v in run.final_inputs)
        last = states[-1]
        assert any(chk.rho_e(last, chk.compose(x, y)) for y in chk.sys_outputs())
        assert not any(chk.rho_s(last, chk.compose(x, y)) for y in chk.sys_outputs())
    elif run.reason == "liveness":
        assert run.loop_start is not None
        loop = states[run.loop_start:]
        back = states[run.loop_start]
        assert chk.rho_e(states[-1], back) and chk.rho_s(states[-1], back)
        goals = set(run.blocked_goal[run.loop_start:])
        assert len(goals) == 1
        (j,) = goals
        if spec.sys_liveness:
            assert not any(chk.sys_goal(j, s) for s in loop)
        for i in range(len(spec.env_liveness)):
            assert any(chk.env_goal(i, s) for s in loop)
    else:
        raise AssertionError(f"unexpected reason {run.reason}")
