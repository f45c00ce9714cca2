"""Run a symbolic controller (BDDs) step by step, without enumerating its states.

:class:`SymbolicExecutor` steps a :class:`~playcall.controller.symbolic.SymbolicController`
(synthesized, or loaded from a version 2 controller file: no solver is needed). It has
the interface, the events and the safe fallback of the explicit
:class:`~playcall.runtime.executor.Executor` (docs/runtime.md); state ids are assigned in
the order states are first visited. After a fallback it re-enters the controller from
any state of the winning region.
"""

from __future__ import annotations

from collections.abc import Mapping

from playcall.controller.symbolic import AnyController, ControllerError, SymbolicController
from playcall.runtime.executor import (
    Executor,
    ExecutorError,
    Fallback,
    Resynchronized,
    RuntimeEvent,
    StepResult,
)
from playcall.spec.evaluate import EnumTable


class SymbolicExecutor(Executor):
    """Steps a :class:`SymbolicController` with the executor's semantics."""

    def __init__(self, controller: SymbolicController) -> None:
        self.symbolic = controller
        self.spec = controller.spec
        self.enums = EnumTable(self.spec)
        self._inputs = [v for v in self.spec.variables if v.owner == "env"]
        self._outputs = [v for v in self.spec.variables if v.owner == "sys"]
        self._input_names = {v.name for v in self._inputs}
        self._state: int | None = None
        self._values: dict[str, int] | None = None
        self._step = -1
        self._by_input = None
        self._goal: int | None = None
        self._ids: dict[tuple[tuple[int, ...], int], int] = {}

    # --- the parts that differ from the explicit executor -----------------------------

    def default_initial_inputs(self) -> dict[str, int]:
        """The smallest admissible initial inputs (for playbooks: no play, mission sensors
        false, health sensors true)."""
        ctx = self.symbolic.context
        names = tuple(v.name for v in self._inputs)
        chosen = ctx.pick(self.symbolic.initial, names)
        if chosen is None:  # pragma: no cover - a realizable controller has initial states
            raise ExecutorError("the controller has no initial state")
        return chosen

    def reset(self, inputs: Mapping[str, int | bool] | None = None) -> StepResult:
        given = self._normalise(inputs) if inputs is not None else self.default_initial_inputs()
        self._step = 0
        try:
            found = self.symbolic.initial_state(given)
        except ControllerError as error:
            raise ExecutorError(str(error)) from None
        if found is not None:
            self._enter_values(*found)
            return self._result(())
        values = dict(given)
        for var in self._outputs:
            values[var.name] = var.low
        self._state = None
        self._goal = None
        self._values = values
        events: list[RuntimeEvent] = [
            self._initial_violation(given),
            Fallback(0, "initial inputs outside the initial condition"),
        ]
        return self._result(tuple(events))

    def step(self, inputs: Mapping[str, int | bool]) -> StepResult:
        if self._values is None:
            raise ExecutorError("call reset() before step()")
        given = self._normalise(inputs)
        self._step += 1
        if self._state is not None and self._goal is not None:
            try:
                found = self.symbolic.successor(self._values, self._goal, given)
            except ControllerError as error:
                raise ExecutorError(str(error)) from None
            if found is not None:
                self._enter_values(*found)
                return self._result(())
            return self._fallback(given, entering=True)
        return self._fallback(given, entering=False)

    def _enter_values(self, values: dict[str, int], goal: int) -> None:
        key = (tuple(values[v.name] for v in self.spec.variables), goal)
        ident = self._ids.setdefault(key, len(self._ids))
        self._state = ident
        self._goal = goal
        self._values = dict(values)

    def _result(self, events: tuple[RuntimeEvent, ...]) -> StepResult:
        assert self._values is not None
        goal = self._goal if self._state is not None else None
        return StepResult(self._step, dict(self._values), self._state, goal, events)

    def _fallback(self, given: dict[str, int], *, entering: bool) -> StepResult:
        result = super()._fallback(given, entering=entering)
        if result.state is None:
            self._goal = None
        return result

    def _resynchronize(self, current: dict[str, int], given: dict[str, int]) -> int | None:
        """Re-enter from the current (fallback) state if it is winning: step the
        controller from it with the new inputs (the first goal counter that has a safe
        move)."""
        if self._violations(current, given):
            return None
        if not self.symbolic.in_domain(current):
            return None
        for goal in range(self.symbolic.goal_count):
            found = self.symbolic.successor(current, goal, given)
            if found is None or not self._safe(current, found[0]):
                continue
            self._enter_values(*found)
            assert self._state is not None
            return self._state
        return None

    def _enter(self, state: int) -> None:
        """Called by the base class after :meth:`_resynchronize`; already entered."""
        assert state == self._state


def make_executor(controller: AnyController) -> Executor:
    """The executor of a controller of either kind: the explicit machine's (a table
    lookup per step) when there is one, else :class:`SymbolicExecutor`."""
    if isinstance(controller, SymbolicController):
        if controller.explicit is not None:
            return Executor(controller.explicit)
        return SymbolicExecutor(controller)
    return Executor(controller)


__all__ = ["Resynchronized", "SymbolicExecutor", "make_executor"]
