"""playcall.export: other tools' formats. Import of slugs specifications lives in
:mod:`playcall.export.slugs_import`."""

from playcall.export.slugs_import import load_slugs, parse_slugsin, parse_structuredslugs

__all__ = ["load_slugs", "parse_slugsin", "parse_structuredslugs"]
