"""The exporter contract: the protocol every export format implements, and the one run
that drives them all.

An :class:`Exporter` is an object with

* ``name`` and ``suffix`` (the format's name in ``FORMATS`` and its file suffix),
  ``target`` (the tool's name in diagnostics) and ``liveness_next_outputs`` (whether the
  target, like slugs, reads environment liveness over next outputs);
* ``scheme``: the names the target accepts (:class:`~playcall.export.names.NameScheme`);
* ``lowering(spec)``: the rewrite of a formula into the target's fragment;
* ``printer(spec, names)``: a lowered formula as the target's text (an infix
  :class:`~playcall.export._render.Dialect`, or slugsin's Polish notation);
* ``sections(job)``: a fresh :class:`Sections` writer for one file.

:func:`export_with` runs one: it classifies the spec's formulas and checks the
variable-use rules every target shares with slugs (:mod:`playcall.export._lower`), makes
the file's :class:`~playcall.export.names.NameTable`, opens the writer (which declares the
file's names and refuses what else the target cannot express), lowers every formula (and
the next-state copy ◯body of every invariant), then hands the writer each formula in part
order (:meth:`Sections.add`), each variable (:meth:`Sections.variable`, for range
constraints) and asks it for the text (:meth:`Sections.text`). A formula the target
cannot express is an :class:`~playcall.errors.InputError` at its provenance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Protocol

from playcall.errors import Diagnostic, InputError
from playcall.export._classify import (
    ExportError,
    Item,
    ItemKind,
    check_slugs_rules,
    classify,
    diagnostic,
)
from playcall.export.names import NameScheme, NameTable
from playcall.ltl.ast import Formula
from playcall.ltl.rewrite import make_next
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec, Part, Variable

__all__ = [
    "Entry",
    "ExportOptions",
    "Exporter",
    "Job",
    "Lowering",
    "Printer",
    "Sections",
    "export_with",
]

Lowering = Callable[[Formula], Formula]
Printer = Callable[[Formula], str]


@dataclass(frozen=True, slots=True)
class ExportOptions:
    """What a caller may choose; a format ignores what it has no use for.

    * ``header``: start with the comment naming the playbook and playcall's version, and
      label formulas with their provenance (``False``: the bare file);
    * ``strict``: TLSF's strict semantics (the other formats are always read strictly,
      see :mod:`playcall.export.tlsf`);
    * ``playbook``: the playbook the spec was compiled from, for descriptions and region
      hints where a format has room for them (LTLMoP)."""

    header: bool = True
    strict: bool = False
    playbook: Playbook | None = None


@dataclass(frozen=True, slots=True)
class Entry:
    """One classified formula, lowered into the target's fragment."""

    item: Item
    body: Formula
    step: Formula | None  # an invariant's next-state copy ◯body, lowered; None otherwise

    @property
    def kind(self) -> ItemKind:
        return self.item.kind

    @property
    def owner(self) -> Literal["env", "sys"]:
        return self.item.owner

    @property
    def part(self) -> Part:
        return self.item.part

    @property
    def label(self) -> str:
        return self.item.label


@dataclass(frozen=True, slots=True)
class Job:
    """One export run, as its writer sees it."""

    spec: GR1Spec
    items: tuple[Item, ...]
    names: NameTable
    render: Printer
    options: ExportOptions


class Sections(Protocol):
    """The writer of one file: it collects lines, section by section, and assembles them."""

    def add(self, entry: Entry) -> None:
        """One formula, in the spec's part order."""

    def variable(self, var: Variable) -> None:
        """One variable, after the formulas, in declaration order (range constraints)."""

    def text(self) -> str:
        """The whole file."""


class Exporter(Protocol):
    """One export format (see the module docstring)."""

    @property
    def name(self) -> str: ...

    @property
    def suffix(self) -> str: ...

    @property
    def target(self) -> str: ...

    @property
    def liveness_next_outputs(self) -> bool: ...

    @property
    def scheme(self) -> NameScheme: ...

    def lowering(self, spec: GR1Spec) -> Lowering: ...

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer: ...

    def sections(self, job: Job) -> Sections: ...


def export_with(exporter: Exporter, spec: GR1Spec, options: ExportOptions) -> str:
    """``spec`` as the text of ``exporter``'s format. Raises
    :class:`~playcall.errors.InputError` for a spec the format cannot express."""
    items = classify(spec, exporter.target)
    check_slugs_rules(
        spec, items, exporter.target, liveness_next_outputs=exporter.liveness_next_outputs
    )
    names = NameTable(exporter.scheme, spec.source or spec.name)
    job = Job(spec, tuple(items), names, exporter.printer(spec, names), options)
    writer = exporter.sections(job)
    lower = exporter.lowering(spec)
    entries: list[Entry] = []
    problems: list[Diagnostic] = []
    for item in items:
        try:
            step = lower(make_next(item.body)) if item.kind == "invariant" else None
            entries.append(Entry(item, lower(item.body), step))
        except ExportError as err:
            problems.append(diagnostic(spec, item, err, exporter.target))
    if problems:
        raise InputError(problems)
    for entry in entries:
        writer.add(entry)
    for var in spec.variables:
        writer.variable(var)
    return writer.text()
