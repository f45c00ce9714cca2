"""The stable codes of every playbook diagnostic (``Diagnostic.code``).

Tests, the docs' error table (docs/playbook.md) and tools that filter diagnostics rely
on these strings; never rename one. ``ERRORS`` stop compilation, ``WARNINGS`` are
reported in ``Playbook.warnings`` (``overlapping-contingencies`` by
:func:`playcall.verify.warnings.warnings_for`, on the synthesized controller).
"""

from __future__ import annotations

ERRORS: dict[str, str] = {
    # the file and its YAML
    "file-not-found": "the playbook file does not exist",
    "file-unreadable": "the file cannot be read (permissions, a directory, a FIFO or device, "
    "not UTF-8)",
    "file-too-large": "the file is larger than the limit of its kind (docs/playbook.md, Limits)",
    "limit-exceeded": "more regions, polygon corners or integer digits than playcall reads "
    "(docs/playbook.md, Limits)",
    "yaml-syntax": "the text is not valid YAML (position of the parser's error)",
    "yaml-tag": "a YAML tag (!name) is used; unquoted !Target is a tag, not a negation",
    "yaml-merge-key": "a YAML merge key (<<) is used; playcall does not expand merges",
    "yaml-recursive-alias": "an alias refers to a node that contains it",
    "empty-file": "the file has no content",
    "not-a-mapping": "the top level of the file is not a mapping of keys",
    # shape
    "missing-key": "a required key is missing",
    "unknown-key": "a key that the format does not define (with a did-you-mean)",
    "duplicate-key": "a key appears twice in one mapping (YAML would keep only the last)",
    "wrong-type": "a value has the wrong type (mapping, list, string, boolean, number, integer)",
    "invalid-value": "a value is outside its allowed set or range",
    "no-plays": "the playbook defines no plays",
    "no-regions": "the playbook defines no regions",
    "no-vehicles": "the vehicles list is empty",
    "duplicate-vehicle": "a vehicle ID is listed twice",
    # names
    "invalid-name": "a name is not an identifier [A-Za-z_][A-Za-z0-9_]*",
    "reserved-name": "a name is a reserved word of the formula language",
    "duplicate-name": "two regions/behaviors/sensors/commands share a name (one namespace)",
    # references
    "unknown-region": "a reference to a region that is not declared",
    "unknown-behavior": "a reference to a behavior that is not declared",
    "unknown-sensor": "a reference to a sensor that is not declared",
    "wrong-sensor-kind": "a mission sensor used as a health sensor or the reverse",
    "missing-behavior-2": "a play has a mission_sensor but no behavior_2",
    "missing-mission-sensor": "a play has a behavior_2 but no mission_sensor",
    "region-2-without-behavior-2": "a play has a region_2 but no behavior_2",
    "health-conflict": "a contingency lists a sensor in both health_false and health_true",
    "empty-contingency": "a contingency lists no health sensor at all",
    "duplicate-priority": "two contingencies that can fire together and demand different "
    "things have the same priority",
    # the map
    "asymmetric-adjacency": "explicit adjacency lists a neighbour that does not list back",
    "invalid-polygon": "a polygon has fewer than 3 points, bad points, or is not simple",
    "missing-polygon": "adjacency: geometry, but a (non-hub) region has no polygon",
    "overlapping-regions": "adjacency: geometry, and two region polygons overlap",
    # formulas
    "formula-syntax": "an assumption or guarantee does not parse",
    "formula-comparison": "a formula compares integers; a playbook has only propositions",
    "formula-unknown-name": "a formula mentions a name that is not a proposition",
    "formula-not-gr1": "a formula is outside GR(1) (init, G with X, G F without X)",
    "formula-env-uses-system": "an assumption constrains a system proposition",
}

WARNINGS: dict[str, str] = {
    "unreachable-region": "a region cannot be reached from the start region",
    "unused-behavior": "a behavior no play, contingency or formula uses",
    "unused-sensor": "a sensor no play, contingency or formula uses",
    "duplicate-entry": "a name is listed twice in one list (the second is ignored)",
    "duplicate-label": "two contingencies have the same name",
    "unknown-task-type": "a behavior's task is not a known CMASI/IMPACT task type",
    "overlapping-polygons": "star or explicit adjacency, and two drawing polygons overlap",
    "unused-option": "an option that has no effect with the other settings",
    "adjacent-not-touching": "explicit adjacency lists two regions whose polygons do not touch",
    "touching-not-adjacent": "two regions' polygons share a border, but explicit adjacency "
    "does not list them",
    # found on the synthesized controller (playcall.verify.warnings), not by the loader
    "overlapping-contingencies": "two contingencies can fire together and demand different "
    "regions or behaviors, and no priority orders them",
}

ALL: dict[str, str] = {**ERRORS, **WARNINGS}
