"""A benchmark row (shared by the engine table of ``run.py`` and the commands table of
``commands.py``) and the ``--only`` selection of rows."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Row:
    family: str
    size: str
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.family} {self.size}"


def parse_only(only: str) -> tuple[set[str], set[tuple[str, str]]]:
    """``--only``: comma-separated families (``arbiter,isr``) and single rows
    (``arbiter:4``, ``grid:8x8/8``)."""
    wanted = [name.strip() for name in only.split(",") if name.strip()]
    families = {w for w in wanted if ":" not in w}
    singles = {(w.split(":", 1)[0], w.split(":", 1)[1]) for w in wanted if ":" in w}
    return families, singles


def check_families(only: str, known: Sequence[str]) -> None:
    families, singles = parse_only(only)
    unknown = (families | {f for f, _ in singles}) - set(known)
    if unknown:
        raise SystemExit(
            f"run.py: unknown family {', '.join(sorted(unknown))}; choose from {', '.join(known)}"
        )


def select(
    rows: Sequence[Row],
    full: Sequence[Row],
    only: str | None,
    known: Sequence[str],
    *,
    lenient: bool = False,
) -> list[Row]:
    """The rows to run: ``rows`` (quick or full), filtered by ``only``; a single row may
    come from ``full``. ``lenient``: names of other tables' families and rows are ignored
    (the caller checked them against all tables)."""
    rows = list(rows)
    if not only:
        return rows
    families, singles = parse_only(only)
    if not lenient:
        check_families(only, known)
    chosen = [r for r in rows if r.family in families]
    for family, size in sorted(singles):
        found = [r for r in (*rows, *full) if (r.family, r.size) == (family, size)]
        if not found:
            if lenient:
                continue
            sizes = ", ".join(r.size for r in full if r.family == family)
            raise SystemExit(f"run.py: no row {family}:{size}; sizes: {sizes}")
        if found[0] not in chosen:
            chosen.append(found[0])
    order: dict[tuple[str, str], int] = {}
    for i, row in enumerate((*rows, *full)):
        order.setdefault((row.family, row.size), i)
    return sorted(chosen, key=lambda r: order[(r.family, r.size)])
