"""The explicit controller: the reachable part of the symbolic strategy as a Mealy machine.

States are enumerated breadth-first from the initial states
(:meth:`~playcall.synthesis.strategy.SymbolicStrategy.initial_states`); each state has one
successor per admissible next input valuation, in lexicographic order of the input values
(inputs = environment variables in the spec's order). Ids are BFS discovery order, so the
same spec always yields the same machine (the strategy's choices are deterministic, see
:mod:`playcall.synthesis.strategy` for the tie-break).

A machine state is the valuation of every spec variable plus the goal counter; two
strategy states with the same valuation and counter are the same machine state.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

from playcall.spec.model import Variable
from playcall.synthesis.errors import StateLimitExceeded
from playcall.synthesis.strategy import StrategyState, SymbolicStrategy

if TYPE_CHECKING:
    from playcall.synthesis.gr1 import Solution

__all__ = ["DEFAULT_MAX_STATES", "ExplicitMachine", "MachineState", "explicit_machine"]

DEFAULT_MAX_STATES = 200_000


@dataclass(frozen=True, slots=True)
class MachineState:
    """A state of the explicit machine.

    ``valuation``: every spec variable in ``spec.variables`` order; bools as 0/1, enums as
    the value's index, integers as their value. ``goal``: the index of the system goal
    (``spec.sys_liveness``) the controller pursues when leaving this state (the counter
    already moved past the goals this state satisfies)."""

    id: int
    valuation: tuple[tuple[str, int], ...]
    goal: int

    def values(self) -> dict[str, int]:
        return dict(self.valuation)


@dataclass(frozen=True, slots=True)
class ExplicitMachine:
    """A Mealy machine: from state ``s``, when the environment picks its k-th admissible
    next input valuation (lexicographic order), the controller moves to
    ``successors[s][k]``. ``initial``: one state per admissible initial input valuation
    (slugs semantics; per admissible initial state under robotics semantics), in
    lexicographic order."""

    variables: tuple[Variable, ...]
    states: tuple[MachineState, ...]
    initial: tuple[int, ...]
    successors: tuple[tuple[int, ...], ...]

    @property
    def inputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.owner == "env")

    @property
    def outputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.owner == "sys")

    def __len__(self) -> int:
        return len(self.states)


def explicit_machine(
    source: Solution | SymbolicStrategy, *, max_states: int = DEFAULT_MAX_STATES
) -> ExplicitMachine:
    """Enumerate the reachable part of the strategy of a realizable solution.

    Raises :class:`~playcall.synthesis.errors.StateLimitExceeded` beyond ``max_states``
    states and :class:`~playcall.errors.UnrealizableError` for unrealizable solutions."""
    strategy = source if isinstance(source, SymbolicStrategy) else SymbolicStrategy(source)
    ids: dict[tuple[tuple[tuple[str, int], ...], int], int] = {}
    states: list[MachineState] = []
    pending: deque[StrategyState] = deque()

    def intern(state: StrategyState) -> int:
        key = (state.valuation, state.goal)
        found = ids.get(key)
        if found is not None:
            return found
        if len(states) >= max_states:
            raise StateLimitExceeded(max_states)
        new_id = len(states)
        ids[key] = new_id
        states.append(MachineState(new_id, state.valuation, state.goal))
        pending.append(state)
        return new_id

    initial = tuple(intern(state) for state in strategy.initial_states())
    successors: list[tuple[int, ...]] = []
    while pending:
        state = pending.popleft()
        successors.append(tuple(intern(nxt) for _, nxt in strategy.successors(state)))
    return ExplicitMachine(
        variables=strategy.spec.variables,
        states=tuple(states),
        initial=initial,
        successors=tuple(successors),
    )
