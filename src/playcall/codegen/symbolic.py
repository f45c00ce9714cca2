"""The symbolic mode straight from a symbolic controller: BDDs only, no state enumeration.

From a :class:`~playcall.controller.symbolic.SymbolicController` (synthesized, or loaded
from a version 2 controller file) this module builds, over the bits of (the current
valuation of every variable, the goal counter, the next inputs), the functions of one
step of :class:`playcall.runtime.symbolic.SymbolicExecutor`:

* ``defined``: some move is allowed (∃y'. M_g), i.e. the next inputs are admissible;
* per bit of every output: that bit of the move :class:`MoveChooser` prefers;
* per bit of the goal counter: the counter after the step (the counter rule of
  :class:`SymbolicController`: a satisfied step goal is passed, then every goal over
  current values the next state satisfies, at most once around);
* ``winning`` W over the current valuation (resynchronisation);
* the initial choice: ``init_defined`` (the initial inputs are admissible) and per bit of
  every output and of the counter the initial state for those inputs (the smallest
  outputs, as :meth:`SymbolicController.initial_state` picks them).

How they are computed (nothing is enumerated; every step is a BDD operation over all
states and inputs at once):

1. The controller's BDDs are copied into a private CUDD manager (so the controller's
   manager, its variable order and its reordering setting are left alone) that also has
   the bits of the goal counter, above every other bit.
2. Rules 1-3 of :mod:`playcall.controller.choice` (lowest ring, environment-consistent
   outputs, look-ahead) per goal j on M_j, with the same priority compositions written
   with fewer operations (see :class:`_Chooser`). The states whose look-ahead stops at
   goal g choose among their moves by goal g's rings: those moves are collected over
   every goal j (tagged with j's counter value) and chosen among once per g.
3. The results are combined over the counter bits, R(g, s, x', y') = ∨_j [g = j] ∧ R_j,
   and rule 4 (keep, then smallest) is applied once to R for all goals: bit by bit in
   the rule's order, the chosen value of bit b is f_b = ¬∃y'. R|_{b=0}, and R becomes
   R|_{b=f_b}, a relation without b. The f_b are the output functions. The relations of
   different goals share most of their nodes, so one pass costs about as much as one
   goal (on a 10×10 grid with 32 plays: 0.25 s for all 34 goals, against 2 s goal by
   goal).
4. The counter after the step: from the chosen moves C = defined ∧ ∧_b (y'_b ↔ f_b),
   whether goal g holds in the next state is ∃y'. C ∧ J_g'; passing the goals that hold
   from the counter (after a satisfied step goal, from the next one) gives the counter's
   next value as sets of (g, s, x'), hence its bits.
5. The output and counter functions are simplified against ``defined`` (CUDD's
   ``restrict``: their value where no move exists is never read), copied into a fresh
   manager, reordered by sifting and exported as a node table (bit, low, high) without
   complement edges, like :mod:`playcall.codegen.bdd`. The exported table is read back
   into BDDs and compared with the functions (the export is exact).

That the functions choose the same moves as :meth:`MoveChooser.choose` is checked by the
tests (tests/test_codegen_symbolic.py), relation by relation, and step by step against
the executor.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from playcall.codegen.bdd import BitField
from playcall.codegen.exprs import CodegenError
from playcall.controller.symbolic import SymbolicController
from playcall.symbolic.backend import Node, load_cudd, new_manager

__all__ = ["ChosenFunctions", "SymbolicTable", "build_symbolic_table", "chosen_functions"]

GOAL_BIT = "#goal@{}"  # the counter's bits in the private manager (no spec bit has '#')

Progress = Callable[[str], None]


def _width(size: int) -> int:
    return (size - 1).bit_length()


def _or_all(bdd: Any, items: Sequence[Any]) -> Any:
    layer = [u for u in items if u != bdd.false]
    if not layer:
        return bdd.false
    while len(layer) > 1:
        nxt = [layer[k] | layer[k + 1] for k in range(0, len(layer) - 1, 2)]
        if len(layer) % 2:
            nxt.append(layer[-1])
        layer = nxt
    return layer[0]


def _goal_values(goal_bits: Sequence[str], goal: int) -> dict[str, bool]:
    width = len(goal_bits)
    return {b: bool((goal >> (width - 1 - i)) & 1) for i, b in enumerate(goal_bits)}


def _goal_cube(bdd: Any, goal_bits: Sequence[str], goal: int) -> Node:
    values = _goal_values(goal_bits, goal)
    cube: Node = bdd.cube(values) if values else bdd.true
    return cube


# --- the functions ------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ChosenFunctions:
    """The step functions in the private manager ``bdd`` (bits named as in the
    controller's context, the counter's bits ``#goal@k``, k the weight)."""

    bdd: Any
    goal_bits: tuple[str, ...]  # most significant first
    defined: Node  # over (counter, current, next inputs)
    outputs: dict[str, Node]  # next output bit -> its function
    counter: tuple[Node, ...]  # per counter bit, least significant first
    winning: Node
    init_defined: Node  # over current input bits
    init_outputs: dict[str, Node]  # current output bit -> its initial value
    init_counter: tuple[Node, ...]
    default_inputs: dict[str, int]

    def goal_cube(self, goal: int) -> Node:
        return _goal_cube(self.bdd, self.goal_bits, goal)

    def relation(self, goal: int) -> Node:
        """The chosen moves of ``goal`` as a relation over (s, x', y'), in ``bdd``: the
        counterpart of ``MoveChooser.choose(moves[goal], goal)``."""
        bdd = self.bdd
        values = _goal_values(self.goal_bits, goal)

        def at(u: Node) -> Node:
            return bdd.let(values, u) if values else u

        result = at(self.defined)
        levels: dict[str, int] = bdd.var_levels
        for bit in sorted(self.outputs, key=levels.__getitem__, reverse=True):
            result = result & bdd.var(bit).equiv(at(self.outputs[bit]))
        return result


class _Chooser:
    """Rules 1-3 of :class:`~playcall.controller.choice.MoveChooser` per goal, and rule 4
    for all goals at once, in the private manager.

    The compositions are the chooser's, with fewer BDD operations: ``first`` keeps the
    moves not yet covered instead of the covered states; the look-ahead keeps apart the
    *live* moves (those of the states still looking ahead) from the moves already
    decided, so each goal of the look-ahead costs two operations on the live moves, and
    the lowest-ring choice of the states that stop at goal g is made once for every
    counter value (:meth:`stopped`).
    """

    def __init__(self, controller: SymbolicController, progress: Progress | None) -> None:
        cudd = load_cudd()
        self.cudd = cudd
        self.progress = progress
        sc = self.sc = controller
        ctx = sc.context
        chooser = sc.chooser
        n = self.n = len(sc.goals)
        self.goal_bits = tuple(GOAL_BIT.format(k) for k in reversed(range(_width(n))))
        bdd = self.bdd = new_manager()
        bdd.configure(reordering=False)
        for bit in (*self.goal_bits, *ctx.level_order()):
            bdd.declare(bit)
        previous = ctx.set_dynamic_reordering(False)
        try:
            self.moves = [self.copy(m) for m in sc.moves]
            self.goals = [self.copy(g) for g in sc.goals]
            self.goal_next = [
                None if sc.goal_has_next[j] else self.copy(chooser.goal_next(j)) for j in range(n)
            ]
            self.rings_next = [[self.copy(r) for r in chooser.rings_next(j)] for j in range(n)]
            self.winning_next = self.copy(chooser.winning_next())
            self.env_safety = self.copy(sc.env_safety)
            self.same = {v.name: self.copy(chooser.same(v.name)) for v in sc.spec.outputs}
            self.env_mentions_outputs = chooser.env_mentions_outputs
        finally:
            ctx.set_dynamic_reordering(previous)
        self.y_bits = list(ctx.sys_next_bits)
        self.y_cube = bdd.cube(set(self.y_bits)) if self.y_bits else bdd.true
        self.pending: list[list[Node]] = [[] for _ in range(n)]

    def copy(self, u: Node) -> Node:
        result: Node = self.cudd.copy_bdd(u, self.bdd)
        return result

    def note(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text)

    def goal_cube(self, goal: int) -> Node:
        return _goal_cube(self.bdd, self.goal_bits, goal)

    def ex(self, u: Node) -> Node:
        result: Node = self.bdd.apply("\\E", self.y_cube, u)
        return result

    # --- rules 1-3, one goal ------------------------------------------------------------

    def first(self, moves: Node, targets: Sequence[Node]) -> Node:
        """``MoveChooser._first``: per (state, input) the moves into the first target that
        has any, all moves where none has."""
        false = self.bdd.false
        remaining = moves
        chosen: list[Node] = []
        for target in targets:
            step = remaining & target
            if step == false:
                continue
            chosen.append(step)
            remaining = remaining & ~self.ex(step)
            if remaining == false:
                break
        chosen.append(remaining)
        result: Node = _or_all(self.bdd, chosen)
        return result

    def rules_1_to_3(self, goal: int) -> Node:
        """Rules 1-3 for ``goal``, tagged with the counter value ``goal``, except for the
        moves of the states whose look-ahead stopped: those wait in ``pending`` (see
        :meth:`look_ahead`); :meth:`stopped` chooses among them."""
        sc = self.sc
        tag = self.goal_cube(goal)
        moves = self.moves[goal]
        if moves == self.bdd.false:
            return moves
        step_goal = sc.goal_has_next[goal]
        if step_goal:
            moves = self.first(
                moves, [self.goals[goal] & self.winning_next, *self.rings_next[goal]]
            )
        else:
            moves = self.first(moves, self.rings_next[goal])
        if self.env_mentions_outputs:
            has = self.ex(moves & self.env_safety)
            moves = moves & (self.env_safety | ~has)
        if not step_goal:
            moves = self.look_ahead(moves, goal, tag)
        result: Node = tag & moves
        return result

    def look_ahead(self, moves: Node, goal: int, tag: Node) -> Node:
        """``MoveChooser._look_ahead`` without the lowest-ring choice of the states that
        stop looking ahead at goal g: their moves (tagged with the counter value) are
        added to ``pending[g]``, to be chosen among for all counter values at once.
        ``live`` is the moves restricted to ``active`` (the states still looking ahead);
        the moves outside it are final."""
        false = self.bdd.false
        goal_next = self.goal_next[goal]
        assert goal_next is not None
        live = moves & goal_next
        if live == false:
            return moves
        active = self.ex(live)
        pieces = [moves & ~active]
        g = goal
        for _ in range(self.n - 1):
            g = (g + 1) % self.n
            target = self.goal_next[g]
            if target is None:  # a step goal ends the look-ahead
                break
            both = live & target
            if both == live:
                continue
            reached = self.ex(both)
            stop = active & ~reached
            if stop != false:
                self.pending[g].append(tag & live & stop)
            live = both
            active = reached
            if active == false:
                break
        pieces.append(live)
        result: Node = _or_all(self.bdd, pieces)
        return result

    def stopped(self) -> list[Node]:
        """The pending moves of every goal g, each in goal g's lowest ring."""
        out: list[Node] = []
        for g, pools in enumerate(self.pending):
            if pools:
                out.append(self.first(_or_all(self.bdd, pools), self.rings_next[g]))
        return out

    # --- rule 4, every goal at once --------------------------------------------------

    def keep_then_smallest(self, moves: Node) -> dict[str, Node]:
        """Per next output bit the function of its chosen value (see the module
        docstring); ``moves`` ends as its domain."""
        bdd = self.bdd
        ctx = self.sc.context
        functions: dict[str, Node] = {}
        for var in self.sc.spec.outputs:
            same = self.same[var.name]
            has = self.ex(moves & same)
            if has != bdd.false:
                moves = moves & (same | ~has)
            for bit in ctx.encoding(var.name).next_bits:
                low = bdd.let({bit: False}, moves)
                high = bdd.let({bit: True}, moves)
                value = ~self.ex(low)
                functions[bit] = value
                moves = bdd.ite(value, high, low)
        return functions


def _advance(
    bdd: Any, holds: Sequence[Node | None], prefix: Node, start: int, parts: dict[int, Node]
) -> None:
    """Add to ``parts[h]`` the part of ``prefix`` in which the counter, passing from
    ``start`` every goal over current values that holds (``holds[g]``; ``None`` for a
    step goal, which stops it), stops at h: :meth:`SymbolicController.advance` for all
    states at once."""
    n = len(holds)
    g = start
    for _ in range(n):
        holds_g = holds[g]
        if holds_g is None:
            break
        stop = prefix & ~holds_g
        if stop != bdd.false:
            parts[g] = parts.get(g, bdd.false) | stop
        prefix = prefix & holds_g
        if prefix == bdd.false:
            return
        g = (g + 1) % n
    # stopped by a step goal, or every goal holds: back at start after a full turn
    parts[g] = parts.get(g, bdd.false) | prefix


def _bits_of(bdd: Any, parts: dict[int, Node], width: int) -> tuple[Node, ...]:
    """Per bit (least significant first) the union of the parts whose value has it."""
    return tuple(
        _or_all(bdd, [u for h, u in sorted(parts.items()) if (h >> k) & 1]) for k in range(width)
    )


def chosen_functions(
    controller: SymbolicController, progress: Progress | None = None
) -> ChosenFunctions:
    """The step functions of ``controller`` (see the module docstring)."""
    sc = controller
    n = len(sc.goals)
    if n == 0:
        raise CodegenError("the controller has no goals")
    ctx = sc.context
    cudd = load_cudd()
    chooser = _Chooser(sc, progress)
    bdd = chooser.bdd
    width = len(chooser.goal_bits)
    # rules 1-3 per goal, combined over the counter
    relations: list[Node] = []
    domains: list[Node] = []
    for j in range(n):
        chooser.note(f"codegen: choosing moves for goal {j + 1} of {n}")
        relations.append(chooser.rules_1_to_3(j))
        domains.append(chooser.goal_cube(j) & chooser.ex(chooser.moves[j]))
    relations.extend(chooser.stopped())
    moves = _or_all(bdd, relations)
    defined = _or_all(bdd, domains)
    relations.clear()
    chooser.note("codegen: keep, then smallest outputs")
    outputs = chooser.keep_then_smallest(moves)
    del moves
    # the chosen moves as one relation, to read off what holds after the step
    levels: dict[str, int] = bdd.var_levels
    chosen = defined
    for bit in sorted(outputs, key=levels.__getitem__, reverse=True):
        chosen = chosen & bdd.var(bit).equiv(outputs[bit])
    chooser.note("codegen: the goal counter")
    holds: list[Node | None] = []
    for j in range(n):
        goal_next = chooser.goal_next[j]
        holds.append(
            None if goal_next is None else cudd.and_exists(chosen, goal_next, chooser.y_bits)
        )
    parts: dict[int, Node] = {}
    for j in range(n):
        here = chooser.goal_cube(j) & defined
        if sc.goal_has_next[j]:
            passed = cudd.and_exists(chosen, chooser.goals[j], chooser.y_bits) & here
            _advance(bdd, holds, passed, (j + 1) % n, parts)
            _advance(bdd, holds, here & ~passed, j, parts)
        else:
            _advance(bdd, holds, here, j, parts)
    counter = _bits_of(bdd, parts, width)
    del chosen
    # the initial choice (SymbolicController.initial_state: the smallest outputs)
    previous = ctx.set_dynamic_reordering(False)
    try:
        initial = sc.initial & ctx.ranges([v.name for v in sc.spec.outputs])
        smallest = chooser.copy(sc.chooser.smallest_outputs(initial))
        init_defined = chooser.copy(ctx.exist_cube(ctx.cube(ctx.sys_bits), initial))
        defaults = ctx.pick(sc.initial, [v.name for v in sc.spec.inputs])
        winning = chooser.copy(sc.winning)
    finally:
        ctx.set_dynamic_reordering(previous)
    if defaults is None:
        raise CodegenError("the controller has no initial state")
    sys_cube = bdd.cube(set(ctx.sys_bits)) if ctx.sys_bits else bdd.true

    def initially(u: Node) -> Node:
        result: Node = bdd.apply("\\E", sys_cube, smallest & u)
        return result

    init_outputs = {bit: initially(bdd.var(bit)) for bit in ctx.sys_bits}
    init_holds = [None if sc.goal_has_next[j] else initially(chooser.goals[j]) for j in range(n)]
    init_parts: dict[int, Node] = {}
    _advance(bdd, init_holds, init_defined, 0, init_parts)
    init_counter = _bits_of(bdd, init_parts, width)
    return ChosenFunctions(
        bdd=bdd,
        goal_bits=chooser.goal_bits,
        defined=defined,
        outputs=outputs,
        counter=counter,
        winning=winning,
        init_defined=init_defined,
        init_outputs=init_outputs,
        init_counter=init_counter,
        default_inputs=defaults,
    )


# --- the exported table -----------------------------------------------------------------


@dataclass(frozen=True)
class SymbolicTable:
    """The node table of the step functions, over the bit vector (current valuation of
    every variable, goal counter, next inputs); each value encoded as ``value - low``,
    least significant bit first. Node 0 is false, node 1 true."""

    bit_count: int
    current: tuple[BitField, ...]  # every variable, spec order
    goal: BitField
    next_inputs: tuple[BitField, ...]  # the inputs, input order
    var: tuple[int, ...]  # per node: bit index (terminals: bit_count)
    low: tuple[int, ...]
    high: tuple[int, ...]
    defined: int
    outputs: tuple[tuple[int, ...], ...]  # per output (output order): roots, LSB first
    goal_roots: tuple[int, ...]
    goal_count: int
    winning: int  # over the current valuation
    init_defined: int  # over the current inputs' bits
    init_outputs: tuple[tuple[int, ...], ...]  # over the current inputs' bits
    init_goal_roots: tuple[int, ...]
    default_inputs: tuple[int, ...]  # per input, input order

    @property
    def node_count(self) -> int:
        return len(self.var)

    def evaluate(self, root: int, bits: Sequence[int]) -> int:
        node = root
        for _ in range(self.bit_count + 1):
            if node <= 1:
                break
            node = self.high[node] if bits[self.var[node]] else self.low[node]
        return node


def _layout(
    sc: SymbolicController,
) -> tuple[tuple[BitField, ...], BitField, tuple[BitField, ...], dict[str, int], int]:
    """The bit fields and the index of every BDD bit name in the bit vector."""
    ctx = sc.context
    spec = sc.spec
    offset = 0
    current: list[BitField] = []
    index: dict[str, int] = {}
    for position, var in enumerate(spec.variables):
        enc = ctx.encoding(var.name)
        field = BitField(position, offset, enc.width, var.low)
        current.append(field)
        for i, bit in enumerate(enc.bits):  # most significant first
            index[bit] = offset + enc.width - 1 - i
        offset += enc.width
    n = len(sc.goals)
    goal = BitField(-1, offset, _width(n), 0)
    for k in range(goal.width):
        index[GOAL_BIT.format(k)] = offset + k
    offset += goal.width
    next_inputs: list[BitField] = []
    for position, var in enumerate(spec.variables):
        if var.owner != "env":
            continue
        enc = ctx.encoding(var.name)
        next_inputs.append(BitField(position, offset, enc.width, var.low))
        for i, bit in enumerate(enc.next_bits):
            index[bit] = offset + enc.width - 1 - i
        offset += enc.width
    return tuple(current), goal, tuple(next_inputs), index, offset


def build_symbolic_table(
    controller: SymbolicController, progress: Progress | None = None
) -> SymbolicTable:
    """Build, simplify, export and check the step functions of ``controller``."""
    cudd = load_cudd()
    sc = controller
    ctx = sc.context
    spec = sc.spec
    functions = chosen_functions(sc, progress)
    current, goal_field, next_inputs, index, bit_count = _layout(sc)
    src = functions.bdd
    defined = functions.defined

    def simplify(u: Node, care: Node) -> Node:
        simpler: Node = cudd.restrict(u, care)
        return simpler if len(simpler) < len(u) else u

    roots: list[Node] = [defined]
    for var in spec.outputs:
        for bit in reversed(ctx.encoding(var.name).next_bits):  # least significant first
            roots.append(simplify(functions.outputs[bit], defined))
    roots.extend(simplify(u, defined) for u in functions.counter)
    roots.append(functions.winning)
    init_care = functions.init_defined
    roots.append(init_care)
    for var in spec.outputs:
        for bit in reversed(ctx.encoding(var.name).bits):
            roots.append(simplify(functions.init_outputs[bit], init_care))
    roots.extend(simplify(u, init_care) for u in functions.init_counter)
    # a fresh manager with just the bits used, sifted
    if progress is not None:
        progress("codegen: reordering the functions")
    support: set[str] = set()
    for u in roots:
        support |= src.support(u)
    bdd = new_manager()
    bdd.configure(reordering=False)
    levels = src.var_levels
    for name in sorted(support, key=levels.__getitem__):
        bdd.declare(name)
    copied = [cudd.copy_bdd(u, bdd) for u in roots]
    if support:
        cudd.reorder(bdd)
    table = _export(bdd, copied, index, bit_count)
    var_of, low_of, high_of, refs = table
    _check_export(bdd, copied, refs, var_of, low_of, high_of, index, bit_count)
    cursor = 1
    output_roots: list[tuple[int, ...]] = []
    for var in spec.outputs:
        width = ctx.encoding(var.name).width
        output_roots.append(tuple(refs[cursor : cursor + width]))
        cursor += width
    goal_roots = tuple(refs[cursor : cursor + goal_field.width])
    cursor += goal_field.width
    winning = refs[cursor]
    init_defined = refs[cursor + 1]
    cursor += 2
    init_roots: list[tuple[int, ...]] = []
    for var in spec.outputs:
        width = ctx.encoding(var.name).width
        init_roots.append(tuple(refs[cursor : cursor + width]))
        cursor += width
    init_goal = tuple(refs[cursor : cursor + goal_field.width])
    defaults = tuple(functions.default_inputs[v.name] for v in spec.inputs)
    return SymbolicTable(
        bit_count=bit_count,
        current=current,
        goal=goal_field,
        next_inputs=next_inputs,
        var=tuple(var_of),
        low=tuple(low_of),
        high=tuple(high_of),
        defined=refs[0],
        outputs=tuple(output_roots),
        goal_roots=goal_roots,
        goal_count=len(sc.goals),
        winning=winning,
        init_defined=init_defined,
        init_outputs=tuple(init_roots),
        init_goal_roots=init_goal,
        default_inputs=defaults,
    )


def _export(
    bdd: Any, roots: list[Any], index: dict[str, int], bit_count: int
) -> tuple[list[int], list[int], list[int], list[int]]:
    """Nodes (bit, low, high) without complement edges, children first, in a
    deterministic order (depth first from the roots in order, low before high)."""
    true_key = int(bdd.true)
    false_key = int(bdd.false)
    number: dict[int, int] = {false_key: 0, true_key: 1}
    var_of = [bit_count, bit_count]
    low_of = [0, 1]
    high_of = [0, 1]
    for root in roots:
        stack: list[Any] = [root]
        while stack:
            u = stack[-1]
            key = int(u)
            if key in number:
                stack.pop()
                continue
            low, high = u.low, u.high
            if u.negated:
                low, high = ~low, ~high
            missing = [w for w in (high, low) if int(w) not in number]
            if missing:
                stack.extend(missing)
                continue
            stack.pop()
            number[key] = len(var_of)
            var_of.append(index[u.var])
            low_of.append(number[int(low)])
            high_of.append(number[int(high)])
    return var_of, low_of, high_of, [number[int(u)] for u in roots]


def _check_export(
    bdd: Any,
    roots: list[Any],
    refs: list[int],
    var_of: list[int],
    low_of: list[int],
    high_of: list[int],
    index: dict[str, int],
    bit_count: int,
) -> None:
    """Read the table back into BDDs: every root must be the function it came from."""
    name_of = {k: name for name, k in index.items()}
    back: list[Any] = [bdd.false, bdd.true]
    for k in range(2, len(var_of)):
        back.append(bdd.ite(bdd.var(name_of[var_of[k]]), back[high_of[k]], back[low_of[k]]))
    for root, ref in zip(roots, refs, strict=True):
        if back[ref] != root:
            raise CodegenError("internal error: the exported BDD table differs from the BDDs")
    del bit_count
