"""One entry point for every export format (used by ``playcall spec --format``)."""

from __future__ import annotations

from collections.abc import Callable

from playcall.export.ltlmop import to_ltlmop
from playcall.export.slugsin import to_slugsin
from playcall.export.spectra import to_spectra
from playcall.export.structuredslugs import to_structuredslugs
from playcall.export.tlsf import to_tlsf
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec

__all__ = ["FORMATS", "SUFFIXES", "export_spec"]

FORMATS: tuple[str, ...] = ("structuredslugs", "slugsin", "spectra", "tlsf", "ltlmop")
SUFFIXES: dict[str, str] = {
    "structuredslugs": ".structuredslugs",
    "slugsin": ".slugsin",
    "spectra": ".spectra",
    "tlsf": ".tlsf",
    "ltlmop": ".spec",
}

_WRITERS: dict[str, Callable[[GR1Spec, Playbook | None], str]] = {
    "structuredslugs": lambda spec, _: to_structuredslugs(spec),
    "slugsin": lambda spec, _: to_slugsin(spec),
    "spectra": lambda spec, _: to_spectra(spec),
    "tlsf": lambda spec, _: to_tlsf(spec),
    "ltlmop": lambda spec, playbook: to_ltlmop(spec, playbook=playbook),
}


def export_spec(spec: GR1Spec, fmt: str, *, playbook: Playbook | None = None) -> str:
    """``spec`` as the text of format ``fmt`` (one of :data:`FORMATS`). ``playbook`` (the
    playbook the spec was compiled from, if any) adds descriptions and region hints where
    a format has room for them (LTLMoP). Raises ``ValueError`` for an unknown format and
    :class:`~playcall.errors.InputError` for a spec the format cannot express."""
    writer = _WRITERS.get(fmt)
    if writer is None:
        raise ValueError(f"unknown export format {fmt!r}; choose one of {', '.join(FORMATS)}")
    return writer(spec, playbook)
