"""Build the explicit controller from the engine's enumerated Mealy machine."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from playcall.controller.model import Controller, ControllerState
from playcall.controller.symbolic import SymbolicController
from playcall.spec.model import GR1Spec


class _State(Protocol):
    @property
    def id(self) -> int: ...
    @property
    def valuation(self) -> tuple[tuple[str, int], ...]: ...
    @property
    def goal(self) -> int: ...


class _Machine(Protocol):
    @property
    def states(self) -> tuple[_State, ...]: ...
    @property
    def initial(self) -> tuple[int, ...]: ...
    @property
    def successors(self) -> tuple[tuple[int, ...], ...]: ...


def controller_from_machine(
    spec: GR1Spec,
    machine: _Machine,
    *,
    vehicles: tuple[str, ...] = (),
    metadata: tuple[tuple[str, str], ...] = (),
) -> Controller:
    """Wrap an :class:`~playcall.synthesis.explicit.ExplicitMachine` with its spec."""
    names = [v.name for v in spec.variables]
    states = []
    for state in machine.states:
        values = dict(state.valuation)
        states.append(ControllerState(state.id, tuple(int(values[n]) for n in names), state.goal))
    return Controller(
        name=spec.name,
        spec=spec,
        states=tuple(states),
        initial=tuple(machine.initial),
        successors=tuple(tuple(s) for s in machine.successors),
        vehicles=vehicles,
        goals=tuple(f.label for f in spec.sys_liveness),
        metadata=metadata,
    )


def symbolic_controller(
    solution: Any,
    *,
    vehicles: tuple[str, ...] = (),
    metadata: tuple[tuple[str, str], ...] = (),
    progress: Callable[[str], None] | None = None,
) -> SymbolicController:
    """The symbolic controller of a realizable :class:`~playcall.synthesis.gr1.Solution`
    (raises :class:`~playcall.errors.UnrealizableError` otherwise)."""
    from playcall.synthesis.relation import build_strategy_relation

    relation = build_strategy_relation(solution, progress=progress)
    spec = solution.spec
    return SymbolicController(
        name=spec.name,
        spec=spec,
        context=relation.context,
        semantics=relation.semantics,
        moves=relation.moves,
        goals=relation.goals,
        goal_has_next=relation.goal_has_next,
        rings=relation.rings,
        winning=relation.winning,
        initial=relation.initial,
        env_safety=relation.env_safety,
        vehicles=vehicles,
        goal_labels=tuple(f.label for f in spec.sys_liveness) or ("true",),
        metadata=metadata,
    )
