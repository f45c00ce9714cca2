"""Run a controller step by step with the Mealy semantics of its specification.

At each step the environment gives the next inputs (play calls, sensors); the executor
answers the next outputs (region, behaviors) by following the controller. Inputs that
the environment assumptions do not allow are detected and reported as typed events, and
the executor then applies its documented safe fallback instead of crashing:

Fallback (docs/runtime.md)
    1. Report :class:`AssumptionBroken` naming the assumptions the inputs broke (by
       label and provenance, e.g. "mutex TrackTargetBC (5)").
    2. Choose outputs that satisfy every system safety formula for these inputs, preferring
       to hold the current region and to turn behaviors off: candidates are tried in that
       order (current region first, then its neighbours; fewest behaviors first), up to a
       bound. If none satisfies the safety formulas (or the bound is reached) it holds the
       current region with every behavior off and reports :class:`UnsafeFallback`.
       Either way it reports :class:`Fallback` (an alert for the operator).
    3. While in fallback, at every step it tries to re-enter the controller at a state whose
       inputs equal the current inputs and that is a legal move from the current outputs
       (reported as :class:`Resynchronized`). Every state of the controller is winning,
       so the guarantees hold again from there on.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

from playcall.controller.model import Controller, StateView, view_valuation
from playcall.errors import PlaycallError
from playcall.spec.evaluate import EnumTable, evaluate, holds_safety
from playcall.spec.model import GR1Spec, SpecFormula

FALLBACK_CANDIDATES = 4096


# --- events -------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class RuntimeEvent:
    step: int

    @property
    def kind(self) -> str:
        return "event"

    def describe(self) -> str:
        return self.kind


@dataclass(frozen=True, slots=True)
class AssumptionBroken(RuntimeEvent):
    """The inputs broke environment assumptions (or the initial condition).

    ``formulas`` are the broken formulas of the specification (environment initial
    condition or safety), ``labels`` their labels and ``descriptions`` their provenance
    (e.g. ``mutex SearchForest (5) @ playbook.yaml:44:3``), in the spec's order; all three
    are empty when no single formula is to blame.
    """

    labels: tuple[str, ...] = ()
    descriptions: tuple[str, ...] = ()
    formulas: tuple[SpecFormula, ...] = ()

    @property
    def kind(self) -> str:
        return "assumption-violation"

    def describe(self) -> str:
        broken = "; ".join(self.descriptions) or "no admissible successor"
        return f"step {self.step}: inputs break the environment assumptions: {broken}"


@dataclass(frozen=True, slots=True)
class Fallback(RuntimeEvent):
    reason: str = ""

    @property
    def kind(self) -> str:
        return "fallback"

    def describe(self) -> str:
        return f"step {self.step}: safe fallback ({self.reason})"


@dataclass(frozen=True, slots=True)
class UnsafeFallback(RuntimeEvent):
    """No output satisfies the system safety formulas for these inputs."""

    @property
    def kind(self) -> str:
        return "unsafe-fallback"

    def describe(self) -> str:
        return (
            f"step {self.step}: no output satisfies the safety formulas for these inputs; "
            "holding the region with every behavior off"
        )


@dataclass(frozen=True, slots=True)
class Resynchronized(RuntimeEvent):
    state: int = 0

    @property
    def kind(self) -> str:
        return "resynchronized"

    def describe(self) -> str:
        return f"step {self.step}: back under the controller at state {self.state}"


@dataclass(frozen=True, slots=True)
class StepResult:
    step: int
    values: Mapping[str, int]
    state: int | None
    goal: int | None
    events: tuple[RuntimeEvent, ...] = field(default=())

    @property
    def outputs(self) -> dict[str, int]:
        return dict(self.values)

    @property
    def in_fallback(self) -> bool:
        return self.state is None


class ExecutorError(PlaycallError):
    """Misuse of the executor (unknown input name, step before reset)."""


def _describe(item: SpecFormula) -> str:
    if item.provenance:
        return "; ".join(p.describe() for p in item.provenance)
    return item.label or "assumption"


def violation(step: int, broken: list[SpecFormula]) -> AssumptionBroken:
    """The event naming the broken formulas ``broken``."""
    return AssumptionBroken(
        step, tuple(f.label for f in broken), tuple(_describe(f) for f in broken), tuple(broken)
    )


class Executor:
    """Steps an explicit :class:`~playcall.controller.model.Controller`."""

    def __init__(self, controller: Controller) -> None:
        self.controller = controller
        self.spec: GR1Spec = controller.spec
        self.enums = EnumTable(self.spec)
        self._inputs = [v for v in self.spec.variables if v.owner == "env"]
        self._outputs = [v for v in self.spec.variables if v.owner == "sys"]
        self._input_names = {v.name for v in self._inputs}
        self._state: int | None = None
        self._values: dict[str, int] | None = None
        self._step = -1
        self._by_input: dict[tuple[int, ...], list[int]] | None = None

    # --- public API ---------------------------------------------------------------

    @property
    def state(self) -> int | None:
        return self._state

    @property
    def values(self) -> dict[str, int]:
        if self._values is None:
            raise ExecutorError("call reset() before reading the executor's values")
        return dict(self._values)

    def view(self) -> StateView:
        return view_valuation(self.spec, self.values)

    def fork(self) -> Executor:
        """An independent copy at the current state (the controller and the spec are
        shared): stepping one never moves the other. ``playcall step`` looks one step
        ahead and undoes steps with it (:mod:`playcall.runtime.stepper`)."""
        clone = copy.copy(self)
        for name, value in vars(self).items():
            if isinstance(value, dict | list | set):
                setattr(clone, name, copy.copy(value))
        return clone

    def default_initial_inputs(self) -> dict[str, int]:
        """The inputs of the first initial state (for playbooks: no play, mission sensors
        false, health sensors true)."""
        first = self.controller.initial[0]
        full = self.controller.valuation(first)
        return {v.name: full[v.name] for v in self._inputs}

    def reset(self, inputs: Mapping[str, int | bool] | None = None) -> StepResult:
        given = self._normalise(inputs) if inputs is not None else self.default_initial_inputs()
        self._step = 0
        state = self.controller.initial_state(given)
        if state is not None:
            self._enter(state)
            return self._result(())
        events: list[RuntimeEvent] = [self._initial_violation(given)]
        values = dict(given)
        for var in self._outputs:
            values[var.name] = var.low
        self._state = None
        self._values = values
        events.append(Fallback(0, "initial inputs outside the initial condition"))
        return self._result(tuple(events))

    def step(self, inputs: Mapping[str, int | bool]) -> StepResult:
        if self._values is None:
            raise ExecutorError("call reset() before step()")
        given = self._normalise(inputs)
        self._step += 1
        if self._state is not None:
            nxt = self.controller.successor(self._state, given)
            if nxt is not None:
                self._enter(nxt)
                return self._result(())
            return self._fallback(given, entering=True)
        return self._fallback(given, entering=False)

    # --- internals ----------------------------------------------------------------

    def _normalise(self, inputs: Mapping[str, int | bool]) -> dict[str, int]:
        unknown = set(inputs) - self._input_names
        if unknown:
            raise ExecutorError(
                f"unknown input(s) {', '.join(sorted(unknown))}; inputs are "
                f"{', '.join(sorted(self._input_names))}"
            )
        missing = self._input_names - set(inputs)
        if missing:
            raise ExecutorError(f"missing input(s) {', '.join(sorted(missing))}")
        return {name: int(value) for name, value in inputs.items()}

    def _enter(self, state: int) -> None:
        self._state = state
        self._values = self.controller.valuation(state)

    def _result(self, events: tuple[RuntimeEvent, ...]) -> StepResult:
        assert self._values is not None
        goal = self.controller.states[self._state].goal if self._state is not None else None
        return StepResult(self._step, dict(self._values), self._state, goal, events)

    def _initial_violation(self, given: dict[str, int]) -> AssumptionBroken:
        """The event for initial inputs that the controller has no initial state for:
        names the formulas of θe the inputs break (a formula of θe that mentions outputs,
        which only imported specifications can have, is not decided by the inputs and
        never named)."""

        def broken(item: SpecFormula) -> bool:
            try:
                return not evaluate(item.formula, given, None, self.enums)
            except (KeyError, ValueError):
                return False

        return violation(0, [f for f in self.spec.env_init if broken(f)])

    def _violations(self, current: dict[str, int], given: dict[str, int]) -> list[SpecFormula]:
        nxt = dict(current)
        nxt.update(given)
        return [
            f for f in self.spec.env_safety if not holds_safety(f.formula, current, nxt, self.enums)
        ]

    def _safe(self, current: dict[str, int], nxt: dict[str, int]) -> bool:
        return all(holds_safety(f.formula, current, nxt, self.enums) for f in self.spec.sys_safety)

    def _fallback(self, given: dict[str, int], *, entering: bool) -> StepResult:
        assert self._values is not None
        current = self._values
        events: list[RuntimeEvent] = []
        if entering:
            events.append(violation(self._step, self._violations(current, given)))
        else:
            resumed = self._resynchronize(current, given)
            if resumed is not None:
                self._enter(resumed)
                return self._result((Resynchronized(self._step, resumed),))
            broken = self._violations(current, given)
            if broken:
                events.append(violation(self._step, broken))
        chosen = None
        for candidate in itertools.islice(self._candidates(current, given), FALLBACK_CANDIDATES):
            if self._safe(current, candidate):
                chosen = candidate
                break
        if chosen is None:
            chosen = self._hold(current, given)
            events.append(UnsafeFallback(self._step))
        events.append(Fallback(self._step, "holding position, behaviors off where allowed"))
        self._state = None
        self._values = chosen
        return self._result(tuple(events))

    def _hold(self, current: dict[str, int], given: dict[str, int]) -> dict[str, int]:
        values = dict(given)
        for var in self._outputs:
            if var.role == "region":
                values[var.name] = current[var.name]
            elif var.role == "behavior":
                values[var.name] = 0  # off, or the idle behavior of an enumeration
            else:
                values[var.name] = current[var.name]
        return values

    def _candidates(
        self, current: dict[str, int], given: dict[str, int]
    ) -> Iterator[dict[str, int]]:
        """Output valuations in order of preference: hold the region, fewest behaviors."""
        held = self._hold(current, given)
        regions = [v for v in self._outputs if v.role == "region"]
        others = [v for v in self._outputs if v.role != "region"]
        region_choices: list[dict[str, int]] = [{}]
        for var in regions:
            here = current[var.name]
            order = [here] + [k for k in range(var.low, var.high + 1) if k != here]
            region_choices = [dict(c, **{var.name: k}) for c in region_choices for k in order]
        bool_others = [v for v in others if v.kind == "bool"]
        wide_others = [v for v in others if v.kind != "bool"]
        for region_choice in region_choices:
            for count in range(len(bool_others) + 1):
                for on in itertools.combinations(bool_others, count):
                    base = dict(held)
                    base.update(region_choice)
                    for var in bool_others:
                        base[var.name] = 1 if var in on else 0
                    if not wide_others:
                        yield base
                        continue
                    domains = [range(v.low, v.high + 1) for v in wide_others]
                    for combo in itertools.product(*domains):
                        candidate = dict(base)
                        for var, k in zip(wide_others, combo, strict=True):
                            candidate[var.name] = k
                        yield candidate

    def _resynchronize(self, current: dict[str, int], given: dict[str, int]) -> int | None:
        if self._by_input is None:
            index: dict[tuple[int, ...], list[int]] = {}
            for state in self.controller.states:
                key = tuple(state.values[p] for p in self.controller.input_positions)
                index.setdefault(key, []).append(state.id)
            self._by_input = index
        candidates = self._by_input.get(self.controller.input_key(given), [])
        best: tuple[int, int] | None = None
        if self._violations(current, given):
            return None
        for candidate in candidates:
            nxt = self.controller.valuation(candidate)
            if not self._safe(current, nxt):
                continue
            changes = sum(1 for var in self._outputs if nxt[var.name] != current[var.name])
            if best is None or (changes, candidate) < best:
                best = (changes, candidate)
        return best[1] if best is not None else None
