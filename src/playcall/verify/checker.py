"""Independent verification of an explicit controller against its GR(1) specification.

An explicit-state model checker that shares no code with the symbolic game solver: it
evaluates the specification's formulas on concrete valuations
(:mod:`playcall.spec.evaluate`) and searches the controller's finite graph.

For a controller M and a specification (θe ∧ □ρe ∧ ⋀□◇Je) → (θs ∧ □ρs ∧ ⋀□◇Js) it checks

1. **Initial condition** (slugs semantics): for every input valuation i with θe(i) there
   is an initial state whose inputs are i, and every initial state satisfies θe → θs
   (including the invariants of system safety, see :mod:`playcall.spec.model`).
2. **Transitions**: from every state s, for every next input valuation i with ρe(s, i),
   there is exactly one successor with inputs i, it satisfies ρs(s, s'), and its values
   are in their domains; no successor has inputs that ρe forbids (they would be dead
   code, reported as a warning, not an error).
3. **Liveness** (the GR(1) implication on the finite graph): there is no reachable cycle
   along which every environment goal Je holds infinitely often while some system goal
   Js never holds. For each system goal j we remove the states (edges) where Js_j holds
   and look for a strongly connected component, with at least one edge, that contains for
   every environment goal an edge where it holds (Emerson–Lei). Goals are evaluated on
   edges (current state, next state) so that goals mentioning next values work too.

A failure comes with a counterexample: a run from an initial state in playbook terms
(and, for liveness, the cycle that repeats forever).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field

from playcall.controller.model import Controller, StateView, view_valuation
from playcall.errors import plural
from playcall.spec.evaluate import (
    Check,
    EnumTable,
    Valuation,
    compile_formula,
    compile_safety,
)
from playcall.spec.model import GR1Spec, SpecFormula, Variable

MAX_INPUT_VALUATIONS = 1 << 20


@dataclass(frozen=True, slots=True)
class Counterexample:
    """A run that shows a violation: ``prefix`` from an initial state, then ``cycle``
    repeated forever (empty for safety violations)."""

    prefix: tuple[int | None, ...]
    cycle: tuple[int, ...] = ()
    views: tuple[StateView, ...] = ()  # the states of prefix+cycle in playbook terms
    inputs: tuple[tuple[tuple[str, int], ...], ...] = ()  # for missing successors


@dataclass(frozen=True, slots=True)
class Violation:
    kind: (
        str  # "initial", "missing-successor", "duplicate-successor", "safety", "domain", "liveness"
    )
    message: str
    formulas: tuple[str, ...] = ()
    counterexample: Counterexample | None = None


@dataclass(frozen=True, slots=True)
class VerificationResult:
    ok: bool
    states: int
    transitions: int
    violations: tuple[Violation, ...] = ()
    warnings: tuple[str, ...] = field(default=())
    checked: tuple[str, ...] = ()  # which checks ran

    def summary(self) -> str:
        if self.ok:
            return (
                f"verified: {plural(self.states, 'state')}, "
                f"{plural(self.transitions, 'transition')}; " + ", ".join(self.checked)
            )
        return (
            f"NOT verified: {plural(len(self.violations), 'violation')}; first: "
            + self.violations[0].message
        )


def _describe(item: SpecFormula) -> str:
    prov = "; ".join(p.describe() for p in item.provenance)
    return f"{item.label} ({prov})" if prov else item.label


def _domain(var: Variable) -> range:
    return range(var.low, var.high + 1)


def _valuations(variables: list[Variable]) -> Iterator[dict[str, int]]:
    names = [v.name for v in variables]
    for combo in itertools.product(*(_domain(v) for v in variables)):
        yield dict(zip(names, combo, strict=True))


class _Model:
    def __init__(self, controller: Controller) -> None:
        self.controller = controller
        self.spec: GR1Spec = controller.spec
        self.enums = EnumTable(self.spec)
        self.inputs = [v for v in self.spec.variables if v.owner == "env"]
        self.valuations = [controller.valuation(s.id) for s in controller.states]

    def path_to(self, target: int) -> list[int]:
        """A shortest path from an initial state to ``target`` (BFS over the graph)."""
        parent: dict[int, int | None] = {s: None for s in self.controller.initial}
        queue = list(self.controller.initial)
        head = 0
        while head < len(queue):
            node = queue[head]
            head += 1
            if node == target:
                break
            for succ in self.controller.successors[node]:
                if succ not in parent:
                    parent[succ] = node
                    queue.append(succ)
        if target not in parent:
            return [target]
        path = [target]
        while (prev := parent[path[-1]]) is not None:
            path.append(prev)
        return path[::-1]

    def views(self, states: list[int]) -> tuple[StateView, ...]:
        return tuple(view_valuation(self.spec, self.valuations[s]) for s in states)


def verify_controller(controller: Controller, *, max_violations: int = 20) -> VerificationResult:
    """Check ``controller`` against its embedded specification."""
    model = _Model(controller)
    spec = model.spec
    enums = model.enums
    violations: list[Violation] = []
    warnings: list[str] = []
    count = 1
    for var in model.inputs:
        count *= var.domain_size
    if count > MAX_INPUT_VALUATIONS:
        warnings.append(
            f"{count} input valuations per state: too many to enumerate; "
            "checked transitions against safety only"
        )

    def add(v: Violation) -> bool:
        violations.append(v)
        return len(violations) >= max_violations

    env_init = [(f, compile_formula(f.formula, enums)) for f in spec.env_init]
    sys_init = [(f, compile_formula(f.formula, enums)) for f in spec.sys_init]
    env_safety = [(f, compile_safety(f.formula, enums)) for f in spec.env_safety]
    env_inv_init = [
        (f, compile_formula(f.formula, enums)) for f in spec.env_safety if not _has_next(f)
    ]
    sys_inv_init = [
        (f, compile_formula(f.formula, enums)) for f in spec.sys_safety if not _has_next(f)
    ]

    def domain_ok(values: Valuation) -> bool:
        return all(v.low <= values[v.name] <= v.high for v in spec.variables)

    # 1. initial states
    enumerate_inputs = count <= MAX_INPUT_VALUATIONS
    if enumerate_inputs:
        for inputs in _valuations(model.inputs):
            if (
                all(check(inputs, {}) for _, check in env_init)
                and all(check(inputs, {}) for _, check in env_inv_init)
                and controller.initial_state(inputs) is None
                and add(
                    Violation(
                        "initial",
                        "no initial state for the admissible initial inputs "
                        + ", ".join(f"{k}={v}" for k, v in inputs.items()),
                        counterexample=Counterexample((), inputs=(tuple(inputs.items()),)),
                    )
                )
            ):
                break
    for first in controller.initial:
        values = model.valuations[first]
        broken = [_describe(f) for f, check in sys_init + sys_inv_init if not check(values, {})]
        if not domain_ok(values):
            broken.append("variable out of its domain")
        if broken and add(
            Violation(
                "initial",
                f"initial state {first} breaks the system initial condition",
                tuple(broken),
                Counterexample((first,), views=model.views([first])),
            )
        ):
            break

    # 2. transitions
    sys_safety = [(f, compile_safety(f.formula, enums)) for f in spec.sys_safety]
    input_names = [v.name for v in model.inputs]
    env_current = _current_names(spec.env_safety, enums)
    admissible_cache: dict[tuple[int, ...], list[tuple[int, ...]]] = {}
    all_inputs = list(_valuations(model.inputs)) if enumerate_inputs else []
    for state in controller.states:
        sid = state.id
        current = model.valuations[sid]
        successors = controller.successors[sid]
        seen: dict[tuple[int, ...], int] = {}
        for succ in successors:
            nxt = model.valuations[succ]
            key = tuple(nxt[n] for n in input_names)
            if key in seen:
                add(
                    Violation(
                        "duplicate-successor",
                        f"state {sid} has two successors ({seen[key]}, {succ}) for the same inputs",
                        counterexample=Counterexample(
                            (*tuple(model.path_to(sid)), succ),
                            views=model.views([*model.path_to(sid), succ]),
                        ),
                    )
                )
            seen[key] = succ
            if not domain_ok(nxt):
                add(Violation("domain", f"state {succ} has a value out of its domain"))
            if not all(check(current, nxt) for _, check in env_safety):
                warnings.append(f"state {sid} → {succ}: inputs the assumptions forbid (dead edge)")
                continue
            broken = [_describe(f) for f, check in sys_safety if not check(current, nxt)]
            if broken:
                path = [*model.path_to(sid), succ]
                if add(
                    Violation(
                        "safety",
                        f"the move from state {sid} to state {succ} breaks system safety",
                        tuple(broken),
                        Counterexample(tuple(path), views=model.views(path)),
                    )
                ):
                    break
        if len(violations) >= max_violations:
            break
        if not enumerate_inputs:
            continue
        ckey = tuple(current[n] for n in env_current)
        admissible = admissible_cache.get(ckey)
        if admissible is None:
            admissible = []
            for inputs in all_inputs:
                nxt = dict(current)
                nxt.update(inputs)
                if all(check(current, nxt) for _, check in env_safety):
                    admissible.append(tuple(inputs[n] for n in input_names))
            admissible_cache[ckey] = admissible
        for key in admissible:
            if key not in seen:
                path = model.path_to(sid)
                if add(
                    Violation(
                        "missing-successor",
                        f"state {sid} has no successor for admissible inputs "
                        + ", ".join(f"{n}={v}" for n, v in zip(input_names, key, strict=True)),
                        counterexample=Counterexample(
                            tuple(path),
                            views=model.views(path),
                            inputs=(tuple(zip(input_names, key, strict=True)),),
                        ),
                    )
                ):
                    break
        if len(violations) >= max_violations:
            break

    checked = ["initial condition", "safety of every transition"]
    if enumerate_inputs:
        checked.append("a successor for every admissible input")
    # 3. liveness (only meaningful on a graph whose transitions are complete)
    if not violations:
        liveness = _check_liveness(model, enums)
        violations.extend(liveness)
        checked.append("GR(1) liveness (no fair cycle misses a goal)")
    return VerificationResult(
        ok=not violations,
        states=len(controller.states),
        transitions=controller.transition_count,
        violations=tuple(violations),
        warnings=tuple(dict.fromkeys(warnings)),
        checked=tuple(checked),
    )


def _has_next(item: SpecFormula) -> bool:
    from playcall.ltl.ast import has_next

    return has_next(item.formula)


def _current_names(items: tuple[SpecFormula, ...], enums: EnumTable) -> list[str]:
    from playcall.ltl.ast import atoms

    names: set[str] = set()
    for item in items:
        if not _has_next(item):
            continue
        for name, primed in atoms(item.formula):
            if not primed:
                names.add(enums.values[name][0] if name in enums.values else name)
    return sorted(names)


def _edge_goals(goals: tuple[SpecFormula, ...], enums: EnumTable) -> list[Check]:
    return [compile_formula(goal.formula, enums) for goal in goals]


def _sccs(nodes: list[int], edges: dict[int, list[int]]) -> list[list[int]]:
    """Tarjan's algorithm, iterative."""
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    on_stack: set[int] = set()
    stack: list[int] = []
    result: list[list[int]] = []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            node, child = work.pop()
            if child == 0:
                index[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            targets = edges.get(node, [])
            if child < len(targets):
                work.append((node, child + 1))
                succ = targets[child]
                if succ not in index:
                    work.append((succ, 0))
                elif succ in on_stack:
                    low[node] = min(low[node], index[succ])
                continue
            if low[node] == index[node]:
                component = []
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    component.append(top)
                    if top == node:
                        break
                result.append(component)
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
    return result


def _check_liveness(model: _Model, enums: EnumTable) -> list[Violation]:
    controller = model.controller
    spec = model.spec
    vals = model.valuations
    env_goals = _edge_goals(spec.env_liveness, enums)
    sys_goals = _edge_goals(spec.sys_liveness, enums)
    env_safety = [compile_safety(f.formula, enums) for f in spec.env_safety]
    # reachable states
    reachable: set[int] = set(controller.initial)
    queue = list(controller.initial)
    while queue:
        node = queue.pop()
        for succ in controller.successors[node]:
            if succ not in reachable:
                reachable.add(succ)
                queue.append(succ)
    # edges the environment may take (its safety holds)
    edges: dict[int, list[int]] = {}
    for node in reachable:
        edges[node] = [
            succ
            for succ in controller.successors[node]
            if all(check(vals[node], vals[succ]) for check in env_safety)
        ]
    violations: list[Violation] = []
    nodes = sorted(reachable)
    for j, goal in enumerate(sys_goals):
        # keep only the edges on which the system goal j does not hold
        restricted = {
            node: [s for s in succs if not goal(vals[node], vals[s])]
            for node, succs in edges.items()
        }
        for component in _sccs(nodes, restricted):
            members = set(component)
            inner = [(u, v) for u in component for v in restricted[u] if v in members]
            if not inner:
                continue
            if all(any(g(vals[u], vals[v]) for u, v in inner) for g in env_goals):
                cycle = _fair_cycle(inner, env_goals, vals)
                prefix = model.path_to(cycle[0])
                violations.append(
                    Violation(
                        "liveness",
                        f"a run that satisfies every assumption never reaches goal "
                        f"{_describe(spec.sys_liveness[j])}",
                        (_describe(spec.sys_liveness[j]),),
                        Counterexample(tuple(prefix), tuple(cycle), model.views(prefix + cycle)),
                    )
                )
                break
    return violations


def _fair_cycle(
    inner: list[tuple[int, int]], env_goals: list[Check], vals: list[dict[str, int]]
) -> list[int]:
    """A cycle inside one SCC (given by its edges) through an edge of every env goal.

    Returns the states of the cycle, starting state first, without repeating it at the
    end."""
    adjacency: dict[int, list[int]] = {}
    for u, v in inner:
        adjacency.setdefault(u, []).append(v)
    required = [inner[0]]
    for goal in env_goals:
        required.append(next((u, v) for u, v in inner if goal(vals[u], vals[v])))

    def path(src: int, dst: int) -> list[int]:
        """States after ``src`` up to and including ``dst`` (empty if src == dst)."""
        if src == dst:
            return []
        parent: dict[int, int] = {}
        queue = [src]
        head = 0
        while head < len(queue):
            node = queue[head]
            head += 1
            for succ in adjacency.get(node, []):
                if succ not in parent and succ != src:
                    parent[succ] = node
                    queue.append(succ)
        assert dst in parent, "states of one SCC reach each other"
        out = [dst]
        while out[-1] in parent and parent[out[-1]] != src:
            out.append(parent[out[-1]])
        return out[::-1]

    start = required[0][0]
    cycle = [start]
    position = start
    for u, v in required:
        cycle.extend(path(position, u))
        cycle.append(v)
        position = v
    cycle.extend(path(position, start))
    return cycle[:-1]
