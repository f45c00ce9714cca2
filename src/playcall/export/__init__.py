"""playcall.export: other tools' formats.

Import of slugs specifications lives in :mod:`playcall.export.slugs_import`; export of a
GR1Spec to slugs (``structuredslugs``, ``slugsin``), Spectra, TLSF and LTLMoP in one module
per format, each an :class:`~playcall.export.contract.Exporter` object that
:func:`export_spec`, the common entry point, runs (see docs/export.md and
:mod:`playcall.export.contract`). Every exporter escapes names with one reversible scheme
(:mod:`playcall.export.names`).
"""

from playcall.export.contract import Exporter, ExportOptions, export_with
from playcall.export.formats import EXPORTERS, FORMATS, SUFFIXES, export_spec, exporter
from playcall.export.ltlmop import to_ltlmop
from playcall.export.names import unescape_name
from playcall.export.slugs_import import load_slugs, parse_slugsin, parse_structuredslugs
from playcall.export.slugsin import to_slugsin
from playcall.export.spectra import to_spectra
from playcall.export.structuredslugs import to_structuredslugs
from playcall.export.tlsf import to_tlsf

__all__ = [
    "EXPORTERS",
    "FORMATS",
    "SUFFIXES",
    "ExportOptions",
    "Exporter",
    "export_spec",
    "export_with",
    "exporter",
    "load_slugs",
    "parse_slugsin",
    "parse_structuredslugs",
    "to_ltlmop",
    "to_slugsin",
    "to_spectra",
    "to_structuredslugs",
    "to_tlsf",
    "unescape_name",
]
