"""One contract for the code generation targets.

A target (C99 in :mod:`playcall.codegen.c`, Python in :mod:`playcall.codegen.python`) is
a :class:`Target`: given a :class:`Program` (the controller's :class:`~playcall.codegen.
plan.Plan`, the ``bdd`` mode's node table and the identifier prefix) it returns the text
of its files. :func:`make_program` computes the program once, whatever the language;
:func:`playcall.codegen.render` and :func:`playcall.codegen.generate` look the target up
in :data:`playcall.codegen.TARGETS` by name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from playcall.codegen.bdd import BddTable, build_bdd_table
from playcall.codegen.plan import Layout, Mode, Plan, make_plan
from playcall.codegen.symbolic import SymbolicTable, build_symbolic_table
from playcall.controller.symbolic import AnyController

__all__ = ["Program", "Target", "make_program"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Program:
    """What every target writes its code from. ``table`` is the node table of the ``bdd``
    mode (a :class:`BddTable` from an explicit machine, a :class:`SymbolicTable` from a
    symbolic controller's BDDs), ``None`` in the ``table`` mode; ``prefix`` names the
    files and prefixes the C identifiers."""

    plan: Plan
    table: BddTable | SymbolicTable | None
    prefix: str


class Target(Protocol):
    """A language a controller is generated in (``playcall codegen --lang NAME``)."""

    name: str

    def render(self, program: Program) -> dict[str, str]:
        """The generated files as ``{file name: text}``."""
        ...


def make_program(
    controller: AnyController,
    *,
    mode: Mode,
    prefix: str,
    layout: Layout,
    progress: Progress | None = None,
) -> Program:
    """The plan of ``controller`` and, in the ``bdd`` mode, its node table (``progress``
    receives short notes while the symbolic builder works)."""
    plan = make_plan(controller, mode=mode, layout=layout)
    table: BddTable | SymbolicTable | None = None
    if plan.mode == "bdd" and plan.symbolic is not None:
        table = build_symbolic_table(plan.symbolic, progress)
    elif plan.mode == "bdd":
        table = build_bdd_table(plan)
    return Program(plan, table, prefix)
