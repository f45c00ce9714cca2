"""The symbolic context: a CUDD manager with the bits of a specification's variables.

Encoding
--------
* A ``bool`` variable ``p`` is one BDD variable ``p`` with the primed copy ``p'`` for its
  value in the next step.
* An ``int`` or ``enum`` variable ``v`` with domain ``[low, high]`` (size
  ``n = high - low + 1``) is ``w = ceil(log2 n)`` bits ``v@k`` (``k`` the bit's weight
  ``2**k``) holding the unsigned *offset* ``value - low``; the primed copies are ``v@k'``.
  Widths and names are the spec's :class:`~playcall.spec.bits.BitLayout`
  (``SymbolicContext.layout``), shared with the exporters and the code generator.
  A playbook's region is therefore one integer of ``ceil(log2 K)`` bits, not K booleans.
  A variable with a single value has no bits. Bit patterns with ``offset >= n`` are out of
  range; :meth:`SymbolicContext.range_constraint` states that they are not taken (the game
  builder adds it to the owner's initial condition and, over next values, to the owner's
  safety, as slugs does for its integer variables).

Variable order
--------------
Bits are declared variable by variable (in the spec's order by default, see
:class:`ContextOptions`), most significant bit first, each bit immediately followed by its
primed copy: ``x@1, x@1', x@0, x@0', y, y', ...``. Interleaving current and next copies
keeps the BDDs of transition relations (``x' = x``, ``x' <= x + 1``) linear in the number
of bits.

Grouping and reordering
-----------------------
``dd.cudd`` does expose CUDD's variable groups (``BDD.group``, a wrapper of
``Cudd_MakeTreeNode``), and its dynamic reordering method is group sifting
(``CUDD_REORDER_GROUP_SIFT``). With ``ContextOptions.group_primed`` (default) every bit is
grouped with its primed copy, so reordering moves the pair as a block and never separates
``x@k`` from ``x@k'`` (renaming between current and next values stays cheap and
transition relations stay small). The reordering policy (:data:`Reordering`) decides when
CUDD may reorder; see :meth:`SymbolicContext.enter_fixpoint_phase`.
``ContextOptions.aggregation`` decides whether group sifting may also fuse neighbouring
variables into new groups (:data:`~playcall.symbolic.backend.Aggregation`); by default
CUDD's own setting is kept, which does (see :data:`AGGREGATION`).

Why one module of this size: the encoding, the reordering policy and the valuation ↔ BDD
conversions all work on one CUDD manager and its cached maps.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeAlias

from playcall.spec.bits import BitLayout
from playcall.spec.model import Variable
from playcall.symbolic.backend import (
    Aggregation,
    Node,
    load_cudd,
    manager_statistics,
    new_manager,
    set_aggregation,
)

__all__ = [
    "ContextOptions",
    "Reordering",
    "SymbolicContext",
    "VarEncoding",
    "VariableOrder",
]

Reordering: TypeAlias = Literal["off", "adaptive", "compile", "sift", "dynamic"]
"""When CUDD may reorder variables (dynamic reordering is CUDD's group sifting).

* ``"dynamic"`` (default): dynamic reordering always on, while formulas are translated and
  during the fixpoints.
* ``"off"``: never; the declared order is kept.
* ``"adaptive"``: no reordering until the manager's peak of live nodes exceeds
  ``ContextOptions.adaptive_nodes``; then dynamic reordering is switched on.
* ``"compile"``: dynamic reordering while formulas are translated, off in the fixpoint.
* ``"sift"``: like ``"compile"``, plus one explicit sifting pass before the fixpoint.

Measured (2 CPUs, dd 0.6.0; seconds for realizability with the interleaved order):

=================  =======  ========  =======  =========  =====
spec               dynamic  compile   sift     adaptive   off
=================  =======  ========  =======  =========  =====
arbiter 8          0.03     0.12      0.03     12         11
arbiter 32         1.2      0.65      0.74     > 60       > 60
genbuf 12          0.9      0.7       0.7      > 60       > 60
amba 3             1.3      15        23       39         39
amba 4             1.1      26        22       10         > 60
grid 4 vehicles    6.1      3.8       4.0      1.8        1.8
grid 3 vehicles    1.3      1.4       1.2      0.4        0.4
=================  =======  ========  =======  =========  =====

No static policy is safe: a declared order that separates related variables (the
arbiter's requests from their grants) makes the relations exponentially larger, and
sifting during translation finds orders good for the relations but bad for the
fixpoint's sets (AMBA). Dynamic reordering is never far from the best, so it is the
default; ``"off"`` with a good declared order is fastest where it works.
"""

VariableOrder: TypeAlias = Literal["spec", "inputs_first", "outputs_first", "interleaved"]
"""The declared order of the variables' bits.

* ``"spec"``: variable by variable in the spec's order;
* ``"inputs_first"`` / ``"outputs_first"``: environment (system) variables first;
* ``"interleaved"``: booleans first (spec order), then the bits of all integer and enum
  variables interleaved by significance (all most significant bits, then the next ...,
  aligned at the least significant bit), which keeps comparisons between integer
  variables (``loc1' != loc2``) linear.
"""


MAX_GROWTH = 1.1
"""How far sifting may let the BDDs grow while it moves a variable group (CUDD's
``Cudd_SetMaxGrowth``; CUDD's default is 1.2). 1.1 makes each dynamic reordering cheaper
and its result no worse on the benchmark families (2 CPUs, dd 0.6.0, realizability in
seconds, median of 3, CUDD's 1.2 → 1.1): arbiter 16 0.080 → 0.067, arbiter 32 0.64 →
0.52, GenBuf 8 0.20 → 0.18, GenBuf 12 0.55 → 0.18, GenBuf 16 0.29 → 0.23, AMBA 3 0.69 →
0.52, AMBA 4 0.62 → 0.66, grid 16×16/32 0.30 → 0.29. Tighter bounds (1.05, 1.02) are
faster still on the arbiters and GenBuf but up to 8× slower on AMBA; limiting the swaps
or the variables sifted per reordering was slower on GenBuf 16 and AMBA."""


AGGREGATION: Aggregation | None = None
"""The default of ``ContextOptions.aggregation``: ``None``, CUDD's own setting, which is
``"symmetry"`` (no call into CUDD is made).

The order that sifting reaches while the transition relation is built decides most of the
fixpoint's cost, and aggregation changes that order. Realizability in seconds, 2 CPUs,
dd 0.6.0, library call, medians of 3 to 5, both settings run in turn (2026-12-25, a slow
day of the machine, so only the ratios carry over):

=============  ============  ==========  =======
spec           ``symmetry``  ``none``    ratio
=============  ============  ==========  =======
genbuf 8       0.64          0.22        0.35
genbuf 12      0.60          0.39        0.64
genbuf 16      1.07          1.50        1.41
arbiter 16     0.25          0.27        1.09
arbiter 32     2.13          2.21        1.04
amba 2         0.45          0.39        0.87
amba 3         1.92          2.49        1.30
amba 4         1.78          3.64        2.04
grid 10x10/32  0.61          0.61        1.00
grid 16x16/32  1.30          1.21        0.93
=============  ============  ==========  =======

The playbook rows do not move. ``"none"`` is how slugs reorders, and it makes GenBuf 8
2.9× faster, but AMBA 4's whole ``playcall check`` takes 2.2× as long with it (the
strategy and its verification run in the order the fixpoint left), so the default stays
CUDD's. Use ``ContextOptions(aggregation="none")`` for specs like GenBuf 8."""


@dataclass(frozen=True, slots=True)
class ContextOptions:
    """How the context lays out and manages its BDD variables."""

    reordering: Reordering = "dynamic"
    group_primed: bool = True
    variable_order: VariableOrder = "interleaved"
    adaptive_nodes: int = 500_000  # peak live nodes that switch "adaptive" reordering on
    memory_bytes: int | None = None  # CUDD's memory limit (dd's default: 1 GiB)
    max_growth: float | None = MAX_GROWTH  # sifting's growth bound (None: CUDD's 1.2)
    cache_slots: int | None = None  # initial computed-table size (CUDD's default if None)
    aggregation: Aggregation | None = AGGREGATION  # sifting's fusing (None: CUDD's own)


@dataclass(frozen=True, slots=True)
class VarEncoding:
    """How one spec variable is represented: bit names, most significant first."""

    variable: Variable
    position: int  # index in the spec's variables
    bits: tuple[str, ...]
    next_bits: tuple[str, ...]

    @property
    def name(self) -> str:
        return self.variable.name

    @property
    def width(self) -> int:
        return len(self.bits)

    @property
    def low(self) -> int:
        return self.variable.low

    @property
    def size(self) -> int:
        return self.variable.domain_size

    def offset_bits(self, offset: int) -> tuple[bool, ...]:
        """The bit values (most significant first) of ``offset``."""
        w = len(self.bits)
        return tuple(bool((offset >> (w - 1 - k)) & 1) for k in range(w))


SMALL_BITS = 64
"""A specification with at most this many state bits (inputs and outputs, current values
only) gets a small CUDD manager unless its options say otherwise: :data:`SMALL_MEMORY_BYTES`
as CUDD's memory estimate and :data:`SMALL_CACHE_SLOTS` computed-table entries to start
with (CUDD grows the table when it is hit often). dd's defaults (1 GiB, a large table)
take about 6 ms to set up and 1-6 ms to free, which is most of the solve time of a small
playbook and is paid again by every check an unrealizable core makes. Larger
specifications keep dd's defaults."""
SMALL_MEMORY_BYTES = 64 * 2**20
SMALL_CACHE_SLOTS = 2**12


class SymbolicContext:
    """A CUDD manager holding the current and next bits of a list of variables, with
    cached renaming maps, cubes and literals, and valuation ↔ BDD conversions.

    Valuations are ``dict[str, int]``: booleans 0/1, enums the value's index, integers the
    value itself.
    """

    def __init__(
        self,
        variables: Sequence[Variable],
        options: ContextOptions | None = None,
        *,
        levels: Sequence[str] | None = None,
    ) -> None:
        """``levels``: declare the bits in this order (every current and next bit, top
        first, each next bit right below its current bit), e.g. the order a controller
        file was written with, instead of ``options.variable_order``."""
        self.options = options if options is not None else ContextOptions()
        self._cudd = load_cudd()
        self.variables: tuple[Variable, ...] = tuple(variables)
        self.layout = BitLayout.of_variables(self.variables)
        memory, cache = self.options.memory_bytes, self.options.cache_slots
        if memory is None and cache is None and self.layout.state_bits <= SMALL_BITS:
            memory, cache = SMALL_MEMORY_BYTES, SMALL_CACHE_SLOTS
        self.bdd: Any = new_manager(memory, cache)
        self.bdd.configure(reordering=False)
        if self.options.aggregation is not None:
            set_aggregation(self.bdd, self.options.aggregation)
        if self.options.max_growth is not None:
            self.bdd.configure(max_growth=self.options.max_growth)
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names):
            raise ValueError("duplicate variable names")
        self._enc: dict[str, VarEncoding] = {}
        for placed in self.layout:
            bits = placed.msb_first
            self._enc[placed.name] = VarEncoding(
                placed.variable, placed.position, bits, tuple(b + "'" for b in bits)
            )
        if levels is None:
            for bit, nbit in self._declaration_order():
                self.bdd.declare(bit, nbit)
                if self.options.group_primed:
                    self.bdd.group({bit: 2})
        else:
            self._declare_in_order(levels)
        self.true: Node = self.bdd.true
        self.false: Node = self.bdd.false

        def collect(owner: str | None, nxt: bool) -> tuple[str, ...]:
            out: list[str] = []
            for var in self.variables:
                if owner is None or var.owner == owner:
                    enc = self._enc[var.name]
                    out.extend(enc.next_bits if nxt else enc.bits)
            return tuple(out)

        self.env_bits = collect("env", False)
        self.sys_bits = collect("sys", False)
        self.env_next_bits = collect("env", True)
        self.sys_next_bits = collect("sys", True)
        self.current_bits = collect(None, False)
        self.next_bits = collect(None, True)
        self._prime_map: dict[str, Node] = {
            b: self.bdd.var(nb) for b, nb in zip(self.current_bits, self.next_bits, strict=True)
        }
        self._unprime_map: dict[str, Node] = {
            nb: self.bdd.var(b) for b, nb in zip(self.current_bits, self.next_bits, strict=True)
        }
        self._literals: dict[tuple[str, bool], Node] = {}
        for bit in (*self.current_bits, *self.next_bits):
            node = self.bdd.var(bit)
            self._literals[(bit, True)] = node
            self._literals[(bit, False)] = ~node
        self._cubes: dict[frozenset[str], Node] = {}
        self._value_cubes: dict[tuple[str, int, bool], Node] = {}
        self._ranges: dict[tuple[str, bool], Node] = {}
        self.reorder_seconds = 0.0
        self._adaptive_on = False
        self._adaptive_checked = time.perf_counter()
        self._apply_compile_reordering()

    # --- layout -----------------------------------------------------------------

    def _declaration_order(self) -> list[tuple[str, str]]:
        encs = [self._enc[v.name] for v in self.variables]
        order = self.options.variable_order
        if order == "inputs_first":
            encs.sort(key=lambda e: (e.variable.owner != "env", e.position))
        elif order == "outputs_first":
            encs.sort(key=lambda e: (e.variable.owner != "sys", e.position))
        elif order == "interleaved":
            pairs = [
                (e.bits[0], e.next_bits[0]) for e in encs if e.variable.kind == "bool"
            ]
            ints = [e for e in encs if e.variable.kind != "bool"]
            top = max((e.width for e in ints), default=0)
            for k in reversed(range(top)):  # bit weight 2**k
                for e in ints:
                    if k < e.width:
                        i = e.width - 1 - k
                        pairs.append((e.bits[i], e.next_bits[i]))
            return pairs
        return [p for e in encs for p in zip(e.bits, e.next_bits, strict=True)]

    def _declare_in_order(self, levels: Sequence[str]) -> None:
        expected = {b for e in self._enc.values() for b in (*e.bits, *e.next_bits)}
        if set(levels) != expected or len(levels) != len(expected):
            raise ValueError("the bit order does not list exactly the variables' bits")
        for k in range(0, len(levels), 2):
            first, second = levels[k], levels[k + 1]
            if first.rstrip("'") != second.rstrip("'"):
                raise ValueError(f"bit {first!r} is not next to its other copy")
        for bit in levels:
            self.bdd.declare(bit)
        if self.options.group_primed:
            for k in range(0, len(levels), 2):
                self.bdd.group({levels[k]: 2})

    def encoding(self, name: str) -> VarEncoding:
        return self._enc[name]

    def has_variable(self, name: str) -> bool:
        return name in self._enc

    @property
    def encodings(self) -> tuple[VarEncoding, ...]:
        return tuple(self._enc[v.name] for v in self.variables)

    def bits_of(self, names: Iterable[str], *, next: bool = False) -> tuple[str, ...]:
        out: list[str] = []
        for name in names:
            enc = self._enc[name]
            out.extend(enc.next_bits if next else enc.bits)
        return tuple(out)

    # --- reordering policy ------------------------------------------------------

    def _apply_compile_reordering(self) -> None:
        policy = self.options.reordering
        self.bdd.configure(reordering=policy in ("compile", "sift", "dynamic"))

    def set_dynamic_reordering(self, enabled: bool) -> bool:
        """Enable or disable CUDD's dynamic reordering; returns the previous setting."""
        previous: bool = self.bdd.configure(reordering=enabled)["reordering"]
        return previous

    def enter_fixpoint_phase(self) -> None:
        """Switch from the compile phase to the fixpoint phase of the reordering policy:
        ``"compile"`` disables dynamic reordering, ``"sift"`` runs one group-sifting pass
        and then disables it, ``"dynamic"`` keeps it, ``"off"`` and ``"adaptive"`` keep it
        off (see :meth:`check_adaptive_reordering`)."""
        policy = self.options.reordering
        if policy == "sift":
            start = time.perf_counter()
            self.bdd.configure(reordering=False)
            self.bdd.reorder()
            self.reorder_seconds += time.perf_counter() - start
        self.bdd.configure(reordering=policy == "dynamic")

    def check_adaptive_reordering(self) -> bool:
        """Under the ``"adaptive"`` policy, switch dynamic reordering on once the peak of
        live nodes exceeded ``adaptive_nodes`` (checked at most every 0.5 s: reading CUDD's
        statistics scans the unique table). Returns whether it is on."""
        if self.options.reordering != "adaptive" or self._adaptive_on:
            return self._adaptive_on
        now = time.perf_counter()
        if now - self._adaptive_checked < 0.5:
            return False
        self._adaptive_checked = now
        if int(self.statistics()["peak_live_nodes"]) > self.options.adaptive_nodes:
            self.bdd.configure(reordering=True)
            self._adaptive_on = True
        return self._adaptive_on

    # --- basic operations --------------------------------------------------------

    def var(self, bit: str) -> Node:
        return self._literals[(bit, True)]

    def literal(self, bit: str, value: bool) -> Node:
        return self._literals[(bit, value)]

    def cube(self, bits: Iterable[str]) -> Node:
        """The positive cube (conjunction) of ``bits``, cached; used for quantification."""
        key = frozenset(bits)
        node = self._cubes.get(key)
        if node is None:
            node = self.bdd.cube(set(key)) if key else self.true
            self._cubes[key] = node
        return node

    @property
    def env_cube(self) -> Node:
        """The cube of the current environment bits (for quantification)."""
        return self.cube(self.env_bits)

    @property
    def sys_cube(self) -> Node:
        return self.cube(self.sys_bits)

    @property
    def env_next_cube(self) -> Node:
        return self.cube(self.env_next_bits)

    @property
    def sys_next_cube(self) -> Node:
        return self.cube(self.sys_next_bits)

    def exist_cube(self, cube: Node, u: Node) -> Node:
        """∃ (the variables of the positive cube ``cube``) . u"""
        result: Node = self.bdd.apply("\\E", cube, u)
        return result

    def forall_cube(self, cube: Node, u: Node) -> Node:
        """∀ (the variables of the positive cube ``cube``) . u"""
        result: Node = self.bdd.apply("\\A", cube, u)
        return result

    def prime(self, u: Node) -> Node:
        """Rename every current bit of ``u`` to its next copy (``u`` must not mention next
        bits)."""
        if not self._prime_map:
            return u
        result: Node = self.bdd.let(self._prime_map, u)
        return result

    def unprime(self, u: Node) -> Node:
        """Rename every next bit of ``u`` to its current copy (``u`` must not mention
        current bits)."""
        if not self._unprime_map:
            return u
        result: Node = self.bdd.let(self._unprime_map, u)
        return result

    def exist(self, bits: Iterable[str], u: Node) -> Node:
        """∃ bits . u"""
        result: Node = self.bdd.apply("\\E", self.cube(bits), u)
        return result

    def forall(self, bits: Iterable[str], u: Node) -> Node:
        """∀ bits . u"""
        result: Node = self.bdd.apply("\\A", self.cube(bits), u)
        return result

    def and_exists(self, u: Node, v: Node, bits: Iterable[str]) -> Node:
        """∃ bits . u ∧ v in one CUDD pass (``Cudd_bddAndAbstract``)."""
        result: Node = self._cudd.and_exists(u, v, bits)
        return result

    def or_forall(self, u: Node, v: Node, bits: Iterable[str]) -> Node:
        """∀ bits . u ∨ v in one CUDD pass."""
        result: Node = self._cudd.or_forall(u, v, bits)
        return result

    def restrict(self, u: Node, cube: Node) -> Node:
        """The cofactor of ``u`` by the cube ``cube`` (a conjunction of literals)."""
        result: Node = self._cudd.restrict(u, cube)
        return result

    def xor(self, u: Node, v: Node) -> Node:
        result: Node = self.bdd.apply("xor", u, v)
        return result

    def ite(self, g: Node, u: Node, v: Node) -> Node:
        result: Node = self.bdd.ite(g, u, v)
        return result

    def support(self, u: Node) -> set[str]:
        result: set[str] = self.bdd.support(u)
        return result

    def conj(self, nodes: Iterable[Node]) -> Node:
        acc = self.true
        for node in nodes:
            acc = acc & node
            if acc == self.false:
                break
        return acc

    def disj(self, nodes: Iterable[Node]) -> Node:
        acc = self.false
        for node in nodes:
            acc = acc | node
            if acc == self.true:
                break
        return acc

    # --- values ------------------------------------------------------------------

    def value_cube(self, name: str, value: int, *, next: bool = False) -> Node:
        """The BDD of ``name = value`` (false if ``value`` is outside the domain)."""
        key = (name, value, next)
        node = self._value_cubes.get(key)
        if node is None:
            enc = self._enc[name]
            offset = value - enc.low
            if not 0 <= offset < enc.size:
                node = self.false
            else:
                bits = enc.next_bits if next else enc.bits
                node = self.true
                for bit, val in zip(bits, enc.offset_bits(offset), strict=True):
                    node = node & self._literals[(bit, val)]
            self._value_cubes[key] = node
        return node

    def range_constraint(self, name: str, *, next: bool = False) -> Node:
        """The BDD of ``offset(name) < domain size``: true unless the size is not a power
        of two."""
        key = (name, next)
        node = self._ranges.get(key)
        if node is None:
            enc = self._enc[name]
            bits = enc.next_bits if next else enc.bits
            node = unsigned_less_than(
                self, [self._literals[(b, True)] for b in reversed(bits)], enc.size
            )
            self._ranges[key] = node
        return node

    def ranges(self, names: Iterable[str], *, next: bool = False) -> Node:
        return self.conj(self.range_constraint(n, next=next) for n in names)

    def assignment(self, valuation: Mapping[str, int], *, next: bool = False) -> dict[str, bool]:
        """Bit values of a (partial) valuation."""
        out: dict[str, bool] = {}
        for name, value in valuation.items():
            enc = self._enc[name]
            offset = int(value) - enc.low
            if not 0 <= offset < enc.size:
                raise ValueError(
                    f"value {value} of {name} is outside its domain [{enc.low}, "
                    f"{enc.variable.high}]"
                )
            bits = enc.next_bits if next else enc.bits
            out.update(zip(bits, enc.offset_bits(offset), strict=True))
        return out

    def minterm(self, valuation: Mapping[str, int], *, next: bool = False) -> Node:
        """The cube of a (partial) valuation over current (or next) bits."""
        node = self.true
        for name, value in valuation.items():
            cube = self._value_cubes.get((name, value, next))
            if cube is None:
                enc = self._enc[name]
                if not 0 <= int(value) - enc.low < enc.size:
                    raise ValueError(
                        f"value {value} of {name} is outside its domain [{enc.low}, "
                        f"{enc.variable.high}]"
                    )
                cube = self.value_cube(name, int(value), next=next)
            node = node & cube
        return node

    def decode(
        self,
        assignment: Mapping[str, bool],
        names: Iterable[str] | None = None,
        *,
        next: bool = False,
    ) -> dict[str, int]:
        """Integer values of ``names`` (default: all variables) from bit values; missing
        bits count as 0."""
        selected = [v.name for v in self.variables] if names is None else list(names)
        out: dict[str, int] = {}
        for name in selected:
            enc = self._enc[name]
            bits = enc.next_bits if next else enc.bits
            offset = 0
            for bit in bits:
                offset = (offset << 1) | int(bool(assignment.get(bit, False)))
            out[name] = enc.low + offset
        return out

    def holds(self, u: Node, cube: Node) -> bool:
        """Whether ``u`` holds everywhere on the (minterm) cube ``cube``; for a full
        valuation cube this evaluates ``u``."""
        return (cube & ~u) == self.false

    def evaluate(
        self,
        u: Node,
        current: Mapping[str, int],
        next_values: Mapping[str, int] | None = None,
    ) -> bool:
        """Evaluate ``u`` at a valuation of current (and next) values."""
        cube = self.minterm(current)
        if next_values is not None:
            cube = cube & self.minterm(next_values, next=True)
        return self.restrict(u, cube) == self.true

    def pick(
        self,
        u: Node,
        names: Sequence[str],
        *,
        next: bool = False,
        keep: Mapping[str, int] | None = None,
    ) -> dict[str, int] | None:
        """A deterministic satisfying valuation of ``names`` (other bits are existentially
        quantified): variables are fixed one by one in the given order; a variable in
        ``keep`` keeps that value when ``u`` allows it, otherwise it takes its smallest
        allowed value. The result does not depend on the BDD variable order. ``None`` if
        ``u`` has no in-range solution."""
        u = u & self.ranges(names, next=next)
        if u == self.false:
            return None
        result: dict[str, int] = {}
        for name in names:
            enc = self._enc[name]
            if keep is not None and name in keep:
                kept = self.restrict(u, self.value_cube(name, keep[name], next=next))
                if kept != self.false:
                    u = kept
                    result[name] = keep[name]
                    continue
            offset = 0
            for bit in enc.next_bits if next else enc.bits:
                low = self.restrict(u, self._literals[(bit, False)])
                offset <<= 1
                if low != self.false:
                    u = low
                else:
                    u = self.restrict(u, self._literals[(bit, True)])
                    offset |= 1
            result[name] = enc.low + offset
        return result

    def iter_valuations(
        self, u: Node, names: Sequence[str], *, next: bool = False
    ) -> Iterator[dict[str, int]]:
        """All in-range valuations of ``names`` that extend to a solution of ``u``, in
        lexicographic order of the value tuples (in ``names`` order)."""
        bits = list(self.bits_of(names, next=next))
        others = set(self.current_bits) | set(self.next_bits)
        others.difference_update(bits)
        u = u & self.ranges(names, next=next)
        if others:
            u = self.exist(others, u)
        if not bits:
            if u != self.false:
                yield self.decode({}, names, next=next)
            return
        # Depth-first over the bits in order, 0 before 1 (iterative: no closure cycles,
        # which would leave the CUDD manager to the cyclic garbage collector).
        stack: list[tuple[int, Node, tuple[bool, ...]]] = [(0, u, ())]
        while stack:
            k, node, prefix = stack.pop()
            if node == self.false:
                continue
            if k == len(bits):
                yield self.decode(dict(zip(bits, prefix, strict=True)), names, next=next)
                continue
            bit = bits[k]
            for val in (True, False):
                child = node if node == self.true else self.restrict(
                    node, self._literals[(bit, val)]
                )
                stack.append((k + 1, child, (*prefix, val)))

    def count(self, u: Node, names: Sequence[str], *, next: bool = False) -> int:
        """Number of in-range valuations of ``names`` extending to a solution of ``u``."""
        bits = self.bits_of(names, next=next)
        others = (set(self.current_bits) | set(self.next_bits)) - set(bits)
        v = u & self.ranges(names, next=next)
        if others:
            v = self.exist(others, v)
        if v == self.false:
            return 0
        count: float = self.bdd.count(v, nvars=len(bits))
        return round(count)

    # --- statistics --------------------------------------------------------------

    def statistics(self) -> dict[str, Any]:
        """CUDD's manager statistics (node counts, reordering time, cache use ...)."""
        return manager_statistics(self.bdd)

    def level_order(self) -> list[str]:
        """The bits in their current BDD level order."""
        levels: dict[str, int] = self.bdd.var_levels
        return sorted(levels, key=levels.__getitem__)


def unsigned_less_than(ctx: SymbolicContext, bits_lsb: Sequence[Node], bound: int) -> Node:
    """The BDD of ``unsigned(bits) < bound`` for bits given least significant first."""
    w = len(bits_lsb)
    if bound <= 0:
        return ctx.false
    if bound >= 1 << w:
        return ctx.true
    result = ctx.false
    for k, bit in enumerate(bits_lsb):
        result = (~bit | result) if (bound >> k) & 1 else (~bit & result)
    return result
