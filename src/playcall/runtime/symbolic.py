"""Run a controller from the symbolic strategy (BDDs), without enumerating its states.

For playbooks whose explicit machine would be too large, :class:`SymbolicExecutor`
steps the engine's :class:`~playcall.synthesis.strategy.SymbolicStrategy` directly. It
has the same interface, events and safe fallback as the explicit
:class:`~playcall.runtime.executor.Executor` (see docs/runtime.md); state ids are
assigned in the order states are first visited. Re-entering the strategy after a
fallback is possible from any state of the winning region.
"""

from __future__ import annotations

from collections.abc import Mapping

from playcall.runtime.executor import (
    AssumptionViolation,
    Executor,
    ExecutorError,
    Fallback,
    Resynchronized,
    RuntimeEvent,
    StepResult,
)
from playcall.spec.evaluate import EnumTable
from playcall.synthesis import AssumptionViolation as StrategyViolation
from playcall.synthesis import StrategyError, StrategyState, SymbolicStrategy


class SymbolicExecutor(Executor):
    """Steps a :class:`SymbolicStrategy` with the executor's semantics."""

    def __init__(self, strategy: SymbolicStrategy) -> None:
        self.strategy = strategy
        self.spec = strategy.spec
        self.enums = EnumTable(self.spec)
        self._inputs = [v for v in self.spec.variables if v.owner == "env"]
        self._outputs = [v for v in self.spec.variables if v.owner == "sys"]
        self._input_names = {v.name for v in self._inputs}
        self._state: int | None = None
        self._values: dict[str, int] | None = None
        self._step = -1
        self._by_input = None
        self._current: StrategyState | None = None
        self._ids: dict[tuple[tuple[tuple[str, int], ...], int], int] = {}

    # --- the parts that differ from the explicit executor -----------------------------

    def default_initial_inputs(self) -> dict[str, int]:
        first = next(iter(self.strategy.initial_states()))
        return {v.name: first[v.name] for v in self._inputs}

    def reset(self, inputs: Mapping[str, int | bool] | None = None) -> StepResult:
        given = self._normalise(inputs) if inputs is not None else self.default_initial_inputs()
        self._step = 0
        try:
            self._enter_state(self.strategy.initial(given))
            return self._result(())
        except StrategyError:
            pass
        values = dict(given)
        for var in self._outputs:
            values[var.name] = var.low
        self._state = None
        self._current = None
        self._values = values
        labels = tuple(f.label for f in self.spec.env_init)
        events: list[RuntimeEvent] = [
            AssumptionViolation(0, labels, ("initial inputs outside the initial condition",)),
            Fallback(0, "initial inputs outside the initial condition"),
        ]
        return self._result(tuple(events))

    def step(self, inputs: Mapping[str, int | bool]) -> StepResult:
        if self._values is None:
            raise ExecutorError("call reset() before step()")
        given = self._normalise(inputs)
        self._step += 1
        if self._current is not None:
            try:
                self._enter_state(self.strategy.step(self._current, given))
                return self._result(())
            except StrategyViolation:
                return self._fallback(given, entering=True)
        return self._fallback(given, entering=False)

    def _enter_state(self, state: StrategyState) -> None:
        key = (state.valuation, state.goal)
        ident = self._ids.setdefault(key, len(self._ids))
        self._current = state
        self._state = ident
        self._values = state.values()

    def _result(self, events: tuple[RuntimeEvent, ...]) -> StepResult:
        assert self._values is not None
        goal = self._current.goal if self._current is not None and self._state is not None else None
        return StepResult(self._step, dict(self._values), self._state, goal, events)

    def _fallback(self, given: dict[str, int], *, entering: bool) -> StepResult:
        result = super()._fallback(given, entering=entering)
        if result.state is None:
            self._current = None
        return result

    def _resynchronize(self, current: dict[str, int], given: dict[str, int]) -> int | None:
        """Re-enter from the current (fallback) state if it is winning: step the
        strategy from it with the new inputs."""
        if self._violations(current, given):
            return None
        valuation = tuple((v.name, int(current[v.name])) for v in self.spec.variables)
        for goal in range(max(1, len(self.spec.sys_liveness))):
            candidate = StrategyState(valuation, goal)
            try:
                self.strategy.rank(candidate)
                nxt = self.strategy.step(candidate, given)
            except StrategyError:
                continue
            if not self._safe(current, nxt.values()):
                continue
            self._enter_state(nxt)
            assert self._state is not None
            return self._state
        return None

    def _enter(self, state: int) -> None:
        """Called by the base class after :meth:`_resynchronize`; already entered."""
        assert state == self._state


__all__ = ["Resynchronized", "SymbolicExecutor"]
