"""Print a GR1Spec as ``.structuredslugs`` text (for comparing generated benchmarks with
the reference files and for feeding other tools).

A thin wrapper of :func:`playcall.export.structuredslugs.to_structuredslugs` without the
comment header, so that generated benchmarks print exactly like the reference files
(every binary operator parenthesized, left-nested chains, ``!(x)`` negations, primes on
variables; formulas built by :func:`playcall.export.slugs_import.pre_state` without the
marker). See that module for the mapping (enumerations, invariants, escaping).
"""

from __future__ import annotations

from playcall.export.structuredslugs import to_structuredslugs as _to_structuredslugs
from playcall.spec.model import GR1Spec

__all__ = ["to_structuredslugs"]


def to_structuredslugs(spec: GR1Spec) -> str:
    """The spec as ``.structuredslugs`` text, sections in the reference files' order."""
    return _to_structuredslugs(spec, header=False)
