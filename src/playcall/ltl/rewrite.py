"""General rewrites of formulas: a :class:`Transformer` base and the rewrites built on it.

:class:`Transformer` is modelled on lark's ``visitors.Transformer``: it rewrites a
formula bottom-up, one method per node type. ``transform(f)`` first transforms the
children of ``f``, then calls the method named for the type of ``f`` (``var``, ``not_``,
``and_``, ..., ``compare``) with the node rebuilt from the new children, and the method's
result replaces the node. Every method returns its node unchanged by default, so a rewrite
overrides only the node types it changes. A rewrite that must see a node *before* its
children (to stop descending there, or to rewrite them in another context) overrides
:meth:`Transformer.transform` for that node type and calls ``super().transform`` for the
others (:func:`push_next` does so for ``Next``). Comparisons are leaves: their integer
terms are not formulas.

The rewrites know nothing of a specification's variables (the layer above, which does,
adds its own: :mod:`playcall.export._lower`):

* :func:`map_children` -- a node with a function applied to each child;
* :func:`expand_exactly_one` -- ``one(a1, ..., an)`` as a disjunction of conjunctions;
* :func:`push_next` / :func:`make_next` -- next operators moved down to the variables;
* :func:`map_compares` -- every comparison replaced by a function of it;
* :func:`prime_term` -- an integer term over next values;
* :func:`rename` -- every proposition and integer variable renamed by a mapping.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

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
    IntVar,
    Next,
    Not,
    Or,
    Term,
    Var,
    conj,
    disj,
    neg,
)

__all__ = [
    "Transformer",
    "expand_exactly_one",
    "make_next",
    "map_children",
    "map_compares",
    "prime_term",
    "push_next",
    "rename",
]


class Transformer:
    """A bottom-up rewrite of formulas, one method per node type (see the module
    docstring). Subclasses override the methods of the node types they change."""

    def transform(self, f: Formula) -> Formula:
        """``f`` rewritten: its children first, then ``f`` itself."""
        if isinstance(f, Var):
            return self.var(f)
        if isinstance(f, Const):
            return self.const(f)
        if isinstance(f, Compare):
            return self.compare(f)
        if isinstance(f, Not):
            arg = self.transform(f.arg)
            return self.not_(f if arg is f.arg else Not(arg))
        if isinstance(f, And | Or | ExactlyOne):
            args = tuple(self.transform(a) for a in f.args)
            same = all(new is old for new, old in zip(args, f.args, strict=True))
            if isinstance(f, And):
                return self.and_(f if same else And(args))
            if isinstance(f, Or):
                return self.or_(f if same else Or(args))
            return self.exactly_one(f if same else ExactlyOne(args))
        if isinstance(f, Implies | Iff):
            left, right = self.transform(f.left), self.transform(f.right)
            same = left is f.left and right is f.right
            if isinstance(f, Implies):
                return self.implies(f if same else Implies(left, right))
            return self.iff(f if same else Iff(left, right))
        if isinstance(f, Next | Always | Eventually):
            arg = self.transform(f.arg)
            if isinstance(f, Next):
                return self.next_(f if arg is f.arg else Next(arg))
            if isinstance(f, Always):
                return self.always(f if arg is f.arg else Always(arg))
            return self.eventually(f if arg is f.arg else Eventually(arg))
        raise TypeError(f"not a formula node: {f!r}")

    __call__ = transform

    def var(self, f: Var) -> Formula:
        return f

    def const(self, f: Const) -> Formula:
        return f

    def compare(self, f: Compare) -> Formula:
        return f

    def not_(self, f: Not) -> Formula:
        return f

    def and_(self, f: And) -> Formula:
        return f

    def or_(self, f: Or) -> Formula:
        return f

    def implies(self, f: Implies) -> Formula:
        return f

    def iff(self, f: Iff) -> Formula:
        return f

    def exactly_one(self, f: ExactlyOne) -> Formula:
        return f

    def next_(self, f: Next) -> Formula:
        return f

    def always(self, f: Always) -> Formula:
        return f

    def eventually(self, f: Eventually) -> Formula:
        return f


def map_children(f: Formula, fn: Callable[[Formula], Formula]) -> Formula:
    """``f`` with ``fn`` applied to each of its children (one level; leaves unchanged)."""
    if isinstance(f, Not):
        return Not(fn(f.arg))
    if isinstance(f, And):
        return And(tuple(fn(a) for a in f.args))
    if isinstance(f, Or):
        return Or(tuple(fn(a) for a in f.args))
    if isinstance(f, Implies):
        return Implies(fn(f.left), fn(f.right))
    if isinstance(f, Iff):
        return Iff(fn(f.left), fn(f.right))
    if isinstance(f, ExactlyOne):
        return ExactlyOne(tuple(fn(a) for a in f.args))
    if isinstance(f, Next):
        return Next(fn(f.arg))
    if isinstance(f, Always):
        return Always(fn(f.arg))
    if isinstance(f, Eventually):
        return Eventually(fn(f.arg))
    return f


class _ExpandExactlyOne(Transformer):
    def exactly_one(self, f: ExactlyOne) -> Formula:
        args = f.args
        return disj(
            conj([a, *(neg(b) for j, b in enumerate(args) if j != i)]) for i, a in enumerate(args)
        )


_EXPAND_EXACTLY_ONE = _ExpandExactlyOne()


def expand_exactly_one(f: Formula) -> Formula:
    """``one(a1, ..., an)`` as ⋁_i (a_i ∧ ⋀_{j≠i} ¬a_j), everywhere in ``f``."""
    return _EXPAND_EXACTLY_ONE.transform(f)


class _PushNext(Transformer):
    """Next operators moved to the variables; ``under``: inside a next operator."""

    def __init__(self, under: bool) -> None:
        self.under = under

    def transform(self, f: Formula) -> Formula:
        if isinstance(f, Next):  # its operand is read one step later
            return _PUSH_UNDER_NEXT.transform(f.arg)
        return super().transform(f)

    def var(self, f: Var) -> Formula:
        return Next(f) if self.under else f

    def compare(self, f: Compare) -> Formula:
        if not self.under:
            return f
        return Compare(f.op, prime_term(f.left), prime_term(f.right))


_PUSH_NEXT = _PushNext(False)
_PUSH_UNDER_NEXT = _PushNext(True)


def push_next(f: Formula, under: bool = False) -> Formula:
    """Move every next operator down to the variables: afterwards ``Next`` only wraps a
    ``Var`` and next values of integers are primed ``IntVar`` terms. ``Next(true)`` is
    ``true``. ``under``: ``f`` is itself under a next operator. (Expand ``one(...)``
    first or not: it is pushed into too.)"""
    return (_PUSH_UNDER_NEXT if under else _PUSH_NEXT).transform(f)


def make_next(f: Formula) -> Formula:
    """◯f with the next operator pushed to the variables."""
    return push_next(f, True)


def prime_term(t: Term) -> Term:
    """``t`` over next values: every integer variable primed."""
    if isinstance(t, IntVar):
        return IntVar(t.name, True)
    if isinstance(t, Arith):
        return Arith(t.op, prime_term(t.left), prime_term(t.right))
    return t


class _MapCompares(Transformer):
    def __init__(self, fn: Callable[[Compare], Formula]) -> None:
        self.fn = fn

    def compare(self, f: Compare) -> Formula:
        return self.fn(f)


def map_compares(f: Formula, fn: Callable[[Compare], Formula]) -> Formula:
    """``f`` with every comparison ``c`` replaced by ``fn(c)``."""
    return _MapCompares(fn).transform(f)


def _rename_term(t: Term, mapping: Mapping[str, str]) -> Term:
    if isinstance(t, IntVar):
        return IntVar(mapping.get(t.name, t.name), t.primed)
    if isinstance(t, Arith):
        return Arith(t.op, _rename_term(t.left, mapping), _rename_term(t.right, mapping))
    return t


class _Rename(Transformer):
    def __init__(self, mapping: Mapping[str, str]) -> None:
        self.mapping = mapping

    def var(self, f: Var) -> Formula:
        return Var(self.mapping.get(f.name, f.name))

    def compare(self, f: Compare) -> Formula:
        return Compare(
            f.op, _rename_term(f.left, self.mapping), _rename_term(f.right, self.mapping)
        )


def rename(f: Formula, mapping: Mapping[str, str]) -> Formula:
    """``f`` with every proposition and integer variable named in ``mapping`` renamed
    (the others kept)."""
    return _Rename(mapping).transform(f) if mapping else f
