"""The explicit controller: a Mealy machine over the specification's variables.

States are full valuations of every variable (inputs and outputs) plus the goal counter
of the strategy. From a state, for every admissible next input valuation there is one
successor, whose input part equals that valuation and whose output part is the
controller's answer. States are presented in the playbook's own names (region, active
behaviors, sensors, active play) through :meth:`Controller.view`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from playcall.spec.model import GR1Spec


@dataclass(frozen=True, slots=True)
class ControllerState:
    id: int
    values: tuple[int, ...]  # in spec.variables order; bools 0/1, enums the value index
    goal: int


@dataclass(frozen=True, slots=True)
class StateView:
    """A state in playbook terms."""

    play: str | None
    sensors: tuple[tuple[str, bool], ...]
    region: str | None
    behaviors: tuple[str, ...]
    other: tuple[tuple[str, int], ...] = ()


@dataclass(frozen=True)
class Controller:
    name: str
    spec: GR1Spec
    states: tuple[ControllerState, ...]
    initial: tuple[int, ...]
    successors: tuple[tuple[int, ...], ...]
    vehicles: tuple[str, ...] = ()
    goals: tuple[str, ...] = ()  # labels of the system liveness goals, in counter order
    metadata: tuple[tuple[str, str], ...] = field(default=())

    # --- derived indexes (computed once, on demand) ------------------------------

    @cached_property
    def variable_index(self) -> dict[str, int]:
        return {v.name: i for i, v in enumerate(self.spec.variables)}

    @cached_property
    def input_positions(self) -> tuple[int, ...]:
        return tuple(i for i, v in enumerate(self.spec.variables) if v.owner == "env")

    @cached_property
    def output_positions(self) -> tuple[int, ...]:
        return tuple(i for i, v in enumerate(self.spec.variables) if v.owner == "sys")

    @cached_property
    def _by_input(self) -> tuple[dict[tuple[int, ...], int], ...]:
        pos = self.input_positions
        return tuple(
            {tuple(self.states[s].values[p] for p in pos): s for s in succ}
            for succ in self.successors
        )

    @cached_property
    def _initial_by_input(self) -> dict[tuple[int, ...], int]:
        pos = self.input_positions
        return {tuple(self.states[s].values[p] for p in pos): s for s in self.initial}

    # --- queries ------------------------------------------------------------------

    def input_key(self, inputs: dict[str, int]) -> tuple[int, ...]:
        variables = self.spec.variables
        return tuple(int(inputs[variables[p].name]) for p in self.input_positions)

    def successor(self, state: int, inputs: dict[str, int]) -> int | None:
        """The successor of ``state`` for the next inputs, or None if the inputs are not
        admissible there (they break an environment assumption)."""
        return self._by_input[state].get(self.input_key(inputs))

    def initial_state(self, inputs: dict[str, int]) -> int | None:
        return self._initial_by_input.get(self.input_key(inputs))

    def valuation(self, state: int) -> dict[str, int]:
        return {v.name: self.states[state].values[i] for i, v in enumerate(self.spec.variables)}

    def view(self, state: int) -> StateView:
        return view_valuation(self.spec, self.valuation(state))

    @property
    def transition_count(self) -> int:
        return sum(len(s) for s in self.successors)


def view_valuation(spec: GR1Spec, values: dict[str, int]) -> StateView:
    """Present a valuation in the playbook's terms (roles of the variables)."""
    play: str | None = None
    sensors: list[tuple[str, bool]] = []
    region: str | None = None
    behaviors: list[str] = []
    other: list[tuple[str, int]] = []
    for var in spec.variables:
        value = values[var.name]
        if var.role == "command":
            if value and play is None:
                play = var.name
        elif var.role in ("mission", "health"):
            sensors.append((var.name, bool(value)))
        elif var.role == "region" and var.kind == "enum":
            region = var.values[value] if 0 <= value < len(var.values) else None
        elif var.role == "behavior":
            if var.kind == "enum":
                if value > 0:  # index 0 is the idle behavior
                    behaviors.append(var.values[value])
            elif value:
                behaviors.append(var.name)
        else:
            other.append((var.name, value))
    return StateView(play, tuple(sensors), region, tuple(behaviors), tuple(other))


