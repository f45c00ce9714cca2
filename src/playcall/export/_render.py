"""An infix printer for the exporters' dialects, built on :mod:`playcall.ltl.printers`.

It reuses the precedence table (:class:`~playcall.ltl.printers.Prec`,
:func:`~playcall.ltl.printers.precedence`) and a :class:`~playcall.ltl.printers.Style`
for the symbols, and differs from :func:`playcall.ltl.printers.render` where the targets
differ from playcall's own grammar:

* Parenthesization is *conservative*: every binary subformula (precedence below
  ``Prec.PREFIX``) that is an operand of another operator is bracketed, even where the
  precedence table would not need it (an ``And`` under an ``Or``). The targets disagree
  with each other and with playcall on the relative precedence of ``->`` and ``<->``
  (TLSF gives them one level, right-associative; Spectra binds ``->`` loosest), so the
  printed text means the same in every one of them.
* ``slugs`` mode reproduces the reference benchmark files' style: every binary operator
  in brackets (the outermost too), chains nested to the left, ``!(...)`` around every
  negated operand.
* Next values: the input must have its next operators on variables only (see
  :func:`playcall.ltl.rewrite.push_next`); ``next_var`` prints them (``x'``,
  ``next(x)``, ``X x``). Primed integer terms use the same function.
* ``compare`` may override how a comparison prints (Spectra's enum literals).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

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
from playcall.ltl.printers import Prec, Style, precedence

__all__ = ["Dialect", "render"]


@dataclass(frozen=True)
class Dialect:
    style: Style
    name: Callable[[str], str]
    next_var: Callable[[str], str]
    slugs: bool = False
    compare: Callable[[Compare], str | None] | None = None


def render(f: Formula, d: Dialect, top: bool = True) -> str:
    """``f`` in dialect ``d``. ``top``: ``f`` is the whole formula (not an operand), whose
    outer brackets are omitted except in slugs mode."""
    text = _render(f, d)
    if d.slugs or top or precedence(f) >= Prec.PREFIX:
        return text
    return f"({text})"


def _render(f: Formula, d: Dialect) -> str:
    s = d.style
    if isinstance(f, Const):
        return s.true if f.value else s.false
    if isinstance(f, Var):
        return d.name(f.name)
    if isinstance(f, Next):
        if not isinstance(f.arg, Var):
            raise ValueError("next operators must be pushed to the variables first")
        return d.next_var(d.name(f.arg.name))
    if isinstance(f, Not):
        inner = render(f.arg, d, top=False)
        if d.slugs or isinstance(f.arg, Compare):
            return f"{s.not_}({inner})"
        return s.not_ + inner
    if isinstance(f, And | Or):
        op = s.and_ if isinstance(f, And) else s.or_
        if d.slugs:  # left-nested pairs, each in brackets
            text = render(f.args[0], d, top=False)
            for arg in f.args[1:]:
                text = f"({text}{op}{render(arg, d, top=False)})"
            return text
        return op.join(render(a, d, top=False) for a in f.args)
    if isinstance(f, Implies | Iff):
        op = s.implies if isinstance(f, Implies) else s.iff
        text = render(f.left, d, top=False) + op + render(f.right, d, top=False)
        return f"({text})" if d.slugs else text
    if isinstance(f, Compare):
        if d.compare is not None:
            custom = d.compare(f)
            if custom is not None:
                return custom
        return _term(f.left, d) + s.compare_op(f.op) + _term(f.right, d)
    if isinstance(f, ExactlyOne):
        raise ValueError("expand one(...) before printing for an export target")
    raise ValueError(f"cannot print {type(f).__name__} for an export target")


def _term(t: Term, d: Dialect) -> str:
    if isinstance(t, IntConst):
        return str(t.value)
    if isinstance(t, IntVar):
        name = d.name(t.name)
        return d.next_var(name) if t.primed else name
    if isinstance(t, Arith):
        op = d.style.plus if t.op == "+" else d.style.minus
        return f"({_term(t.left, d)}{op}{_term(t.right, d)})"
    raise ValueError(f"cannot print the term {t!r}")
