"""The symbolic mode: the strategy's next-value functions as BDDs, exported as a node table.

Over the bits of (current valuation of every variable, goal counter, next inputs) the
controller's transition function is a set of boolean functions:

* ``defined``: the next inputs are admissible from the current state (there is a
  successor);
* one function per bit of every output and of the goal counter: that bit of the
  successor.

They are built with ``dd.cudd`` from the explicit controller (so they are equal to it by
construction, and :func:`build_bdd_table` checks every transition again on the exported
table), the output functions are simplified against ``defined`` (their value elsewhere
is irrelevant), the variables are reordered by sifting, and the result is exported as a
table of nodes ``(bit, low, high)`` without complement edges. Node 0 is *false*, node 1
is *true*; a walk from a root reads one bit per node and ends at a terminal after at most
``bit_count`` nodes.

A value is encoded in binary as ``value - low`` (least significant bit first). The
successor's state id is found by binary search of its *valuation key*: the mixed-radix
number of (every variable, goal) with the goal the least significant digit.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from playcall.codegen.exprs import CodegenError
from playcall.codegen.nodes import BitField, NodeTable, StepBits, export_nodes
from playcall.codegen.plan import KEY_LIMIT, Plan
from playcall.spec.bits import BitLayout
from playcall.symbolic.backend import union


@dataclass(frozen=True)
class BddTable(NodeTable):
    """The node table of an explicit machine, with the index that finds the successor's
    state id: ``value_keys``, the sorted (valuation key, state id) pairs."""

    value_weights: tuple[int, ...]  # per variable (spec order); the goal's weight is 1
    value_space: int
    value_keys: tuple[tuple[int, int], ...]  # sorted (valuation key, state id)


def _bits(value: int, field: BitField) -> Iterable[tuple[int, bool]]:
    code = value - field.low
    for b in range(field.width):
        yield field.offset + b, bool((code >> b) & 1)


def state_bits(
    table: NodeTable, values: tuple[int, ...], goal: int, inputs: list[int]
) -> list[int]:
    """The bit vector of (current valuation, goal, next input values in input order)."""
    bits = [0] * table.bit_count
    for field in table.current:
        for index, bit in _bits(values[field.position], field):
            bits[index] = int(bit)
    for index, bit in _bits(goal, table.goal):
        bits[index] = int(bit)
    for field, value in zip(table.next_inputs, inputs, strict=True):
        for index, bit in _bits(value, field):
            bits[index] = int(bit)
    return bits


def build_bdd_table(plan: Plan) -> BddTable:
    """Build, simplify, export and check the BDDs of ``plan``'s controller."""
    from dd import cudd

    seen: dict[tuple[tuple[int, ...], int], int] = {}
    for s, (row, goal) in enumerate(zip(plan.state_values, plan.state_goals, strict=True)):
        if (row, goal) in seen:
            raise CodegenError(
                f"states {seen[(row, goal)]} and {s} have the same valuation and goal, so the "
                "symbolic mode cannot tell them apart; use mode table"
            )
        seen[(row, goal)] = s
    goal_count = max(plan.state_goals) + 1
    step = StepBits.of(BitLayout.of(plan.spec), goal_count)
    current, goal_field, next_inputs = step.current, step.goal, step.next_inputs
    bit_count = step.bit_count

    weights = [0] * len(plan.variables)
    space = goal_count
    for v in reversed(plan.variables):
        weights[v.position] = space
        space *= v.size
    if space > KEY_LIMIT:
        raise CodegenError(f"the valuation space ({space}) does not fit a 64-bit key")

    def value_key(row: tuple[int, ...], goal: int) -> int:
        return goal + sum((row[v.position] - v.low) * weights[v.position] for v in plan.variables)

    bdd = cudd.BDD()
    bdd.configure(reordering=False)
    names = [f"b{k}" for k in range(bit_count)]
    if names:
        bdd.declare(*names)

    def cube(assignment: Iterable[tuple[int, bool]]) -> Any:
        return bdd.cube({names[k]: bit for k, bit in assignment})

    def input_values(key: int) -> list[int]:
        out = []
        for v, w in zip(plan.inputs, plan.input_weights, strict=True):
            out.append(v.low + (key // w) % v.size)
        return out

    input_cubes: dict[int, Any] = {}

    def input_cube(key: int) -> Any:
        if key not in input_cubes:
            pairs: list[tuple[int, bool]] = []
            for field, value in zip(next_inputs, input_values(key), strict=True):
                pairs.extend(_bits(value, field))
            input_cubes[key] = cube(pairs)
        return input_cubes[key]

    memo: dict[frozenset[int], Any] = {}

    def input_set(keys: frozenset[int]) -> Any:
        if keys not in memo:
            memo[keys] = union(bdd.false, [input_cube(k) for k in sorted(keys)])
        return memo[keys]

    # the functions: defined, then every output bit, then every goal bit
    selectors: list[tuple[int, int]] = []  # (variable position or -1, bit)
    for v in plan.outputs:
        selectors.extend((v.position, b) for b in range(current[v.position].width))
    selectors.extend((-1, b) for b in range(goal_field.width))
    lows = {v.position: v.low for v in plan.variables}
    parts: list[list[Any]] = [[] for _ in range(len(selectors) + 1)]
    for s, succ in enumerate(plan.successors):
        if not succ:
            continue
        pairs: list[tuple[int, bool]] = []
        for field in current:
            pairs.extend(_bits(plan.state_values[s][field.position], field))
        pairs.extend(_bits(plan.state_goals[s], goal_field))
        here = cube(pairs)
        parts[0].append(here & input_set(frozenset(k for k, _ in succ)))
        for j, (position, b) in enumerate(selectors):
            ones = frozenset(
                k
                for k, t in succ
                if (
                    (
                        plan.state_goals[t]
                        if position < 0
                        else plan.state_values[t][position] - lows[position]
                    )
                    >> b
                )
                & 1
            )
            if ones:
                parts[j + 1].append(here & input_set(ones))
    functions = [union(bdd.false, p) for p in parts]
    defined = functions[0]
    if bdd.count(defined, nvars=bit_count) != plan.transition_count:
        raise CodegenError("internal error: the transition BDD does not count the transitions")
    for j in range(1, len(functions)):
        simpler = cudd.restrict(functions[j], defined)
        if simpler.dag_size < functions[j].dag_size:
            functions[j] = simpler
    memo.clear()
    input_cubes.clear()
    parts.clear()
    cudd.reorder(bdd)

    # export without complement edges
    bit_index = {name: k for k, name in enumerate(names)}
    var_of, low_of, high_of, roots = export_nodes(
        bdd, functions, bit_index.__getitem__, bit_count, low_first=False
    )
    output_roots: list[tuple[int, ...]] = []
    cursor = 1
    for v in plan.outputs:
        width = current[v.position].width
        output_roots.append(tuple(roots[cursor : cursor + width]))
        cursor += width
    goal_roots = tuple(roots[cursor:])
    table = BddTable(
        bit_count=bit_count,
        current=tuple(current),
        goal=goal_field,
        next_inputs=tuple(next_inputs),
        var=tuple(var_of),
        low=tuple(low_of),
        high=tuple(high_of),
        defined=roots[0],
        outputs=tuple(output_roots),
        goal_roots=goal_roots,
        goal_count=goal_count,
        value_weights=tuple(weights),
        value_space=space,
        value_keys=tuple(sorted((value_key(r, g), s) for (r, g), s in seen.items())),
    )
    _check(plan, table)
    return table


def _decode(table: BddTable, roots: tuple[int, ...], low: int, bits: list[int]) -> int:
    code = 0
    for b, root in enumerate(roots):
        code |= table.evaluate(root, bits) << b
    return low + code


def _check(plan: Plan, table: BddTable) -> None:
    """Every transition of the controller, evaluated on the exported table."""
    for s, succ in enumerate(plan.successors):
        row, goal = plan.state_values[s], plan.state_goals[s]
        for _key, t in succ:
            target = plan.state_values[t]
            bits = state_bits(table, row, goal, [target[v.position] for v in plan.inputs])
            ok = table.evaluate(table.defined, bits) == 1
            for v, roots in zip(plan.outputs, table.outputs, strict=True):
                ok = ok and _decode(table, roots, v.low, bits) == target[v.position]
            ok = ok and _decode(table, table.goal_roots, 0, bits) == plan.state_goals[t]
            if not ok:
                raise CodegenError(
                    f"internal error: the exported BDD disagrees with transition {s} -> {t}"
                )
