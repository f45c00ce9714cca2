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

from playcall.codegen.exprs import CodegenError
from playcall.codegen.nodes import NodeTable, StepBits, export_nodes
from playcall.controller.symbolic import SymbolicController
from playcall.spec.bits import BitLayout, bit_name, width_for
from playcall.symbolic.backend import Node, load_cudd, new_manager, union

__all__ = ["ChosenFunctions", "SymbolicTable", "build_symbolic_table", "chosen_functions"]

GOAL = "#goal"  # the counter's bits #goal@k in the private manager (no spec bit has '#')

Progress = Callable[[str], None]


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
        self.goal_bits = tuple(bit_name(GOAL, k) for k in reversed(range(width_for(n))))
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
        result: Node = union(self.bdd.false, chosen)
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
        result: Node = union(self.bdd.false, pieces)
        return result

    def stopped(self) -> list[Node]:
        """The pending moves of every goal g, each in goal g's lowest ring."""
        out: list[Node] = []
        for g, pools in enumerate(self.pending):
            if pools:
                out.append(self.first(union(self.bdd.false, pools), self.rings_next[g]))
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
        union(bdd.false, [u for h, u in sorted(parts.items()) if (h >> k) & 1])
        for k in range(width)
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
    moves = union(bdd.false, relations)
    defined = union(bdd.false, domains)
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
class SymbolicTable(NodeTable):
    """The node table of the step functions (:class:`~playcall.codegen.nodes.NodeTable`)
    with W and the initial choice."""

    winning: int  # over the current valuation
    init_defined: int  # over the current inputs' bits
    init_outputs: tuple[tuple[int, ...], ...]  # over the current inputs' bits
    init_goal_roots: tuple[int, ...]
    default_inputs: tuple[int, ...]  # per input, input order


def _bit_index(sc: SymbolicController, step: StepBits) -> dict[str, int]:
    """The index in the step's bit vector of every BDD bit name: the context's bits of
    the current valuation and of the next inputs, and the counter's bits."""
    ctx = sc.context
    index: dict[str, int] = {}
    for field, var in zip(step.current, sc.spec.variables, strict=True):
        for k, bit in enumerate(reversed(ctx.encoding(var.name).bits)):  # LSB first
            index[bit] = field.offset + k
    for k in range(step.goal.width):
        index[bit_name(GOAL, k)] = step.goal.offset + k
    for field, var in zip(step.next_inputs, sc.spec.inputs, strict=True):
        for k, bit in enumerate(reversed(ctx.encoding(var.name).next_bits)):
            index[bit] = field.offset + k
    return index


def build_symbolic_table(
    controller: SymbolicController, progress: Progress | None = None
) -> SymbolicTable:
    """Build, simplify, export and check the step functions of ``controller``."""
    cudd = load_cudd()
    sc = controller
    ctx = sc.context
    spec = sc.spec
    functions = chosen_functions(sc, progress)
    layout = BitLayout.of(spec)
    step = StepBits.of(layout, len(sc.goals))
    index = _bit_index(sc, step)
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
    var_of, low_of, high_of, refs = export_nodes(
        bdd, copied, index.__getitem__, step.bit_count, low_first=True
    )
    _check_export(bdd, copied, refs, var_of, low_of, high_of, index)
    rest = iter(refs[1:])  # in the order of roots

    def take(count: int) -> tuple[int, ...]:
        return tuple(next(rest) for _ in range(count))

    widths = [b.width for b in layout.outputs]
    output_roots = [take(width) for width in widths]
    goal_roots = take(step.goal.width)
    winning, init_defined = take(2)
    init_roots = [take(width) for width in widths]
    init_goal = take(step.goal.width)
    defaults = tuple(functions.default_inputs[v.name] for v in spec.inputs)
    return SymbolicTable(
        bit_count=step.bit_count,
        current=step.current,
        goal=step.goal,
        next_inputs=step.next_inputs,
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


def _check_export(
    bdd: Any,
    roots: list[Any],
    refs: list[int],
    var_of: list[int],
    low_of: list[int],
    high_of: list[int],
    index: dict[str, int],
) -> None:
    """Read the table back into BDDs: every root must be the function it came from."""
    name_of = {k: name for name, k in index.items()}
    back: list[Any] = [bdd.false, bdd.true]
    for k in range(2, len(var_of)):
        back.append(bdd.ite(bdd.var(name_of[var_of[k]]), back[high_of[k]], back[low_of[k]]))
    for root, ref in zip(roots, refs, strict=True):
        if back[ref] != root:
            raise CodegenError("internal error: the exported BDD table differs from the BDDs")
