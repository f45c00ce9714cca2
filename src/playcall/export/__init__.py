"""playcall.export: other tools' formats.

Import of slugs specifications lives in :mod:`playcall.export.slugs_import`; export of a
GR1Spec to slugs (``structuredslugs``, ``slugsin``), Spectra, TLSF and LTLMoP in one module
per format, with :func:`export_spec` as the common entry point (see docs/export.md). Every
exporter escapes names with one reversible scheme (:mod:`playcall.export.names`).
"""

from playcall.export.formats import FORMATS, SUFFIXES, export_spec
from playcall.export.ltlmop import to_ltlmop
from playcall.export.names import unescape_name
from playcall.export.slugs_import import load_slugs, parse_slugsin, parse_structuredslugs
from playcall.export.slugsin import to_slugsin
from playcall.export.spectra import to_spectra
from playcall.export.structuredslugs import to_structuredslugs
from playcall.export.tlsf import to_tlsf

__all__ = [
    "FORMATS",
    "SUFFIXES",
    "export_spec",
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
