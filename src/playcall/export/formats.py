"""One entry point for every export format (used by ``playcall spec --format``): the
registry of :class:`~playcall.export.contract.Exporter` objects by name, and
:func:`export_spec`."""

from __future__ import annotations

from playcall.export.contract import Exporter, ExportOptions, export_with
from playcall.export.ltlmop import LTLMOP
from playcall.export.slugsin import SLUGSIN
from playcall.export.spectra import SPECTRA
from playcall.export.structuredslugs import STRUCTUREDSLUGS
from playcall.export.tlsf import TLSF
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec

__all__ = ["EXPORTERS", "FORMATS", "SUFFIXES", "export_spec", "exporter"]

EXPORTERS: dict[str, Exporter] = {
    e.name: e for e in (STRUCTUREDSLUGS, SLUGSIN, SPECTRA, TLSF, LTLMOP)
}
FORMATS: tuple[str, ...] = tuple(EXPORTERS)
SUFFIXES: dict[str, str] = {name: e.suffix for name, e in EXPORTERS.items()}


def exporter(fmt: str) -> Exporter:
    """The exporter of format ``fmt`` (one of :data:`FORMATS`); ``ValueError`` for an
    unknown one."""
    found = EXPORTERS.get(fmt)
    if found is None:
        raise ValueError(f"unknown export format {fmt!r}; choose one of {', '.join(FORMATS)}")
    return found


def export_spec(
    spec: GR1Spec,
    fmt: str | Exporter,
    *,
    playbook: Playbook | None = None,
    header: bool = True,
    strict: bool = False,
) -> str:
    """``spec`` as the text of format ``fmt`` (a name of :data:`FORMATS`, or any
    :class:`~playcall.export.contract.Exporter`). ``playbook`` (the playbook the spec was
    compiled from, if any) adds descriptions and region hints where a format has room for
    them (LTLMoP); ``header=False`` leaves out the comment header and the provenance
    labels; ``strict`` selects TLSF's strict semantics (the other formats ignore it: they
    are always read strictly). Raises ``ValueError`` for an unknown format and
    :class:`~playcall.errors.InputError` for a spec the format cannot express."""
    chosen = exporter(fmt) if isinstance(fmt, str) else fmt
    options = ExportOptions(header=header, strict=strict, playbook=playbook)
    return export_with(chosen, spec, options)
