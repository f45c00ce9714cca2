"""What every code generator emits, computed once from a controller.

A plan is made from an explicit :class:`~playcall.controller.model.Controller` (both
modes), or from a :class:`~playcall.controller.symbolic.SymbolicController`: in the
``bdd`` mode from its BDDs alone (:mod:`playcall.codegen.symbolic`; the plan then has no
state tables), in the ``table`` mode from its explicit machine, which it must have.

The plan fixes the encoding shared by the C and the Python code:

* a valuation is an array in ``spec.variables`` order;
* the *input key* of a valuation is the mixed-radix number of its inputs,
  ``sum((value_i - low_i) * weight_i)`` with the last input the least significant digit;
* the successors of a state are its (input key, successor) pairs sorted by key, with
  the executor's rule for a repeated key (the last successor listed wins); the initial
  states likewise;
* the resynchronisation index lists every state by (input key, id);
* the fallback's candidate order (regions, boolean outputs, wider outputs) is the
  executor's, bounded by :data:`~playcall.runtime.executor.FALLBACK_CANDIDATES`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.codegen.exprs import INT_LIMIT, CodegenError
from playcall.controller.model import Controller
from playcall.controller.symbolic import AnyController, SymbolicController
from playcall.runtime.executor import FALLBACK_CANDIDATES
from playcall.spec.model import GR1Spec, Variable

Mode: TypeAlias = Literal["table", "bdd"]
Layout: TypeAlias = Literal["auto", "dense", "sparse"]

KEY_LIMIT = 2**63


@dataclass(frozen=True, slots=True)
class VarInfo:
    position: int
    var: Variable

    @property
    def name(self) -> str:
        return self.var.name

    @property
    def low(self) -> int:
        return self.var.low

    @property
    def high(self) -> int:
        return self.var.high

    @property
    def size(self) -> int:
        return self.var.domain_size


@dataclass(frozen=True)
class Plan:
    """``controller`` is the explicit machine (``None`` in the symbolic mode, which has
    ``symbolic`` instead and no state tables: ``state_values`` … ``resync`` are empty)."""

    controller: Controller | None
    symbolic: SymbolicController | None
    spec: GR1Spec
    name: str
    mode: Mode
    dense: bool
    variables: tuple[VarInfo, ...]
    inputs: tuple[VarInfo, ...]
    outputs: tuple[VarInfo, ...]
    input_weights: tuple[int, ...]  # per input, in input order
    input_space: int
    state_values: tuple[tuple[int, ...], ...]
    state_goals: tuple[int, ...]
    successors: tuple[tuple[tuple[int, int], ...], ...]  # per state: sorted (key, succ)
    initial: tuple[tuple[int, int], ...]  # sorted (key, state)
    resync: tuple[tuple[int, int], ...]  # sorted (key, state) over every state
    # fallback
    regions: tuple[VarInfo, ...]  # outputs with role region, output order
    bool_others: tuple[VarInfo, ...]
    wide_others: tuple[VarInfo, ...]
    region_combos: int  # min(product of region domains, FALLBACK_CANDIDATES)
    wide_combos: int  # min(product of wide domains, FALLBACK_CANDIDATES)
    candidates: int  # FALLBACK_CANDIDATES
    default_inputs: tuple[int, ...]  # per input: the executor's default initial inputs
    goal_count: int

    @property
    def is_symbolic(self) -> bool:
        """Generated from the BDDs of a symbolic controller (no state ids)."""
        return self.symbolic is not None

    @property
    def state_count(self) -> int:
        return len(self.state_values)

    @property
    def transition_count(self) -> int:
        return sum(len(s) for s in self.successors)

    def input_key(self, values: tuple[int, ...] | list[int]) -> int:
        return sum(
            (values[v.position] - v.low) * w
            for v, w in zip(self.inputs, self.input_weights, strict=True)
        )

    def held_value(self, var: VarInfo) -> str:
        """How the fallback's held valuation sets an output: ``zero`` for a behavior (off,
        or the idle behavior of an enumeration), ``keep`` (the current value) otherwise."""
        role = var.var.role
        return "zero" if role == "behavior" else "keep"


def _weights(inputs: tuple[VarInfo, ...]) -> tuple[tuple[int, ...], int]:
    weights = [0] * len(inputs)
    total = 1
    for k in range(len(inputs) - 1, -1, -1):
        weights[k] = total
        total *= inputs[k].size
    return tuple(weights), total


def _product(sizes: list[int]) -> int:
    total = 1
    for size in sizes:
        total *= size
    return total


TABLE_NEEDS_EXPLICIT = (
    "this controller holds only the symbolic controller; the table mode needs its "
    "explicit machine: synthesize it with --explicit (`playcall synth --explicit`), or "
    "generate the symbolic mode (--mode bdd), which needs only the BDDs"
)


def make_plan(controller: AnyController, *, mode: Mode = "table", layout: Layout = "auto") -> Plan:
    if mode not in ("table", "bdd"):
        raise CodegenError(f"unknown code generation mode '{mode}' (use table or bdd)")
    if layout not in ("auto", "dense", "sparse"):
        raise CodegenError(f"unknown table layout '{layout}' (use auto, dense or sparse)")
    if isinstance(controller, SymbolicController):
        if mode == "bdd":
            return _symbolic_plan(controller)
        if controller.explicit is None:
            raise CodegenError(TABLE_NEEDS_EXPLICIT)
        controller = controller.explicit
    return _explicit_plan(controller, mode=mode, layout=layout)


def _variables(
    spec: GR1Spec,
) -> tuple[tuple[VarInfo, ...], tuple[VarInfo, ...], tuple[VarInfo, ...]]:
    for var in spec.variables:
        if abs(var.low) >= INT_LIMIT or abs(var.high) >= INT_LIMIT:
            raise CodegenError(f"the domain of {var.name} is too large for int32")
    variables = tuple(VarInfo(i, v) for i, v in enumerate(spec.variables))
    inputs = tuple(v for v in variables if v.var.owner == "env")
    outputs = tuple(v for v in variables if v.var.owner == "sys")
    return variables, inputs, outputs


@dataclass(frozen=True, slots=True)
class _Fallback:
    regions: tuple[VarInfo, ...]
    bool_others: tuple[VarInfo, ...]
    wide_others: tuple[VarInfo, ...]
    region_combos: int
    wide_combos: int


def _fallback(outputs: tuple[VarInfo, ...]) -> _Fallback:
    regions = tuple(v for v in outputs if v.var.role == "region")
    others = [v for v in outputs if v.var.role != "region"]
    wide_others = tuple(v for v in others if v.var.kind != "bool")
    cap = FALLBACK_CANDIDATES
    return _Fallback(
        regions=regions,
        bool_others=tuple(v for v in others if v.var.kind == "bool"),
        wide_others=wide_others,
        region_combos=min(_product([v.size for v in regions]), cap),
        wide_combos=min(_product([v.size for v in wide_others]), cap),
    )


def _symbolic_plan(controller: SymbolicController) -> Plan:
    spec = controller.spec
    if not controller.goals:
        raise CodegenError("the controller has no goals")
    variables, inputs, outputs = _variables(spec)
    weights, space = _weights(inputs)
    if space > KEY_LIMIT:
        raise CodegenError(f"the input space ({space} valuations) does not fit a 64-bit key")
    fallback = _fallback(outputs)
    ctx = controller.context
    defaults = ctx.pick(controller.initial, [v.name for v in inputs])
    if defaults is None:
        raise CodegenError("the controller has no initial state")
    return Plan(
        controller=None,
        symbolic=controller,
        spec=spec,
        name=controller.name,
        mode="bdd",
        dense=False,
        variables=variables,
        inputs=inputs,
        outputs=outputs,
        input_weights=weights,
        input_space=space,
        state_values=(),
        state_goals=(),
        successors=(),
        initial=(),
        resync=(),
        default_inputs=tuple(defaults[v.name] for v in inputs),
        goal_count=len(controller.goals),
        regions=fallback.regions,
        bool_others=fallback.bool_others,
        wide_others=fallback.wide_others,
        region_combos=fallback.region_combos,
        wide_combos=fallback.wide_combos,
        candidates=FALLBACK_CANDIDATES,
    )


def _explicit_plan(controller: Controller, *, mode: Mode, layout: Layout) -> Plan:
    spec = controller.spec
    if not controller.states:
        raise CodegenError("the controller has no states")
    for index, state in enumerate(controller.states):
        if state.id != index:
            raise CodegenError(f"state {index} has id {state.id}; ids must be 0, 1, 2 ...")
        if len(state.values) != len(spec.variables):
            raise CodegenError(f"state {index} does not give a value to every variable")
    variables, inputs, outputs = _variables(spec)
    weights, space = _weights(inputs)
    if space > KEY_LIMIT:
        raise CodegenError(f"the input space ({space} valuations) does not fit a 64-bit key")
    states = controller.states
    values = tuple(s.values for s in states)
    goals = tuple(s.goal for s in states)
    for info in variables:
        for row in values:
            if not info.low <= row[info.position] <= info.high:
                raise CodegenError(f"a state gives {info.name} a value outside its domain")

    def key_of(state: int) -> int:
        row = values[state]
        return sum((row[v.position] - v.low) * w for v, w in zip(inputs, weights, strict=True))

    keys = [key_of(s) for s in range(len(states))]
    successors: list[tuple[tuple[int, int], ...]] = []
    for succ in controller.successors:
        table: dict[int, int] = {}
        for t in succ:
            table[keys[t]] = t  # the executor's dict: the last one listed wins
        successors.append(tuple(sorted(table.items())))
    if len(successors) != len(states):
        raise CodegenError("the controller's successor lists do not match its states")
    first: dict[int, int] = {}
    for s in controller.initial:
        first[keys[s]] = s
    if not first:
        raise CodegenError("the controller has no initial state")
    resync = tuple(sorted((keys[s], s) for s in range(len(states))))

    transitions = sum(len(s) for s in successors)
    if layout == "auto":
        dense = len(states) * space <= 2 * transitions or space <= 4
    else:
        dense = layout == "dense"
    if dense and len(states) * space > 64_000_000:
        raise CodegenError("a dense successor table would be too large; use layout sparse")
    initial_values = values[controller.initial[0]]
    fallback = _fallback(outputs)
    return Plan(
        controller=controller,
        symbolic=None,
        spec=spec,
        name=controller.name,
        mode=mode,
        dense=dense,
        variables=variables,
        inputs=inputs,
        outputs=outputs,
        input_weights=weights,
        input_space=space,
        state_values=values,
        state_goals=goals,
        successors=tuple(successors),
        initial=tuple(sorted(first.items())),
        resync=resync,
        default_inputs=tuple(initial_values[v.position] for v in inputs),
        goal_count=max(goals) + 1,
        regions=fallback.regions,
        bool_others=fallback.bool_others,
        wide_others=fallback.wide_others,
        region_combos=fallback.region_combos,
        wide_combos=fallback.wide_combos,
        candidates=FALLBACK_CANDIDATES,
    )
