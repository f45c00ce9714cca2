"""playcall.codegen: a controller as C99 or dependency-free Python code (docs/codegen.md).

:func:`generate` writes the files; :func:`render` returns their text. Both languages
reproduce :class:`playcall.runtime.executor.Executor` exactly (outputs, state ids, goal
counters, assumption violations, safe fallback and resynchronisation), in one of two
modes:

* ``table``: the explicit machine as constant tables (per state the valuation, the
  successors by input key, dense or sorted for binary search);
* ``bdd``: the strategy's next-value functions as BDDs over (current valuation, goal
  counter, next inputs), walked from a constant node table by a bounded loop.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

from playcall.codegen.exprs import CodegenError
from playcall.codegen.names import prefix_for
from playcall.codegen.plan import Layout, Mode, Plan, make_plan
from playcall.controller.model import Controller

if TYPE_CHECKING:
    from playcall.codegen.bdd import BddTable

Language = Literal["c", "python"]

__all__ = ["CodegenError", "Language", "Layout", "Mode", "generate", "render"]


def _check_prefix(prefix: str) -> str:
    cleaned = prefix_for(prefix)
    if cleaned != prefix:
        raise CodegenError(
            f"'{prefix}' is not a valid prefix (lower-case letters, digits and _); "
            f"'{cleaned}' would be"
        )
    return prefix


def render(
    controller: Controller,
    lang: Language,
    *,
    mode: Mode = "table",
    prefix: str = "playcall",
    layout: Layout = "auto",
) -> dict[str, str]:
    """The generated files as ``{file name: text}``: ``{prefix}.h`` and ``{prefix}.c`` for
    C, ``{prefix}.py`` for Python."""
    if lang not in ("c", "python"):
        raise CodegenError(f"unknown language '{lang}' (use c or python)")
    prefix = _check_prefix(prefix)
    plan = make_plan(controller, mode=mode, layout=layout)
    table = _bdd(plan)
    if lang == "c":
        from playcall.codegen.c import render_c

        header, source = render_c(plan, prefix, table)
        return {f"{prefix}.h": header, f"{prefix}.c": source}
    from playcall.codegen.python import render_python

    return {f"{prefix}.py": render_python(plan, table)}


def _bdd(plan: Plan) -> BddTable | None:
    if plan.mode != "bdd":
        return None
    from playcall.codegen.bdd import build_bdd_table

    return build_bdd_table(plan)


def generate(
    controller: Controller,
    lang: Language,
    outdir: str | Path,
    *,
    mode: Mode = "table",
    prefix: str = "playcall",
    layout: Layout = "auto",
) -> tuple[Path, ...]:
    """Write the code for ``controller`` into ``outdir`` (created if needed) and return the
    paths written. Raises :class:`CodegenError` for an unknown language, mode or layout,
    an invalid prefix, or a controller that cannot be encoded."""
    files = render(controller, lang, mode=mode, prefix=prefix, layout=layout)
    directory = Path(outdir)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in files.items():
        path = directory / name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return tuple(written)
