"""Translation of formula ASTs (:mod:`playcall.ltl.ast`) into BDDs.

Propositions and values
-----------------------
* ``Var(p)`` for a boolean variable is its bit; for the name of an enum value (``R_BC`` of
  the enum variable ``region``) it is ``region = index(R_BC)``. A variable name takes
  precedence over a value name. Integer and enum variables are not propositions.
* ``Next(f)`` translates ``f`` over next (primed) bits; ``IntVar(x, primed=True)`` is
  ``x'``. Next inside next is rejected (GR(1) relations span one step).
* ``ExactlyOne(a1, ..., an)`` is encoded exactly with two accumulators (``none`` = no
  argument so far, ``one`` = exactly one so far): n steps of
  ``one := (one ∧ ¬a) ∨ (none ∧ a)``, ``none := none ∧ ¬a``. When the arguments are
  distinct values of one enum variable it is their disjunction (the encoding makes the
  values exclusive; if they are all the values, this is the range constraint, i.e. true
  within the domain).
* Temporal operators G and F are not state or step formulas and are rejected here (the
  game builder strips the ``G`` of a safety formula and the ``G F`` of a liveness one).

Integer terms
-------------
A term is an exact integer (no wrap-around, no saturation): a two's complement bit vector
of BDDs plus a Python integer offset, ``value = signed(bits) + offset``. Constants are
pure offsets, a variable is its unsigned bits with a zero sign bit and offset ``low``, so
``x = 3``, ``region' = region`` or ``x' <= x + 1`` never build an adder for their
constants. ``+`` and ``-`` are ripple-carry adders over BDDs, one bit wider than their
widest operand. A comparison ``a ⋈ b`` becomes ``signed(d) ⋈ K`` for ``d = a - b`` (no
subtraction when both sides have the same offset and the operator is ``=``/``!=``: then
the sign-extended bits are compared pairwise); comparing a bit vector with a constant is a
linear chain of BDD operations from the least significant bit up. Booleans inside terms
count as 0/1; an enum value name inside a term is its index.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from playcall.errors import PlaycallError
from playcall.ltl.ast import (
    And,
    Arith,
    Compare,
    Const,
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
)
from playcall.symbolic.backend import Node
from playcall.symbolic.context import SymbolicContext, VarEncoding, unsigned_less_than

__all__ = ["FormulaEncoder", "FormulaError"]


class FormulaError(PlaycallError):
    """A formula the engine cannot translate (unknown name, type error, nested next ...).

    The game builder turns it into an :class:`playcall.errors.InputError` located at the
    formula's provenance."""

    def __init__(self, message: str, *, fix: str = "", code: str = "invalid-formula") -> None:
        super().__init__(message)
        self.message = message
        self.fix = fix
        self.code = code


@dataclass(slots=True)
class _Int:
    """An exact integer term: ``signed(bits) + offset``; ``bits`` least significant first,
    two's complement (the last bit is the sign); ``[]`` is 0."""

    bits: list[Node]
    offset: int


class FormulaEncoder:
    """Translates formulas over a context's variables into BDDs, with a cache of results
    keyed by node identity (shared subformulas are translated once) and of atoms."""

    def __init__(self, ctx: SymbolicContext) -> None:
        self.ctx = ctx
        self._values: dict[str, tuple[VarEncoding, int]] = {}
        for var in ctx.variables:
            if var.kind == "enum":
                for index, value in enumerate(var.values):
                    if not ctx.has_variable(value):
                        self._values.setdefault(value, (ctx.encoding(var.name), index))
        self._memo: dict[tuple[int, bool], tuple[Formula, Node]] = {}
        self._atoms: dict[tuple[object, bool], Node] = {}

    def clear_cache(self) -> None:
        """Drop the per-subformula cache (keeps the atom cache)."""
        self._memo.clear()

    def enum_value(self, name: str) -> tuple[VarEncoding, int] | None:
        return self._values.get(name)

    # --- formulas -------------------------------------------------------------

    def encode(self, formula: Formula, *, next: bool = False) -> Node:
        """The BDD of ``formula`` (over next bits if ``next``)."""
        return self._enc(formula, next)

    def _enc(self, f: Formula, nxt: bool) -> Node:
        key = (id(f), nxt)
        hit = self._memo.get(key)
        if hit is not None:
            return hit[1]
        result = self._enc_node(f, nxt)
        self._memo[key] = (f, result)
        return result

    def _enc_node(self, f: Formula, nxt: bool) -> Node:
        ctx = self.ctx
        if isinstance(f, Var):
            return self._proposition(f.name, nxt)
        if isinstance(f, Not):
            return ~self._enc(f.arg, nxt)
        if isinstance(f, And):
            acc = ctx.true
            for arg in f.args:
                acc = acc & self._enc(arg, nxt)
                if acc == ctx.false:
                    break
            return acc
        if isinstance(f, Or):
            acc = ctx.false
            for arg in f.args:
                acc = acc | self._enc(arg, nxt)
                if acc == ctx.true:
                    break
            return acc
        if isinstance(f, Implies):
            return self._enc(f.left, nxt).implies(self._enc(f.right, nxt))
        if isinstance(f, Iff):
            return self._enc(f.left, nxt).equiv(self._enc(f.right, nxt))
        if isinstance(f, Const):
            return ctx.true if f.value else ctx.false
        if isinstance(f, Next):
            if nxt:
                raise FormulaError(
                    "next inside next: GR(1) relations relate one step to the next",
                    fix="remove the inner X / prime",
                    code="nested-next",
                )
            return self._enc(f.arg, True)
        if isinstance(f, Compare):
            key = (f, nxt)
            node = self._atoms.get(key)
            if node is None:
                node = self._compare(f, nxt)
                self._atoms[key] = node
            return node
        if isinstance(f, ExactlyOne):
            return self._exactly_one(f, nxt)
        kind = type(f).__name__
        raise FormulaError(
            f"temporal operator {kind} inside a state or step formula",
            fix="GR(1) parts are stored without G/F: safety bodies, liveness bodies",
            code="temporal-operator",
        )

    def _proposition(self, name: str, nxt: bool) -> Node:
        key = (name, nxt)
        node = self._atoms.get(key)
        if node is not None:
            return node
        ctx = self.ctx
        if ctx.has_variable(name):
            enc = ctx.encoding(name)
            if enc.variable.kind != "bool":
                raise FormulaError(
                    f"{enc.variable.kind} variable {name!r} used as a proposition",
                    fix=f"compare it with a value, e.g. `{name} = {enc.low}`",
                    code="type-error",
                )
            node = ctx.var(enc.next_bits[0] if nxt else enc.bits[0])
        else:
            value = self._values.get(name)
            if value is None:
                raise FormulaError(
                    f"unknown proposition {name!r}",
                    fix="declare it as a variable or use a value of an enum variable",
                    code="unknown-name",
                )
            enc, index = value
            node = ctx.value_cube(enc.name, enc.low + index, next=nxt)
        self._atoms[key] = node
        return node

    def _exactly_one(self, f: ExactlyOne, nxt: bool) -> Node:
        ctx = self.ctx
        enums: set[str] = set()
        indices: list[int] = []
        for arg in f.args:
            if not isinstance(arg, Var) or ctx.has_variable(arg.name):
                break
            value = self._values.get(arg.name)
            if value is None:
                break
            enums.add(value[0].name)
            indices.append(value[1])
        else:
            if len(enums) == 1 and len(set(indices)) == len(indices):
                name = enums.pop()
                low = ctx.encoding(name).low
                return ctx.disj(ctx.value_cube(name, low + k, next=nxt) for k in indices)
        none = ctx.true
        one = ctx.false
        for arg in f.args:
            a = self._enc(arg, nxt)
            one = (one & ~a) | (none & a)
            none = none & ~a
        return one

    # --- integer terms ----------------------------------------------------------

    def _term(self, t: Term, nxt: bool) -> _Int:
        ctx = self.ctx
        if isinstance(t, IntConst):
            return _Int([], t.value)
        if isinstance(t, IntVar):
            if ctx.has_variable(t.name):
                if t.primed and nxt:
                    raise FormulaError(
                        f"{t.name}' inside next", fix="remove one prime", code="nested-next"
                    )
                enc = ctx.encoding(t.name)
                bits = enc.next_bits if (t.primed or nxt) else enc.bits
                if enc.variable.kind == "bool":
                    return _Int([ctx.var(bits[0]), ctx.false], 0)
                lsb_first = [ctx.var(b) for b in reversed(bits)]
                if lsb_first:
                    lsb_first.append(ctx.false)
                return _Int(lsb_first, enc.low)
            value = self._values.get(t.name)
            if value is not None:
                return _Int([], value[1])
            raise FormulaError(
                f"unknown integer variable or value {t.name!r}",
                fix="declare the variable, or use a value of an enum variable",
                code="unknown-name",
            )
        if isinstance(t, Arith):
            left = self._term(t.left, nxt)
            right = self._term(t.right, nxt)
            if t.op == "+":
                return _Int(self._add(left.bits, right.bits), left.offset + right.offset)
            return _Int(self._sub(left.bits, right.bits), left.offset - right.offset)
        raise FormulaError(f"unsupported term {t!r}", code="invalid-term")

    @staticmethod
    def _extend(bits: Sequence[Node], width: int, zero: Node) -> list[Node]:
        sign = bits[-1] if bits else zero
        return [*bits, *([sign] * (width - len(bits)))]

    def _add(self, a: list[Node], b: list[Node], carry_in: bool = False) -> list[Node]:
        if not b and not carry_in:
            return list(a)
        if not a and not carry_in:
            return list(b)
        ctx = self.ctx
        width = max(len(a), len(b)) + 1
        a = self._extend(a, width, ctx.false)
        b = self._extend(b, width, ctx.false)
        carry = ctx.true if carry_in else ctx.false
        out: list[Node] = []
        for x, y in zip(a, b, strict=True):
            xy = ctx.xor(x, y)
            out.append(ctx.xor(xy, carry))
            carry = (x & y) | (carry & xy)
        return out

    def _sub(self, a: list[Node], b: list[Node]) -> list[Node]:
        if not b:
            return list(a)
        ctx = self.ctx
        width = max(len(a), len(b)) + 1
        a = self._extend(a, width, ctx.false)
        b = self._extend(b, width, ctx.false)
        return self._add(a, [~x for x in b], carry_in=True)[:width]

    def _compare(self, f: Compare, nxt: bool) -> Node:
        ctx = self.ctx
        left = self._term(f.left, nxt)
        right = self._term(f.right, nxt)
        op = f.op
        if op in ("=", "!=") and left.bits and right.bits and left.offset == right.offset:
            width = max(len(left.bits), len(right.bits))
            a = self._extend(left.bits, width, ctx.false)
            b = self._extend(right.bits, width, ctx.false)
            eq = ctx.conj(x.equiv(y) for x, y in zip(a, b, strict=True))
            return eq if op == "=" else ~eq
        bits = self._sub(left.bits, right.bits)
        k = right.offset - left.offset  # signed(bits) ⋈ k
        if op == "=":
            return self._eq_const(bits, k)
        if op == "!=":
            return ~self._eq_const(bits, k)
        if op == "<":
            return self._lt_const(bits, k)
        if op == "<=":
            return self._lt_const(bits, k + 1)
        if op == ">":
            return ~self._lt_const(bits, k + 1)
        if op == ">=":
            return ~self._lt_const(bits, k)
        raise FormulaError(f"unknown comparison {op!r}", code="invalid-term")

    def _eq_const(self, bits: Sequence[Node], k: int) -> Node:
        ctx = self.ctx
        w = len(bits)
        if w == 0:
            return ctx.true if k == 0 else ctx.false
        if not -(1 << (w - 1)) <= k < (1 << (w - 1)):
            return ctx.false
        pattern = k & ((1 << w) - 1)
        node = ctx.true
        for i, bit in enumerate(bits):
            node = node & (bit if (pattern >> i) & 1 else ~bit)
        return node

    def _lt_const(self, bits: Sequence[Node], k: int) -> Node:
        """signed(bits) < k, via the biased representation (flip the sign bit)."""
        ctx = self.ctx
        w = len(bits)
        if w == 0:
            return ctx.true if k > 0 else ctx.false
        biased = [*bits[:-1], ~bits[-1]]
        return unsigned_less_than(ctx, biased, k + (1 << (w - 1)))
