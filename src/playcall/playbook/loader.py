"""Read a Playbook YAML file and validate it like a compiler.

``parse_playbook`` composes the YAML into PyYAML nodes (so every value keeps its line and
column), converts them itself (reporting duplicate keys, which PyYAML's constructor
silently overwrites), and checks the whole file: shape and types, names, every
reference, the regions map, the user formulas and the options. It reports *all*
problems of the file at once in one :class:`~playcall.errors.InputError`; each
:class:`~playcall.errors.Diagnostic` has a stable ``code`` (see
:mod:`playcall.playbook.codes`), the position of the offending value, its field path
(``plays.TrackTargetBC.region_1``) and a concrete fix.

The loader is three passes over one :class:`~playcall.playbook.context.Context` (the
file's :class:`~playcall.nodereader.NodeReader` and the tables the passes share), run by
:func:`build`:

1. **read** (:mod:`playcall.playbook.read`): the YAML and the sections that declare names
   (header, options, regions, behaviors, sensors, play commands), section by section,
   then the one namespace;
2. **resolve** (:mod:`playcall.playbook.resolve`, :mod:`playcall.playbook.plays`): the
   sections that refer to those names (sensor shorthands, hub, start and adjacency, the
   vehicle model, plays, contingencies, formulas);
3. **lint** (:mod:`playcall.playbook.lint`): the warnings that need the whole playbook
   (options without effect, polygons against the map, reachability, unused entries).

The language reference is docs/playbook.md.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from playcall.errors import Diagnostic, InputError
from playcall.playbook.context import (
    BEHAVIOR_KEYS,
    CONTINGENCY_KEYS,
    KNOWN_TASK_TYPES,
    OPTION_KEYS,
    PLAY_KEYS,
    REGION_KEYS,
    RESERVED,
    SENSOR_KEYS,
    TOP_KEYS,
    Context,
)
from playcall.playbook.lint import lint
from playcall.playbook.model import Playbook
from playcall.playbook.read import Sections, read_sections
from playcall.playbook.resolve import Resolved, resolve
from playcall.playbook.yamlsrc import read_source


def build(ctx: Context) -> Playbook | None:
    """Run the passes over ``ctx``; the Playbook, or None when there are errors (in
    ``ctx.errors``)."""
    sections = read_sections(ctx)
    if sections is None:
        return None
    resolved = resolve(ctx, sections)
    lint(ctx, resolved)
    if ctx.errors:
        return None
    return _assemble(ctx, sections, resolved)


def _assemble(ctx: Context, sections: Sections, resolved: Resolved) -> Playbook:
    vehicles, hub, start = sections.vehicles, resolved.hub, resolved.start
    neighbours = resolved.neighbours
    assert vehicles is not None and hub is not None and start is not None
    assert neighbours is not None
    locations = sections.locations + tuple(
        (f"options.{k}", loc) for k, loc in ctx.option_locations.items()
    )
    return Playbook(
        name=sections.name,
        vehicles=vehicles,
        hub=hub,
        regions=tuple(ctx.regions.values()),
        adjacency=tuple((r, tuple(neighbours[r])) for r in ctx.regions),
        adjacency_mode=resolved.mode,
        start=start,
        behaviors=tuple(ctx.behaviors.values()),
        sensors=resolved.sensors,
        plays=resolved.plays,
        contingencies=resolved.contingencies,
        assumptions=resolved.assumptions,
        guarantees=resolved.guarantees,
        options=ctx.options,
        source=ctx.source,
        locations=locations,
        description=sections.description,
        warnings=tuple(_sorted(ctx.warnings)),
        vehicle=resolved.vehicle,
    )


def _sorted(diagnostics: Iterable[Diagnostic]) -> list[Diagnostic]:
    return sorted(diagnostics, key=lambda d: (d.location.line, d.location.column))


def parse_playbook(text: str, source: str = "<playbook>") -> Playbook:
    """Validate the playbook ``text`` (YAML) and return it as an immutable model.

    Raises :class:`InputError` with every error of the text, sorted by position.
    Warnings (which do not stop compilation) are in ``Playbook.warnings``.
    """
    ctx = Context(text, source)
    playbook = build(ctx)
    if playbook is None or ctx.errors:
        raise InputError(_sorted(ctx.errors))
    return playbook


def load_playbook(path: str | Path) -> Playbook:
    """Read and validate the playbook file at ``path`` (see :func:`parse_playbook`)."""
    return parse_playbook(read_source(path, "playbook"), str(path))


def render_warning(diagnostic: Diagnostic) -> str:
    """``diagnostic`` rendered as a warning (whatever its severity)."""
    return diagnostic.as_warning().render()


__all__ = [
    "BEHAVIOR_KEYS",
    "CONTINGENCY_KEYS",
    "KNOWN_TASK_TYPES",
    "OPTION_KEYS",
    "PLAY_KEYS",
    "REGION_KEYS",
    "RESERVED",
    "SENSOR_KEYS",
    "TOP_KEYS",
    "build",
    "load_playbook",
    "parse_playbook",
    "render_warning",
]
