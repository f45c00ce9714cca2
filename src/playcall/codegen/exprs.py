"""Safety formulas as C and Python boolean expressions over valuation arrays.

A valuation is an array indexed by the variable's position in ``spec.variables`` (booleans
0/1, enumerations the value's index, integers their value); ``c`` is the current
valuation and ``n`` the next one. The semantics are those of
:func:`playcall.spec.evaluate.holds_safety`: a proposition naming an enumeration value
(``R_BC``) is ``var == index``, any other proposition is ``var != 0``, and a body without
next operators is an invariant, checked on the next valuation (so both ``c`` and ``n``
become ``n``).
"""

from __future__ import annotations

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
    has_next,
)
from playcall.spec.evaluate import EnumTable
from playcall.spec.model import GR1Spec

INT_LIMIT = 2**30  # constants and domain bounds must stay well inside int32


class CodegenError(PlaycallError):
    """The controller cannot be turned into code (unsupported formula, too large a space)."""


class _Render:
    def __init__(self, spec: GR1Spec, language: str) -> None:
        self.language = language
        self.positions = {v.name: i for i, v in enumerate(spec.variables)}
        self.enums = EnumTable(spec).values

    def source(self, under_next: bool, invariant: bool) -> str:
        return "n" if (under_next or invariant) else "c"

    def position(self, name: str) -> int:
        if name not in self.positions:
            raise CodegenError(f"the formula mentions '{name}', which is not a variable")
        return self.positions[name]

    def term(self, node: Term, under_next: bool, invariant: bool) -> str:
        if isinstance(node, IntConst):
            if abs(node.value) >= INT_LIMIT:
                raise CodegenError(f"integer constant {node.value} is too large for int32")
            return f"({node.value})" if node.value < 0 else str(node.value)
        if isinstance(node, IntVar):
            src = self.source(node.primed or under_next, invariant)
            return f"{src}[{self.position(node.name)}]"
        if isinstance(node, Arith):
            left = self.term(node.left, under_next, invariant)
            right = self.term(node.right, under_next, invariant)
            return f"({left} {node.op} {right})"
        raise CodegenError(f"cannot generate code for the term {type(node).__name__}")

    def formula(self, node: Formula, under_next: bool, invariant: bool) -> str:
        c = self.language == "c"
        if isinstance(node, Const):
            if c:
                return "1" if node.value else "0"
            return "True" if node.value else "False"
        if isinstance(node, Var):
            src = self.source(under_next, invariant)
            if node.name in self.enums:
                var, index = self.enums[node.name]
                return f"({src}[{self.position(var)}] == {index})"
            return f"({src}[{self.position(node.name)}] != 0)"
        if isinstance(node, Not):
            arg = self.formula(node.arg, under_next, invariant)
            return f"(!{arg})" if c else f"(not {arg})"
        if isinstance(node, And | Or):
            args = [self.formula(a, under_next, invariant) for a in node.args]
            if c:
                op = " && " if isinstance(node, And) else " || "
            else:
                op = " and " if isinstance(node, And) else " or "
            return "(" + op.join(args) + ")"
        if isinstance(node, Implies):
            left = self.formula(node.left, under_next, invariant)
            right = self.formula(node.right, under_next, invariant)
            return f"(!{left} || {right})" if c else f"((not {left}) or {right})"
        if isinstance(node, Iff):
            left = self.formula(node.left, under_next, invariant)
            right = self.formula(node.right, under_next, invariant)
            return f"((!{left}) == (!{right}))" if c else f"({left} == {right})"
        if isinstance(node, ExactlyOne):
            args = [self.formula(a, under_next, invariant) for a in node.args]
            return "((" + " + ".join(args) + ") == 1)"
        if isinstance(node, Next):
            if under_next:
                raise CodegenError("nested next operators are not a GR(1) formula")
            return self.formula(node.arg, True, invariant)
        if isinstance(node, Compare):
            left = self.term(node.left, under_next, invariant)
            right = self.term(node.right, under_next, invariant)
            op = "==" if node.op == "=" else node.op
            return f"({left} {op} {right})"
        raise CodegenError(
            f"cannot generate code for {type(node).__name__} (only state and transition "
            "formulas appear in safety parts)"
        )


def safety_expression(formula: Formula, spec: GR1Spec, language: str) -> str:
    """A stored safety body as an expression over ``c`` and ``n`` in ``language``
    (``"c"`` or ``"python"``)."""
    render = _Render(spec, language)
    return render.formula(formula, False, invariant=not has_next(formula))
