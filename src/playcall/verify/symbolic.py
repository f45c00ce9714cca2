"""Independent symbolic verification of a symbolic controller against its GR(1) spec.

A :class:`~playcall.controller.symbolic.SymbolicController` is the strategy as BDDs: per
system goal j a relation M_j(s, x', y') of allowed moves, the goals J_j that drive the
goal counter, and the initial states I (see that module). :func:`verify_symbolic`
proves, with BDDs and without enumerating the machine, that *every* run of the
controller (whichever of its allowed moves the executor takes) satisfies

    (θe ∧ □ρe ∧ ⋀_i □◇J_i^e)  →  (θs ∧ □ρs ∧ ⋀_j □◇J_j^s).

Independence. The verifier translates the specification's formulas itself, from the LTL
AST (:mod:`playcall.ltl.ast`), with the semantics of :mod:`playcall.spec.evaluate`
(enumeration value names as propositions ``region = k``; integer terms bit-blasted here:
by enumerating the values of the variables of a comparison when they are few, with a
ripple-carry adder over two's complement bit vectors otherwise). Like the game builder it
reads a safety body without next operators as an invariant (◯body in the transition and
body in the owner's initial condition), adds the domain constraints of ``int``/``enum``
variables whose domain size is not a power of two, strips a top-level ``G`` / ``G F`` and
reads an empty liveness part as the goal ``true``. It shares no code with
:mod:`playcall.synthesis` or :mod:`playcall.symbolic.encode`: it uses only the BDD manager
wrapper :class:`~playcall.symbolic.context.SymbolicContext` (bit layout, cubes,
quantification, renaming, picking valuations). Only the controller's BDDs are trusted to
be what they are; the winning region and the rings are not used at all.

Notation: s a state (values of every variable), x' / y' next inputs / outputs, Dom the
states whose values are in their domains, adm(s, x') = ∃y'. ρe the admissible inputs,
and D_j = Dom ∧ (∃x'y'. M_j ∨ ¬∃x'. adm) the states where goal j's moves are defined,
together with the states where the environment has no admissible input at all (every
run that reaches one ends with the environment breaking □ρe). The goal counter follows
the executor's rule: after a step (s, s') with counter j, c' = j+1 if J_j is a step goal
(over next values) that holds on (s, s'), else c' = j; then the counter becomes
advance(c', s'), which passes the goals over current values that hold in s', at most
once around, and stops at a step goal. Cnt_{j→g}(s, s') is the set of steps after which
the counter is g. The verifier never builds the Cnt_{j→g}: it computes, per c, the state
set T_c = { s | s ∈ D_{advance(c, s)} } by the recursion on the passes left,
T_c = ite(J_c, T_{c+1}, D_c) (D_c for a step goal, and after n passes), and a step's
target condition ite(J_j(s, s'), T_{j+1}', T_j') for a step goal, T_j' otherwise.

The checks
----------
1. **Goals.** ``goals[j]`` equals J_j^s on in-domain valuations, and ``goal_has_next[j]``
   says whether J_j^s mentions next values (the executor drives the counter with them).
2. **Initial condition.** I ⊆ Dom ∧ θe ∧ θs; under ``"slugs"`` semantics
   ∃y. Dom ∧ θe ⊆ ∃y. I (every admissible initial input has an initial state); under
   ``"robotics"`` Dom ∧ θe ∧ θs ⊆ I; and I ⊆ T_0 (the moves of the first goal the
   counter pursues are defined).
3. **Safety for every admissible input.** M_j ∧ Dom ∧ ρe ⊆ ρs for every j, formula by
   formula (including the domains of the next values).
4. **A successor for every admissible input, and closure.** D_j ∧ adm ⊆ ∃y'. M_j, and
   M_j ∧ Dom ∧ ρe ∧ Cnt_{j→g} ⊆ D_g' for every g: every move lands where the moves of
   the goal the counter pursues next are defined. With 2 and 3, every run from an
   initial state goes on, safely and inside the domains of its counters, for as long
   as the environment keeps its safety assumptions.
5. **GR(1) liveness: no fair cycle avoids a goal.** Let E_j = M_j ∧ Dom ∧ ρe ∧ ¬J_j be
   the closed loop's steps that keep the counter at j without reaching goal j (J_j over
   the next state, or over the step for a step goal). The Emerson–Lei fixpoint (Emerson
   and Lei, "Efficient model checking in fragments of the propositional mu-calculus",
   LICS 1986)

       Z_j = νZ. D_j ∧ ⋀_i μY. Z ∧ ( pre_{E_j ∧ J_i^e}(Z) ∨ pre_{E_j}(Y) )

   (pre_E(T) = ∃x'y'. E ∧ T'; a state goal J_i^e is read on the step's target) is the
   set of states from which an E_j path visits every J_i^e infinitely often (an empty
   assumption part is the one goal ``true``); it must be empty for every j. It is
   computed on the whole domain D_j, not only on the reachable states: a stronger
   statement that needs no forward search. For a state goal the fixpoint runs inside
   D_j ∧ ¬J_j: every state of such a path after the first avoids J_j.

   Why this proves liveness: take a run from an initial state on which the environment
   keeps □ρe and every □◇J_i^e (otherwise the implication holds). By 2–4 it is infinite,
   safe, and in every state s with counter c, s ∈ D_c. If the counter moves infinitely
   often, it goes round and round (it only moves forward, one goal at a time), and it
   passes a goal only in a state (on a step) that satisfies it, so every J_j^s holds
   infinitely often. Otherwise it stays at some j from some point on. Then either J_j^s
   holds infinitely often, and since a goal that holds is passed at once, the counter can
   only stay at j by passing every goal once around, so again every goal holds infinitely
   often; or from some point on J_j^s never holds: that suffix is an E_j path inside D_j
   visiting every J_i^e infinitely often, so its states are in Z_j, which is empty. This
   is the argument of the correctness proof of the GR(1) strategy in Bloem, Jobstmann,
   Piterman, Pnueli and Sa'ar, "Synthesis of Reactive(1) Designs", JCSS 78(3), 2012,
   Sect. 5, applied to the controller's relation instead of the solver's rings.

Every violation comes with a witness valuation picked from the offending BDD (and, for
liveness, a fair cycle inside Z_j when one is found within a step budget), shown in the
playbook's terms (:func:`~playcall.controller.model.view_valuation`), and names the broken
formula with its label and provenance.

Cost
----
CUDD's dynamic reordering is off while checking: the controller's order is the solver's
final one, which suits the relations, and sifting intermediate products costs more than
it saves. The Emerson–Lei iteration is chaotic (Z is narrowed by each environment goal's
μY as soon as it is computed, until a whole round leaves it unchanged; a μY whose layer
is already all of Z stops without the pre-image that would only confirm it); E_j is
restricted on both ends to D_j ∧ ¬J_j, which makes it a small fraction of M_j for
playbooks, and the pre-image over a small relation is the product followed by one
quantification with a cached cube (``and_exists`` of ``dd.cudd`` builds the cube at every
call, which dominates for small operands); large relations use ``and_exists``
(``Cudd_bddAndAbstract``).
Emptiness tests u ∧ v ≠ false use the product for small operands and ``and_exists``
over every bit otherwise; safety is tested against clusters of ρs formulas first and
split into single formulas only when a cluster is broken. Measured (CPU seconds, best of
5 runs on 2 shared CPUs; in parentheses ``solve`` in the same process): harbor 0.004
(0.03), ISR 0.001 (0.03), arbiter 16 0.02 (0.2), genbuf 12 0.15–0.18 (0.9–1.2), AMBA 3
0.33–0.37 (1.35–1.5), a 10×10 grid playbook with 32 plays 0.15–0.21 (0.47–0.53).
Liveness is most of it (AMBA 3: about 30 pre-images of a 17,000-node relation per goal).

Why one module of this size: the independent verifier shares no code with synthesis
(beyond the BDD manager), so its own formula encoding lives here beside its checks.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from playcall.controller.model import StateView, view_valuation
from playcall.controller.symbolic import SymbolicController
from playcall.errors import PlaycallError, plural
from playcall.ltl.ast import (
    Always,
    And,
    Arith,
    Compare,
    Const,
    Eventually,
    ExactlyOne,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Term,
    Var,
    has_next,
)
from playcall.spec.evaluate import EnumTable
from playcall.spec.model import GR1Spec, Part, SpecFormula, Variable
from playcall.symbolic.backend import Node, load_cudd
from playcall.symbolic.context import SymbolicContext

__all__ = [
    "CHECKS",
    "SymbolicVerificationError",
    "SymbolicVerificationResult",
    "SymbolicViolation",
    "SymbolicWitness",
    "verify_symbolic",
]

CHECKS = (
    "goals as the spec states them",
    "initial condition",
    "safety for every admissible input",
    "a successor for every admissible input",
    "GR(1) liveness (no fair cycle avoids a goal)",
)

VIOLATION_KINDS = (
    "goal-mismatch",
    "initial",
    "safety",
    "missing-successor",
    "closure",
    "liveness",
)

ENUMERATE_LIMIT = 256  # value combinations up to which a comparison is enumerated
CLUSTER_NODES = 2_000  # safety formulas are checked in clusters of about this many nodes
SMALL_RELATION = 5_000  # relations up to this many nodes: pre-images as product, then ∃
LASSO_STEPS = 2_000  # steps spent looking for a concrete fair cycle

Valuation = tuple[tuple[str, int], ...]


class SymbolicVerificationError(PlaycallError):
    """The verifier was misused: not a symbolic controller, an unknown semantics, BDDs of
    the wrong shape, or a spec formula that is not a GR(1) formula over its variables."""


# --- results ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SymbolicWitness:
    """A concrete valuation picked from a violation's BDD.

    ``state``: the current values (every variable; only the inputs for a missing initial
    state); ``goal``: the goal counter; ``inputs``: the next inputs of the offending step;
    ``next_state``: the next values of the offending move; ``cycle``: for liveness, a
    fair cycle of states (each followed by the next, the last by the first) along which
    the counter stays at ``goal``, when one was found."""

    state: Valuation
    view: StateView | None = None
    goal: int | None = None
    inputs: Valuation = ()
    next_state: Valuation = ()
    next_view: StateView | None = None
    cycle: tuple[Valuation, ...] = ()

    def values(self) -> dict[str, int]:
        return dict(self.state)

    def next_values(self) -> dict[str, int] | None:
        return dict(self.next_state) if self.next_state else None


@dataclass(frozen=True, slots=True)
class SymbolicViolation:
    kind: str  # one of VIOLATION_KINDS
    message: str
    formulas: tuple[str, ...] = ()  # the broken formulas: label (provenance)
    goal: int | None = None  # the system goal whose moves break it
    witness: SymbolicWitness | None = None


@dataclass(frozen=True, slots=True)
class SymbolicVerificationResult:
    ok: bool
    violations: tuple[SymbolicViolation, ...]
    checked: tuple[str, ...]
    move_nodes: int  # BDD nodes of all moves together (shared nodes once)
    goal_move_nodes: tuple[int, ...]  # BDD nodes of each goal's moves
    goals: int
    env_goals: int
    seconds: float
    phases: tuple[tuple[str, float], ...] = ()  # seconds per check
    warnings: tuple[str, ...] = field(default=())

    def summary(self) -> str:
        if self.ok:
            return (
                f"verified symbolically: moves {self.move_nodes:,} BDD nodes, "
                f"{self.goals} goal{'s' if self.goals != 1 else ''}; " + ", ".join(self.checked)
            )
        return (
            f"NOT verified symbolically: {plural(len(self.violations), 'violation')}; first: "
            + self.violations[0].message
        )


# --- the verifier's own translation of formulas -----------------------------------------


class _Encoder:
    """Formulas → BDDs over a context's bits, following :mod:`playcall.spec.evaluate`."""

    def __init__(
        self, ctx: SymbolicContext, spec: GR1Spec, *, enumerate_limit: int = ENUMERATE_LIMIT
    ) -> None:
        self.ctx = ctx
        self.enumerate_limit = enumerate_limit
        self.variables: dict[str, Variable] = {v.name: v for v in spec.variables}
        self.values: dict[str, tuple[str, int]] = dict(EnumTable(spec).values)
        self._memo: dict[tuple[int, bool], tuple[Formula, Node]] = {}
        self._domain: dict[tuple[str, bool], Node] = {}

    # domains

    def domain(self, name: str, nxt: bool) -> Node:
        """The bit patterns of ``name`` that are values of its domain."""
        key = (name, nxt)
        node = self._domain.get(key)
        if node is None:
            ctx = self.ctx
            enc = ctx.encoding(name)
            bits = enc.next_bits if nxt else enc.bits
            size = enc.size
            node = ctx.true
            if size < 1 << len(bits):
                # offset < size, most significant bit first
                node = ctx.false
                for k, bit in enumerate(reversed(bits)):
                    lit = ctx.var(bit)
                    node = (~lit | node) if (size >> k) & 1 else (~lit & node)
            self._domain[key] = node
        return node

    def domains(self, names: Iterable[str], nxt: bool) -> Node:
        node = self.ctx.true
        for name in names:
            node = node & self.domain(name, nxt)
        return node

    # formulas

    def encode(self, formula: Formula, nxt: bool = False) -> Node:
        key = (id(formula), nxt)
        hit = self._memo.get(key)
        if hit is not None:
            return hit[1]
        node = self._node(formula, nxt)
        self._memo[key] = (formula, node)
        return node

    def _node(self, f: Formula, nxt: bool) -> Node:
        ctx = self.ctx
        if isinstance(f, Const):
            return ctx.true if f.value else ctx.false
        if isinstance(f, Var):
            return self._proposition(f.name, nxt)
        if isinstance(f, Not):
            return ~self.encode(f.arg, nxt)
        if isinstance(f, And):
            return _balanced([self.encode(arg, nxt) for arg in f.args], and_=True)
        if isinstance(f, Or):
            return _balanced([self.encode(arg, nxt) for arg in f.args], and_=False)
        if isinstance(f, Implies):
            return ~self.encode(f.left, nxt) | self.encode(f.right, nxt)
        if isinstance(f, Iff):
            return self.encode(f.left, nxt).equiv(self.encode(f.right, nxt))
        if isinstance(f, ExactlyOne):
            none, one = ctx.true, ctx.false  # no argument so far / exactly one so far
            for arg in f.args:
                a = self.encode(arg, nxt)
                one = (one & ~a) | (none & a)
                none = none & ~a
            return one
        if isinstance(f, Next):
            if nxt:
                raise SymbolicVerificationError(
                    "a next operator inside a next operator is not a GR(1) formula"
                )
            return self.encode(f.arg, True)
        if isinstance(f, Compare):
            return self._compare(f, nxt)
        raise SymbolicVerificationError(
            f"{type(f).__name__} inside a state or step formula is not a GR(1) formula"
        )

    def _proposition(self, name: str, nxt: bool) -> Node:
        ctx = self.ctx
        value = self.values.get(name)
        if value is not None:  # an enumeration value: evaluate.py looks these up first
            var, index = value
            return ctx.minterm({var: index}, next=nxt)
        var_ = self.variables.get(name)
        if var_ is None:
            raise SymbolicVerificationError(f"unknown proposition {name!r}")
        if var_.kind == "bool":
            enc = ctx.encoding(name)
            return ctx.var(enc.next_bits[0] if nxt else enc.bits[0])
        return self._compare(Compare("!=", IntVar(name), IntConst(0)), nxt)

    # integer terms

    def _leaves(self, t: Term, nxt: bool, out: dict[tuple[str, bool], Variable]) -> None:
        if isinstance(t, IntVar):
            if t.name in self.variables:
                if t.primed and nxt:
                    raise SymbolicVerificationError(f"{t.name}' inside a next operator")
                out[(t.name, t.primed or nxt)] = self.variables[t.name]
            elif t.name not in self.values:
                raise SymbolicVerificationError(f"unknown integer variable {t.name!r}")
        elif isinstance(t, Arith):
            self._leaves(t.left, nxt, out)
            self._leaves(t.right, nxt, out)
        elif not isinstance(t, IntConst):
            raise SymbolicVerificationError(f"unsupported integer term {t!r}")

    def _compare(self, f: Compare, nxt: bool) -> Node:
        leaves: dict[tuple[str, bool], Variable] = {}
        self._leaves(f.left, nxt, leaves)
        self._leaves(f.right, nxt, leaves)
        combinations = 1
        for var in leaves.values():
            combinations *= var.domain_size
        if combinations <= self.enumerate_limit:
            return self._compare_by_values(f, nxt, list(leaves))
        return self._compare_by_bits(f, nxt)

    def _term_value(self, t: Term, nxt: bool, values: Mapping[tuple[str, bool], int]) -> int:
        if isinstance(t, IntConst):
            return t.value
        if isinstance(t, IntVar):
            if t.name in self.variables:
                return values[(t.name, t.primed or nxt)]
            return self.values[t.name][1]
        assert isinstance(t, Arith)
        left = self._term_value(t.left, nxt, values)
        right = self._term_value(t.right, nxt, values)
        return left + right if t.op == "+" else left - right

    def _compare_by_values(self, f: Compare, nxt: bool, leaves: list[tuple[str, bool]]) -> Node:
        ctx = self.ctx
        test = _COMPARE[f.op]

        def build(k: int, values: dict[tuple[str, bool], int]) -> Node:
            if k == len(leaves):
                left = self._term_value(f.left, nxt, values)
                right = self._term_value(f.right, nxt, values)
                return ctx.true if test(left, right) else ctx.false
            name, primed = leaves[k]
            var = self.variables[name]
            node = ctx.false
            for value in range(var.low, var.high + 1):
                values[(name, primed)] = value
                rest = build(k + 1, values)
                if rest != ctx.false:
                    node = node | (ctx.minterm({name: value}, next=primed) & rest)
            return node

        return build(0, {})

    def _vector(self, t: Term, nxt: bool) -> list[Node]:
        """Two's complement bits of a term, least significant first (the last bit is the
        sign)."""
        ctx = self.ctx
        if isinstance(t, IntConst):
            return self._constant(t.value)
        if isinstance(t, IntVar):
            if t.name not in self.variables:
                return self._constant(self.values[t.name][1])
            enc = ctx.encoding(t.name)
            bits = enc.next_bits if (t.primed or nxt) else enc.bits
            offset = [ctx.var(b) for b in reversed(bits)] + [ctx.false]
            return self._add(offset, self._constant(enc.low)) if enc.low else offset
        assert isinstance(t, Arith)
        left = self._vector(t.left, nxt)
        right = self._vector(t.right, nxt)
        return self._add(left, right) if t.op == "+" else self._subtract(left, right)

    def _constant(self, value: int) -> list[Node]:
        ctx = self.ctx
        width = max(value.bit_length(), (-value - 1).bit_length() if value < 0 else 0) + 1
        return [ctx.true if (value >> k) & 1 else ctx.false for k in range(width)]

    @staticmethod
    def _widen(bits: Sequence[Node], width: int) -> list[Node]:
        return [*bits, *([bits[-1]] * (width - len(bits)))]

    def _add(self, a: Sequence[Node], b: Sequence[Node], carry: Node | None = None) -> list[Node]:
        ctx = self.ctx
        width = max(len(a), len(b)) + 1
        a, b = self._widen(a, width), self._widen(b, width)
        c = ctx.false if carry is None else carry
        out: list[Node] = []
        for x, y in zip(a, b, strict=True):
            out.append(ctx.xor(ctx.xor(x, y), c))
            c = (x & y) | (c & (x | y))
        return out

    def _subtract(self, a: Sequence[Node], b: Sequence[Node]) -> list[Node]:
        width = max(len(a), len(b)) + 1
        inverted = [~x for x in self._widen(b, width)]
        return self._add(self._widen(a, width), inverted, self.ctx.true)[:width]

    def _compare_by_bits(self, f: Compare, nxt: bool) -> Node:
        ctx = self.ctx
        d = self._subtract(self._vector(f.left, nxt), self._vector(f.right, nxt))
        negative = d[-1]
        zero = ctx.true
        for bit in d:
            zero = zero & ~bit
        return {
            "=": zero,
            "!=": ~zero,
            "<": negative,
            "<=": negative | zero,
            ">": ~negative & ~zero,
            ">=": ~negative,
        }[f.op]


def _balanced(nodes: list[Node], *, and_: bool) -> Node:
    """The conjunction (disjunction) of two or more nodes as a balanced tree of pairwise
    operations: much cheaper than accumulating into one growing BDD."""
    while len(nodes) > 1:
        paired = [
            (nodes[k] & nodes[k + 1]) if and_ else (nodes[k] | nodes[k + 1])
            for k in range(0, len(nodes) - 1, 2)
        ]
        if len(nodes) % 2:
            paired.append(nodes[-1])
        nodes = paired
    return nodes[0]


_COMPARE: dict[str, Callable[[int, int], bool]] = {
    "=": lambda a, b: a == b,
    "!=": lambda a, b: a != b,
    "<": lambda a, b: a < b,
    "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b,
}


# --- the spec, encoded -------------------------------------------------------------------


@dataclass(frozen=True, slots=True, eq=False)
class _Item:
    """One conjunct of a part, with what to call it in messages."""

    node: Node
    label: str
    describe: str
    has_next: bool = False


def _describe(item: SpecFormula) -> str:
    prov = "; ".join(p.describe() for p in item.provenance)
    label = item.label or "formula"
    return f"{label} ({prov})" if prov else label


def _strip(formula: Formula, part: Part) -> Formula:
    """The body of a part's formula, read by the verifier itself (it shares no formula
    handling with the synthesis side: ``spec.model.part_body`` is the same rule)."""
    if part.endswith("safety") and isinstance(formula, Always):
        return formula.arg
    if (
        part.endswith("liveness")
        and isinstance(formula, Always)
        and isinstance(formula.arg, Eventually)
    ):
        return formula.arg.arg
    return formula


class _Spec:
    """The six parts of the spec as the verifier's own BDDs."""

    def __init__(self, encoder: _Encoder, spec: GR1Spec) -> None:
        ctx = encoder.ctx
        self.env_init: list[_Item] = []
        self.sys_init: list[_Item] = []
        self.env_safety: list[_Item] = []
        self.sys_safety: list[_Item] = []
        self.env_goals: list[_Item] = []
        self.sys_goals: list[_Item] = []
        for part, formulas in spec.parts():
            owner = part.split("_")[0]
            init = self.env_init if owner == "env" else self.sys_init
            for sf in formulas:
                body = _strip(sf.formula, part)
                text = _describe(sf)
                try:
                    step = has_next(body)
                    if part.endswith("init"):
                        if step:
                            raise SymbolicVerificationError("next operator in an initial condition")
                        init.append(_Item(encoder.encode(body), sf.label, text))
                    elif part.endswith("safety"):
                        target = self.env_safety if owner == "env" else self.sys_safety
                        target.append(_Item(encoder.encode(body, not step), sf.label, text, True))
                        if not step:
                            invariant = text + " [invariant]"
                            init.append(_Item(encoder.encode(body), sf.label, invariant))
                    else:
                        goals = self.env_goals if owner == "env" else self.sys_goals
                        goals.append(_Item(encoder.encode(body), sf.label, text, step))
                except SymbolicVerificationError as exc:
                    raise SymbolicVerificationError(f"{text}: {exc}") from None
                except RecursionError:
                    raise SymbolicVerificationError(
                        f"{text}: formula nested too deeply to translate"
                    ) from None
        for var in spec.variables:
            enc = ctx.encoding(var.name)
            if var.kind == "bool" or enc.size == 1 << enc.width:
                continue
            label = f"domain:{var.name}"
            text = f"{label} ({var.name} in {var.low}..{var.high})"
            init = self.env_init if var.owner == "env" else self.sys_init
            safety = self.env_safety if var.owner == "env" else self.sys_safety
            init.append(_Item(encoder.domain(var.name, False), label, text))
            safety.append(_Item(encoder.domain(var.name, True), label, text, True))
        if not self.env_goals:
            self.env_goals.append(_Item(ctx.true, "true", "true (no assumption)"))
        if not self.sys_goals:
            self.sys_goals.append(_Item(ctx.true, "true", "true (no liveness guarantee)"))


# --- the checks --------------------------------------------------------------------------


class _Verifier:
    def __init__(self, controller: SymbolicController, max_violations: int) -> None:
        self.controller = controller
        self.spec = controller.spec
        ctx = self.ctx = controller.context
        self.max_violations = max_violations
        self.violations: list[SymbolicViolation] = []
        self.warnings: list[str] = []
        self.phases: list[tuple[str, float]] = []
        self.names = tuple(v.name for v in self.spec.variables)
        self.input_names = tuple(v.name for v in self.spec.inputs)
        self.output_names = tuple(v.name for v in self.spec.outputs)
        self.all_bits = (*ctx.current_bits, *ctx.next_bits)
        self.y_next = ctx.sys_next_bits
        self.y_current = ctx.sys_bits
        self.x_next = ctx.env_next_bits
        self.next_bits = ctx.next_bits
        self.next_cube = ctx.cube(ctx.next_bits)
        self._small: dict[int, Node] = {}  # small relations, by id (kept alive here)
        self.encoder = _Encoder(ctx, self.spec)
        self.n = len(controller.goals)
        self._primed: dict[int, tuple[Node, Node]] = {}

    # helpers

    def meets(self, u: Node, v: Node) -> bool:
        """Whether u ∧ v is satisfiable: the product for small operands, else one
        AndAbstract pass over every bit (which builds no product)."""
        ctx = self.ctx
        if u == ctx.false or v == ctx.false:
            return False
        if min(len(u), len(v)) <= 64 or max(len(u), len(v)) <= SMALL_RELATION:
            return (u & v) != ctx.false
        return ctx.and_exists(u, v, self.all_bits) != ctx.false

    def prime(self, u: Node) -> Node:
        hit = self._primed.get(id(u))
        if hit is not None and hit[0] == u:
            return hit[1]
        primed = self.ctx.prime(u)
        self._primed[id(u)] = (u, primed)
        return primed

    def full(self) -> bool:
        return len(self.violations) >= self.max_violations

    def add(self, violation: SymbolicViolation) -> None:
        if not self.full():
            self.violations.append(violation)

    def goal_text(self, j: int) -> str:
        return self.sys.sys_goals[j].describe if j < len(self.sys.sys_goals) else f"goal {j}"

    def values(self, picked: Mapping[str, int]) -> Valuation:
        return tuple((n, int(picked[n])) for n in self.names)

    def pick_state(self, u: Node) -> dict[str, int]:
        picked = self.ctx.pick(u, self.names)
        assert picked is not None, "picking from a non-empty set"
        return picked

    def pick_step(self, u: Node) -> tuple[dict[str, int], dict[str, int]]:
        """A current valuation and a next valuation of the relation ``u``."""
        ctx = self.ctx
        current = self.pick_state(u)
        rest = ctx.restrict(u, ctx.minterm(current))
        nxt = ctx.pick(rest, self.names, next=True)
        assert nxt is not None, "picking from a non-empty relation"
        return current, nxt

    def show(self, values: Mapping[str, int], names: Sequence[str] | None = None) -> str:
        """A valuation (of ``names``, default all) in the playbook's terms: the active
        play, the region, the active behaviors, the sensors; other variables by value."""
        chosen = [v for v in self.spec.variables if names is None or v.name in names]
        parts: list[str] = []
        commands = [v for v in chosen if v.role == "command"]
        if commands:
            active = [v.name for v in commands if values[v.name]]
            parts.append("play " + "+".join(active) if active else "no play")
        behaviors = [v for v in chosen if v.role == "behavior"]
        for var in chosen:
            value = int(values[var.name])
            if var.role == "command" or var.role == "behavior":
                continue
            if var.kind == "bool":
                parts.append(var.name if value else f"¬{var.name}")
            elif var.kind == "enum" and 0 <= value < len(var.values):
                label = var.values[value]
                parts.append(
                    f"{var.name} {label}" if var.role == "region" else f"{var.name}={label}"
                )
            else:
                parts.append(f"{var.name}={value}")
        if behaviors:
            on: list[str] = []
            for var in behaviors:
                value = int(values[var.name])
                if var.kind == "enum":
                    if 0 < value < len(var.values):  # index 0 is the idle behavior
                        on.append(var.values[value])
                elif value:
                    on.append(var.name)
            parts.append("behaviors " + "+".join(on) if on else "no behavior")
        return "{" + ", ".join(parts) + "}"

    def witness_step(
        self, current: dict[str, int], nxt: dict[str, int] | None, goal: int | None
    ) -> SymbolicWitness:
        return SymbolicWitness(
            state=self.values(current),
            view=view_valuation(self.spec, current),
            goal=goal,
            inputs=tuple((n, int(nxt[n])) for n in self.input_names) if nxt else (),
            next_state=self.values(nxt) if nxt else (),
            next_view=view_valuation(self.spec, nxt) if nxt else None,
        )

    def timed(self, name: str, check: Callable[[], None]) -> None:
        start = time.perf_counter()
        check()
        self.phases.append((name, time.perf_counter() - start))

    # the run

    def run(self) -> None:
        c = self.controller
        ctx = self.ctx
        start = time.perf_counter()
        self.sys = _Spec(self.encoder, self.spec)
        s = self.sys
        self.dom = self.encoder.domains(self.names, False)
        self.rho_e = ctx.conj(item.node for item in s.env_safety)
        self.rho_e_dom = self.rho_e & self.dom
        self.theta_e = ctx.conj(item.node for item in s.env_init) & self.dom
        self.theta_s = ctx.conj(item.node for item in s.sys_init) & self.dom
        self.phases.append(("encode", time.perf_counter() - start))
        self.timed("goals", self.check_goals)
        start = time.perf_counter()
        self.moves_x = [ctx.exist(self.y_next, m) for m in c.moves]  # ∃y'. M_j
        self.adm = ctx.exist(self.y_next, self.rho_e_dom)  # ∃y'. ρe, over s and x'
        # states where the environment has no admissible input: every run ends there
        self.dead = self.dom & ~ctx.exist(self.x_next, self.adm)
        self.domains = [self.dom & ctx.exist(self.x_next, mx) | self.dead for mx in self.moves_x]
        self.targets = self.counter_targets()
        self.phases.append(("domains", time.perf_counter() - start))
        self.timed("initial", self.check_initial)
        self.timed("safety", self.check_safety)
        self.timed("successors", self.check_successors)
        self.timed("liveness", self.check_liveness)
        differ = ctx.xor(c.env_safety, self.rho_e)
        if self.meets(differ, self.dom & self.encoder.domains(self.names, True)):
            self.warnings.append(
                "the controller's copy of the environment's safety assumptions differs "
                "from the spec's (the executor uses it only to prefer moves)"
            )

    # 1. goals

    def check_goals(self) -> None:
        c = self.controller
        ctx = self.ctx
        goals = self.sys.sys_goals
        if len(goals) != self.n:
            raise SymbolicVerificationError("unreachable: goal count checked before")
        for j, item in enumerate(goals):
            if c.goal_has_next[j] != item.has_next:
                self.add(
                    SymbolicViolation(
                        "goal-mismatch",
                        f"goal {j} is marked as a goal over "
                        f"{'next' if c.goal_has_next[j] else 'current'} values, but the "
                        f"spec's liveness guarantee {item.describe} is over "
                        f"{'next' if item.has_next else 'current'} values",
                        (item.describe,),
                        j,
                    )
                )
                continue
            care = self.dom
            if item.has_next:
                care = care & self.encoder.domains(self.names, True)
            differ = ctx.xor(c.goals[j], item.node) & care
            if differ == ctx.false:
                continue
            if item.has_next:
                current, nxt = self.pick_step(differ)
                witness = self.witness_step(current, nxt, j)
                where = f"on the step from {self.show(current)} to {self.show(nxt)}"
            else:
                current = self.pick_state(differ)
                witness = self.witness_step(current, None, j)
                where = f"in {self.show(current)}"
            held = ctx.holds(
                item.node,
                ctx.minterm(current) & (ctx.minterm(nxt, next=True) if item.has_next else ctx.true),
            )
            self.add(
                SymbolicViolation(
                    "goal-mismatch",
                    f"the controller's goal {j} differs from the spec's liveness guarantee "
                    f"{item.describe} {where} (the guarantee "
                    f"{'holds' if held else 'does not hold'} there)",
                    (item.describe,),
                    j,
                    witness,
                )
            )

    # the goal counter

    def counter_targets(self) -> list[Node]:
        """T_c(s): s is in the domain of the moves of advance(c, s)."""
        n = self.n
        goals = self.sys.sys_goals
        ctx = self.ctx
        d = self.domains
        # run[c]: how many goals after c have the same domain as c (cyclically)
        run = [0] * n
        for c in range(n):
            k = 0
            while k < n and d[(c + k + 1) % n] == d[c]:
                k += 1
            run[c] = k
        memo: dict[tuple[int, int], Node] = {}

        def a(c: int, left: int) -> Node:
            # the domain of the goal advance stops at, from c with ``left`` passes left:
            # walk forward to where the counter surely stops, then fold back with ite
            chain: list[tuple[int, int]] = []
            while (c, left) not in memo and not (left == 0 or goals[c].has_next or left <= run[c]):
                chain.append((c, left))
                c, left = (c + 1) % n, left - 1
            node = memo.get((c, left), d[c])
            for k, passes in reversed(chain):
                node = ctx.ite(goals[k].node, node, d[k])
                memo[(k, passes)] = node
            return node

        return [a(c, n) for c in range(n)]

    def advance(self, values: Mapping[str, int], goal: int) -> int:
        ctx = self.ctx
        cube = ctx.minterm({n: values[n] for n in self.names})
        for _ in range(self.n):
            item = self.sys.sys_goals[goal]
            if item.has_next or not ctx.holds(item.node, cube):
                break
            goal = (goal + 1) % self.n
        return goal

    def step_target(self, j: int) -> Node:
        """Over (s, s'): s' is in the domain of the counter's goal after the step."""
        item = self.sys.sys_goals[j]
        if not item.has_next:
            return self.prime(self.targets[j])
        passed = self.prime(self.targets[(j + 1) % self.n])
        return self.ctx.ite(item.node, passed, self.prime(self.targets[j]))

    def counter_after(self, j: int, current: Mapping[str, int], nxt: Mapping[str, int]) -> int:
        ctx = self.ctx
        item = self.sys.sys_goals[j]
        after = j
        if item.has_next:
            cube = ctx.minterm(dict(current)) & ctx.minterm(dict(nxt), next=True)
            if ctx.holds(item.node, cube):
                after = (j + 1) % self.n
        return self.advance(nxt, after)

    # 2. initial condition

    def check_initial(self) -> None:
        c = self.controller
        ctx = self.ctx
        s = self.sys
        initial = c.initial
        if self.meets(initial, ~self.dom):
            current = self.pick_state(initial & ~self.dom)
            self.add(
                SymbolicViolation(
                    "initial",
                    "an initial state has a value outside its variable's domain",
                    (),
                    None,
                    SymbolicWitness(tuple((n, current[n]) for n in self.names)),
                )
            )
            initial = initial & self.dom
        for item in (*s.env_init, *s.sys_init):
            if self.full():
                return
            if self.meets(initial, ~item.node):
                current = self.pick_state(initial & ~item.node)
                self.add(
                    SymbolicViolation(
                        "initial",
                        f"the initial state {self.show(current)} breaks the initial condition "
                        f"{item.describe}",
                        (item.describe,),
                        None,
                        self.witness_step(current, None, None),
                    )
                )
        if c.semantics == "slugs":
            possible = ctx.exist(self.y_current, self.theta_e)
            covered = ctx.exist(self.y_current, initial)
            if self.meets(possible, ~covered):
                inputs = ctx.pick(possible & ~covered, self.input_names)
                assert inputs is not None
                self.add(
                    SymbolicViolation(
                        "initial",
                        "no initial state for the admissible initial inputs "
                        + self.show(inputs, self.input_names),
                        tuple(item.describe for item in s.env_init),
                        None,
                        SymbolicWitness(tuple((n, inputs[n]) for n in self.input_names)),
                    )
                )
        else:
            both = self.theta_e & self.theta_s
            if self.meets(both, ~initial):
                current = self.pick_state(both & ~initial)
                self.add(
                    SymbolicViolation(
                        "initial",
                        f"the state {self.show(current)} satisfies both initial conditions "
                        "but is not an initial state (robotics semantics)",
                        (),
                        None,
                        self.witness_step(current, None, None),
                    )
                )
        if self.meets(initial, ~self.targets[0]):
            current = self.pick_state(initial & ~self.targets[0])
            g = self.advance(current, 0)
            self.add(
                SymbolicViolation(
                    "initial",
                    f"the initial state {self.show(current)} pursues goal "
                    f"{self.goal_text(g)}, whose moves are not defined there",
                    (self.goal_text(g),),
                    g,
                    self.witness_step(current, None, g),
                )
            )

    # 3. safety

    def safety_clusters(self) -> list[tuple[Node, list[_Item]]]:
        """The ρs formulas grouped into conjunctions of at most :data:`CLUSTER_NODES`
        nodes, built as a balanced tree of pairwise conjunctions (conjoining one formula
        after the other into a growing cluster costs ten times more)."""
        ctx = self.ctx
        clusters = [(item.node, [item]) for item in self.sys.sys_safety if item.node != ctx.true]
        changed = True
        while changed and len(clusters) > 1:
            changed = False
            merged: list[tuple[Node, list[_Item]]] = []
            k = 0
            while k < len(clusters):
                if k + 1 < len(clusters):
                    (a, first), (b, second) = clusters[k], clusters[k + 1]
                    joined = a & b
                    if len(joined) <= CLUSTER_NODES:
                        merged.append((joined, first + second))
                        changed = True
                        k += 2
                        continue
                merged.append(clusters[k])
                k += 1
            clusters = merged
        return clusters

    def check_safety(self) -> None:
        c = self.controller
        ctx = self.ctx
        clusters = self.safety_clusters()
        for j, moves in enumerate(c.moves):
            for cluster, items in clusters:
                if self.full():
                    return
                bad = moves & ~cluster
                if bad == ctx.false or not self.meets(bad, self.rho_e_dom):
                    continue
                for item in items:
                    broken = moves & ~item.node & self.rho_e_dom
                    if broken == ctx.false:
                        continue
                    current, nxt = self.pick_step(broken)
                    self.add(
                        SymbolicViolation(
                            "safety",
                            f"while pursuing goal {self.goal_text(j)}, the move from "
                            f"{self.show(current)} on the inputs "
                            f"{self.show(nxt, self.input_names)} to {self.show(nxt)} breaks "
                            f"{item.describe}",
                            (item.describe,),
                            j,
                            self.witness_step(current, nxt, j),
                        )
                    )
                    break

    # 4. successors and closure

    def check_successors(self) -> None:
        c = self.controller
        ctx = self.ctx
        adm = self.adm
        for j in range(self.n):
            if self.full():
                return
            missing = self.domains[j] & adm
            if self.meets(missing, ~self.moves_x[j]):
                broken = missing & ~self.moves_x[j]
                current = self.pick_state(broken)
                rest = ctx.restrict(broken, ctx.minterm(current))
                inputs = ctx.pick(rest, self.input_names, next=True)
                assert inputs is not None
                self.add(
                    SymbolicViolation(
                        "missing-successor",
                        f"while pursuing goal {self.goal_text(j)}, no move from "
                        f"{self.show(current)} for the admissible inputs "
                        f"{self.show(inputs, self.input_names)}",
                        (self.goal_text(j),),
                        j,
                        SymbolicWitness(
                            state=self.values(current),
                            view=view_valuation(self.spec, current),
                            goal=j,
                            inputs=tuple((n, int(inputs[n])) for n in self.input_names),
                        ),
                    )
                )
        for j, moves in enumerate(c.moves):
            if self.full():
                return
            leaving = moves & ~self.step_target(j)
            if leaving == ctx.false or not self.meets(leaving, self.rho_e_dom):
                continue
            current, nxt = self.pick_step(leaving & self.rho_e_dom)
            g = self.counter_after(j, current, nxt)
            self.add(
                SymbolicViolation(
                    "closure",
                    f"while pursuing goal {self.goal_text(j)}, the move from "
                    f"{self.show(current)} to {self.show(nxt)} reaches a state where the "
                    f"moves of the next goal {self.goal_text(g)} are not defined",
                    (self.goal_text(g),),
                    j,
                    self.witness_step(current, nxt, j),
                )
            )

    # 5. liveness

    def fair_steps(self, j: int) -> tuple[Node, Node]:
        """E_j, the closed loop's steps that keep the counter at j without reaching J_j,
        and the states a fair path that avoids J_j can visit after its first step. For a
        state goal both ends of a step are in D_j ∧ ¬J_j (a path that avoids J_j from
        its second state on is such a path from there too; restricting both ends keeps
        E_j small); for a step goal the steps exclude J_j and the states are D_j."""
        item = self.sys.sys_goals[j]
        moves = self.controller.moves[j]
        if item.has_next:
            return self.relation(moves & ~item.node & self.rho_e), self.domains[j]
        inside = self.domains[j] & ~item.node
        return self.relation(moves & inside & self.prime(inside) & self.rho_e), inside

    def env_fairness(self, edges: Node) -> list[tuple[Node | None, Node | None]]:
        """Per environment goal: (a state set the target must be in, the steps to take),
        ``None`` for no constraint; a goal over next values restricts the steps."""
        out: list[tuple[Node | None, Node | None]] = []
        for item in self.sys.env_goals:
            if item.node == self.ctx.true:
                out.append((None, None))
            elif item.has_next:
                out.append((None, self.relation(edges & item.node)))
            else:
                out.append((item.node, None))
        return out

    def pre(self, edges: Node, target: Node) -> Node:
        """pre_E(T) = ∃x'y'. E ∧ T'. For a small relation the product and a quantification
        by the cached cube are cheaper than ``and_exists``, whose binding builds the cube
        of the quantified bits at every call."""
        ctx = self.ctx
        if id(edges) in self._small:
            return ctx.exist_cube(self.next_cube, edges & ctx.prime(target))
        return ctx.and_exists(edges, ctx.prime(target), self.next_bits)

    def relation(self, edges: Node) -> Node:
        """Register ``edges`` as a relation for :meth:`pre` (small or not)."""
        if len(edges) <= SMALL_RELATION:
            self._small[id(edges)] = edges
        return edges

    def pre_goal(self, edges: Node, goal: tuple[Node | None, Node | None], target: Node) -> Node:
        """The states with a step of E through environment goal ``goal`` into ``target``."""
        states, steps = goal
        if states is not None:
            target = target & states
        return self.pre(edges if steps is None else steps, target)

    def attractor(self, edges: Node, goal: tuple[Node | None, Node | None], z: Node) -> list[Node]:
        """μY. Z ∧ (pre_goal(Z) ∨ pre_E(Y)), as its growing layers: states of Z with a path
        inside Z to a step of the goal into Z, within k steps for layer k."""
        layers = [z & self.pre_goal(edges, goal, z)]
        if goal == (None, None):  # pre_E(Y) ⊆ pre_E(Z): nothing to add
            return layers
        # every layer is inside Z: a layer that is all of Z is the fixpoint (early exit,
        # which spares the pre-image that would only confirm it)
        while layers[-1] != z:
            grown = layers[-1] | (z & self.pre(edges, layers[-1]))
            if grown == layers[-1]:
                break
            layers.append(grown)
        return layers

    def fair_set(
        self, edges: Node, domain: Node, fair: list[tuple[Node | None, Node | None]]
    ) -> Node:
        """νZ. domain ∧ ⋀_i μY. Z ∧ (pre_{E ∧ J_i}(Z) ∨ pre_E(Y))  (Emerson–Lei).

        Chaotic iteration: Z is narrowed by each goal's μY as soon as it is computed (each
        narrowing keeps the greatest fixpoint, so the limit is the same); it stops when a
        whole round of goals leaves Z as it is."""
        ctx = self.ctx
        z = domain
        stable = 0  # goals in a row whose μY did not narrow Z
        i = 0
        while stable < len(fair) and z != ctx.false:
            y = self.attractor(edges, fair[i], z)[-1]
            if y == z:
                stable += 1
            else:
                stable = 0
                z = y
            i = (i + 1) % len(fair)
        return z

    def check_liveness(self) -> None:
        for j in range(self.n):
            if self.full():
                return
            edges, domain = self.fair_steps(j)
            fair = self.env_fairness(edges)
            z = self.fair_set(edges, domain, fair)
            if z == self.ctx.false:
                continue
            current = self.pick_state(z)
            cycle = self.lasso(edges, z, fair, current)
            names = tuple(i.describe for i in self.sys.env_goals if i.node != self.ctx.true)
            shown = f"{len(cycle)} state{'s' if len(cycle) != 1 else ''}"
            self.add(
                SymbolicViolation(
                    "liveness",
                    f"a run that keeps every assumption can pursue goal {self.goal_text(j)} "
                    f"forever without reaching it, e.g. from {self.show(current)}"
                    + (f" (a fair cycle of {shown})" if cycle else ""),
                    (self.goal_text(j), *names),
                    j,
                    SymbolicWitness(
                        state=self.values(current),
                        view=view_valuation(self.spec, current),
                        goal=j,
                        cycle=tuple(self.values(v) for v in cycle),
                    ),
                )
            )

    def lasso(
        self,
        edges: Node,
        z: Node,
        fair: list[tuple[Node | None, Node | None]],
        start: dict[str, int],
    ) -> list[dict[str, int]]:
        """A cycle inside the fair set ``z``, reached from ``start``, through a step of every
        environment goal (empty if none is found within :data:`LASSO_STEPS` steps): from
        each state the walk descends the goal's attractor layers, goal after goal; the
        walk is deterministic, so the states that begin a round of goals repeat."""
        ctx = self.ctx
        rings = [self.attractor(edges, goal, z) for goal in fair]

        def step(state: dict[str, int], steps: Node, target: Node) -> dict[str, int]:
            here = ctx.restrict(steps, ctx.minterm(state)) & ctx.prime(target)
            nxt = ctx.pick(here, self.names, next=True)
            assert nxt is not None, "a state of the fair set has a fair step"
            return {n: nxt[n] for n in self.names}

        path: list[dict[str, int]] = [start]
        rounds: dict[Valuation, int] = {self.values(start): 0}
        state = start
        while len(path) < LASSO_STEPS:
            for (states, steps), layers in zip(fair, rings, strict=True):
                while True:
                    cube = ctx.minterm(state)
                    k = next(k for k, layer in enumerate(layers) if ctx.holds(layer, cube))
                    if k == 0:
                        target = z if states is None else z & states
                        state = step(state, edges if steps is None else steps, target)
                        path.append(state)
                        break
                    state = step(state, edges, layers[k - 1])
                    path.append(state)
            key = self.values(state)
            if key in rounds:
                return path[rounds[key] : -1]
            rounds[key] = len(path) - 1
        return []


def verify_symbolic(
    controller: SymbolicController, *, max_violations: int = 20
) -> SymbolicVerificationResult:
    """Prove that the symbolic controller implements its spec (see the module docstring);
    the result lists every violation found (at most ``max_violations``) with a witness."""
    start = time.perf_counter()
    if max_violations < 1:
        raise SymbolicVerificationError("max_violations must be at least 1")
    if not isinstance(controller, SymbolicController):
        raise SymbolicVerificationError(
            f"verify_symbolic needs a SymbolicController, not {type(controller).__name__}"
        )
    if controller.semantics not in ("slugs", "robotics"):
        raise SymbolicVerificationError(
            f"unknown semantics {controller.semantics!r}; expected 'slugs' or 'robotics'"
        )
    n = len(controller.goals)
    if n == 0 or len(controller.moves) != n or len(controller.goal_has_next) != n:
        raise SymbolicVerificationError(
            f"the controller has {len(controller.moves)} move relations, {n} goals and "
            f"{len(controller.goal_has_next)} goal kinds; they must be as many, and at least one"
        )
    ctx = controller.context
    variables = tuple(v.name for v in controller.spec.variables)
    if tuple(v.name for v in ctx.variables) != variables:
        raise SymbolicVerificationError("the controller's context holds other variables")
    if set(ctx.bdd.vars) != set(ctx.current_bits) | set(ctx.next_bits):
        raise SymbolicVerificationError("the controller's manager holds other BDD variables")
    cudd = load_cudd()
    per_goal = tuple(int(cudd.count_nodes([m])) for m in controller.moves)
    total = int(cudd.count_nodes(list(controller.moves)))
    expected = max(1, len(controller.spec.sys_liveness))
    previous = ctx.set_dynamic_reordering(False)
    try:
        if ctx.exist(ctx.next_bits, controller.initial) != controller.initial:
            raise SymbolicVerificationError("the controller's initial states mention next values")
        verifier = _Verifier(controller, max_violations)
        if expected != n:
            verifier.add(
                SymbolicViolation(
                    "goal-mismatch",
                    f"the controller pursues {n} goals but the spec has {expected} liveness "
                    "guarantees",
                )
            )
        else:
            verifier.run()
    finally:
        ctx.set_dynamic_reordering(previous)
    violations = tuple(verifier.violations)
    return SymbolicVerificationResult(
        ok=not violations,
        violations=violations,
        checked=CHECKS if expected == n else (),
        move_nodes=total,
        goal_move_nodes=per_goal,
        goals=n,
        env_goals=max(1, len(controller.spec.env_liveness)),
        seconds=time.perf_counter() - start,
        phases=tuple(verifier.phases),
        warnings=tuple(verifier.warnings),
    )
