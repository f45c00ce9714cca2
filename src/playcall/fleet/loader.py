"""Read a fleet file (YAML) and validate it like a playbook (docs/fleet.md).

Every problem of the file is reported at once in one :class:`~playcall.errors.InputError`:
each :class:`~playcall.errors.Diagnostic` has the file, line and column of the offending
value, its field path (``vehicles.uav-1.start``), a stable code and a concrete fix.
Playbooks named by the vehicles are loaded (their own errors are reported with their
own files), and every cross reference is checked: team members and fault targets are
vehicles of the fleet, a start position lies in the start region of the vehicle's
playbook, faulted sensors and scripted plays exist in it.

The loader is two passes over one :class:`~playcall.fleet.load.context.Context` (the
file's :class:`~playcall.nodereader.NodeReader` and the playbooks its vehicles name),
run by :func:`build` as the playbook loader's are (:mod:`playcall.playbook.loader`):

1. **read** (:mod:`playcall.fleet.load.read`, with :mod:`~playcall.fleet.load.world` and
   :mod:`~playcall.fleet.load.network`): the YAML and every section on its own, in the
   order of the format; what a section says about another is left in drafts;
2. **resolve** (:mod:`playcall.fleet.load.resolve`): the vehicles' playbooks, and every
   reference between sections (teams, faults, the script, the team constraints).

A fleet file has no warnings (yet), so there is no lint pass.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from playcall.errors import Diagnostic, InputError
from playcall.fleet.load.context import Context
from playcall.fleet.load.read import Sections, read_sections
from playcall.fleet.load.resolve import Resolved, resolve
from playcall.fleet.load.world import world_settings
from playcall.fleet.model import Fleet
from playcall.playbook.yamlsrc import read_source


def build(ctx: Context) -> Fleet | None:
    """Run the passes over ``ctx``; the Fleet, or None when there are errors (in
    ``ctx.errors``)."""
    sections = read_sections(ctx)
    if sections is None:
        return None
    resolved = resolve(ctx, sections)
    if ctx.errors:
        return None
    return _assemble(ctx, sections, resolved)


def _assemble(ctx: Context, sections: Sections, resolved: Resolved) -> Fleet:
    return Fleet(
        name=sections.name,
        source=Path(ctx.source),
        vehicles=tuple(d.spec for d in sections.vehicles),
        teams=resolved.teams,
        world=world_settings(sections.world, resolved.faults, resolved.random_faults),
        zenoh=sections.zenoh,
        security=sections.security,
        log=sections.log,
        key_source=sections.key_source,
        state_rate=sections.state_rate,
        script=resolved.script,
        description=sections.description,
        playbooks=ctx.playbooks(),
        operators=tuple(sections.operators),
        constraints=resolved.constraints,
    )


def _sorted(diagnostics: Iterable[Diagnostic], source: str) -> list[Diagnostic]:
    # the fleet file's own errors first, in file order; then the playbooks' errors
    return sorted(
        diagnostics,
        key=lambda d: (
            d.location.file != source,
            d.location.file,
            d.location.line,
            d.location.column,
        ),
    )


def parse_fleet(text: str, source: str = "<fleet>") -> Fleet:
    """Validate the fleet ``text`` (YAML); raise InputError with every problem."""
    ctx = Context(text, source)
    fleet = build(ctx)
    if fleet is None or ctx.errors:
        raise InputError(_sorted(ctx.errors, source))
    return fleet


def load_fleet(path: str | Path) -> Fleet:
    """Read and validate the fleet file at ``path``."""
    return parse_fleet(read_source(path, "fleet"), str(path))


__all__ = ["build", "load_fleet", "parse_fleet"]
