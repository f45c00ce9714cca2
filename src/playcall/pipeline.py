"""The pipeline as a library: load an input, compile it, synthesize, verify.

This is the glue the CLI, the demo and the benchmarks share. Each step returns the typed
value of its stage; nothing here prints.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec

SLUGS_SUFFIXES = (".structuredslugs", ".slugsin")


@dataclass(frozen=True, slots=True)
class LoadedSpec:
    """A specification and, when it came from a playbook, the playbook."""

    spec: GR1Spec
    playbook: Playbook | None
    path: Path


def load_spec(path: str | Path, *, paper_literal: bool = False) -> LoadedSpec:
    """Load a playbook (YAML) or a slugs file and return its GR(1) specification."""
    file = Path(path)
    if file.suffix in SLUGS_SUFFIXES:
        from playcall.export.slugs_import import load_slugs

        return LoadedSpec(load_slugs(file), None, file)
    from playcall.playbook import load_playbook
    from playcall.spec.compiler import compile_playbook
    from playcall.spec.compiler import paper_literal as literal

    playbook = load_playbook(file)
    spec = literal(playbook) if paper_literal else compile_playbook(playbook)
    return LoadedSpec(spec, playbook, file)
