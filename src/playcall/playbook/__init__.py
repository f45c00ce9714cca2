"""playcall.playbook: Playbook YAML files → a validated, immutable model.

:func:`load_playbook` / :func:`parse_playbook` validate a playbook like a compiler and
raise :class:`~playcall.errors.InputError` with every problem of the file at once;
:func:`playbook_json_schema` gives the JSON Schema of the file format for editors. The
language reference is docs/playbook.md.
"""

from playcall.playbook.codes import ERRORS, WARNINGS
from playcall.playbook.loader import load_playbook, parse_playbook, render_warning
from playcall.playbook.model import (
    Behavior,
    Contingency,
    Options,
    Play,
    Playbook,
    Region,
    Sensor,
    SensorLiteral,
    UserFormula,
)
from playcall.playbook.schema import playbook_json_schema

__all__ = [
    "ERRORS",
    "WARNINGS",
    "Behavior",
    "Contingency",
    "Options",
    "Play",
    "Playbook",
    "Region",
    "Sensor",
    "SensorLiteral",
    "UserFormula",
    "load_playbook",
    "parse_playbook",
    "playbook_json_schema",
    "render_warning",
]
