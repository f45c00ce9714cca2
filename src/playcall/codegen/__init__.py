"""playcall.codegen: a controller as C99 or dependency-free Python code (docs/codegen.md).

:func:`generate` writes the files; :func:`render` returns their text. Each language is a
:class:`~playcall.codegen.target.Target` in :data:`TARGETS`, rendering one
:class:`~playcall.codegen.target.Program` (the plan and the ``bdd`` mode's node table,
computed once for every language). The controller is
an explicit :class:`~playcall.controller.model.Controller` or a
:class:`~playcall.controller.symbolic.SymbolicController` (what
:func:`playcall.controller.jsonio.load_controller` returns), in one of two modes:

* ``table``: the explicit machine as constant tables (per state the valuation, the
  successors by input key, dense or sorted for binary search); a symbolic controller
  needs its explicit machine (``controller.explicit``) for it;
* ``bdd``: the strategy's next-value functions as BDDs over (current valuation, goal
  counter, next inputs), walked from a constant node table by a bounded loop. From an
  explicit machine they are built from its transitions; from a symbolic controller from
  its BDDs alone (:mod:`playcall.codegen.symbolic`), without enumerating any state.

Both languages reproduce the executor exactly (outputs, goal counters, assumption
violations, safe fallback and resynchronisation): :class:`playcall.runtime.executor.
Executor` for an explicit machine (state ids included), :class:`playcall.runtime.symbolic.
SymbolicExecutor` for the symbolic mode of a symbolic controller (which has no state ids:
``state`` is 0 under the controller, -1 in fallback).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Literal

from playcall.codegen.c import C
from playcall.codegen.exprs import CodegenError
from playcall.codegen.names import prefix_for
from playcall.codegen.plan import Layout, Mode
from playcall.codegen.python import PYTHON
from playcall.codegen.target import Program, Target, make_program
from playcall.controller.symbolic import AnyController
from playcall.files import write_atomic

Progress = Callable[[str], None]

Language = Literal["c", "python"]

TARGETS: dict[str, Target] = {target.name: target for target in (C, PYTHON)}
"""The code generation targets by name (``--lang``)."""

__all__ = [
    "TARGETS",
    "CodegenError",
    "Language",
    "Layout",
    "Mode",
    "Program",
    "Target",
    "generate",
    "render",
]


def _check_prefix(prefix: str) -> str:
    cleaned = prefix_for(prefix)
    if cleaned != prefix:
        raise CodegenError(
            f"'{prefix}' is not a valid prefix (lower-case letters, digits and _); "
            f"'{cleaned}' would be"
        )
    return prefix


def render(
    controller: AnyController,
    lang: Language,
    *,
    mode: Mode = "table",
    prefix: str = "playcall",
    layout: Layout = "auto",
    progress: Progress | None = None,
) -> dict[str, str]:
    """The generated files as ``{file name: text}``: ``{prefix}.h`` and ``{prefix}.c`` for
    C, ``{prefix}.py`` for Python. ``progress`` receives short notes while the symbolic
    mode builds its BDDs."""
    target = TARGETS.get(lang)
    if target is None:
        raise CodegenError(f"unknown language '{lang}' (use {' or '.join(TARGETS)})")
    prefix = _check_prefix(prefix)
    program = make_program(controller, mode=mode, prefix=prefix, layout=layout, progress=progress)
    return target.render(program)


def generate(
    controller: AnyController,
    lang: Language,
    outdir: str | Path,
    *,
    mode: Mode = "table",
    prefix: str = "playcall",
    layout: Layout = "auto",
    progress: Progress | None = None,
) -> tuple[Path, ...]:
    """Write the code for ``controller`` into ``outdir`` (created if needed) and return the
    paths written. Raises :class:`CodegenError` for an unknown language, mode or layout,
    an invalid prefix, a controller that cannot be encoded, or a symbolic controller
    without its explicit machine in the table mode."""
    files = render(controller, lang, mode=mode, prefix=prefix, layout=layout, progress=progress)
    directory = Path(outdir)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in files.items():
        written.append(write_atomic(directory / name, text))  # never half a file
    return tuple(written)
