"""Read and validate a fleet file's ``constraints:`` (docs/team.md).

Called by the fleet loader with its own reader, so that the constraints' problems are
reported with the rest of the fleet file's, all at once, each with file, line, column,
field path (``constraints[1].coverage.region``), a stable code and a fix; a misspelt name
gets a "did you mean". What is checked:

* the shape: a list of mappings, each with exactly one of ``at_most``, ``coverage``,
  ``separation``, ``guarantee``, ``assumption`` and optionally ``name`` (unique) and
  ``description``;
* every vehicle and team exists, and every vehicle a constraint concerns has a playbook
  (joint synthesis compiles it);
* every region is a region of each concerned vehicle's playbook, every play one of its
  plays;
* counts: ``at_most`` below the number of vehicles it counts (else it always holds),
  ``coverage`` at least 1 and at most the team's size, and neither contradicted at the
  start (more vehicles start in a region than ``at_most`` or ``separation`` allow there);
* formulas: they parse, every name is qualified (``VEHICLE.NAME``) with a vehicle of the
  fleet and a proposition of its playbook, the shape is GR(1), and an assumption
  constrains only the environment (plays called, sensors).

Why one module of this size: the readers of the four constraint kinds share the scope,
region and count readers and their diagnostics.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Collection, Mapping, Sequence

from yaml.nodes import Node, ScalarNode

from playcall.errors import SourceLocation
from playcall.ltl.ast import Compare, Formula, atoms, walk
from playcall.ltl.parser import FormulaSyntaxError
from playcall.playbook.formulas import split_parts
from playcall.playbook.model import Playbook
from playcall.playbook.yamlsrc import (
    INT_TAG,
    STR_TAG,
    Entry,
    NodeReader,
    ScalarPositions,
    join_path,
    node_location,
    scalar_text,
    scalar_value,
    suggest,
)
from playcall.team.model import (
    CONSTRAINT_KINDS,
    AtMost,
    Coverage,
    Separation,
    TeamConstraint,
    TeamFormula,
    split_qualified,
)
from playcall.team.names import QUALIFIED, parse_team_formula, show

__all__ = ["CONSTRAINT_KEYS", "read_constraints"]

CONSTRAINT_KEYS = (*CONSTRAINT_KINDS, "name", "description")
AT_MOST_KEYS = ("count", "in", "vehicles", "team")
COVERAGE_KEYS = ("team", "vehicles", "region", "while", "count")
SEPARATION_KEYS = ("vehicles", "team", "not_same_region")
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*\Z")
ENVIRONMENT = ("play command", "mission sensor", "health sensor")

_Error = Callable[[int, str, str, str], None]
"""Reports a problem of a formula: index in its text, code, message, fix."""

EXAMPLES = {
    "at_most": "{count: 1, in: R_CS}",
    "coverage": "{team: bc-team, region: R_BC, while: TrackTargetBC}",
    "separation": "{vehicles: [uav-1, uav-2], not_same_region: [R_BC]}",
    "guarantee": '"G !(uav-1.R_CS & uav-2.R_CS)"',
    "assumption": '"G (uav-1.Fuel | uav-2.Fuel)"',
}


def _vocabulary(playbook: Playbook) -> dict[str, str]:
    """A playbook's propositions and what each is (as in its own formulas)."""
    kinds: dict[str, str] = {}
    for region in playbook.region_names:
        kinds[region] = "region"
    for behavior in playbook.behavior_names:
        kinds[behavior] = "behavior"
    for sensor in playbook.sensors:
        kinds[sensor.name] = f"{sensor.kind} sensor"
    for command in playbook.commands:
        kinds[command] = "play command"
    if playbook.options.exclusive_behaviors:
        kinds.setdefault(playbook.options.idle_behavior, "idle behavior")
    return kinds


class _ConstraintReader:
    def __init__(
        self,
        reader: NodeReader,
        yaml_text: str,
        source: str,
        vehicles: Mapping[str, Playbook | None],
        unloaded: Collection[str],
        teams: Mapping[str, Sequence[str]],
    ) -> None:
        self.r = reader
        self.text = yaml_text
        self.source = source
        self.vehicles = vehicles
        self.ids = list(vehicles)
        self.unloaded = set(unloaded)
        self.teams = teams

    # --- scalars --------------------------------------------------------------------

    def word(self, node: Node, path: str, what: str, example: str) -> str | None:
        if isinstance(node, ScalarNode) and node.tag in (STR_TAG, INT_TAG):
            return scalar_text(node)
        self.r.wrong_type(node, path, what, "name", example)
        return None

    def count(self, node: Node, path: str, what: str, example: str, low: int) -> int | None:
        value = scalar_value(node) if isinstance(node, ScalarNode) and node.tag == INT_TAG else None
        if not isinstance(value, int) or isinstance(value, bool):
            self.r.wrong_type(node, path, what, "integer", example)
            return None
        if value < low:
            self.r.error(
                node,
                path,
                "out-of-range",
                f"{what} is {value}; it must be at least {low}",
                f"for example count: {example}",
            )
            return None
        return value

    # --- vehicles and teams -----------------------------------------------------------

    def vehicle(self, node: Node, path: str) -> str | None:
        vid = self.word(node, path, "a vehicle ID", "uav-1")
        if vid is None:
            return None
        if vid not in self.vehicles:
            close = suggest(vid, self.ids)
            self.r.error(
                node,
                path,
                "unknown-vehicle",
                f"{vid} is not a vehicle of the fleet"
                + (f"; did you mean {close}?" if close else ""),
                f"write {close}" if close else f"use one of {', '.join(self.ids) or '(none)'}",
            )
            return None
        return vid

    def scope(
        self,
        fields: dict[str, Entry],
        path: str,
        what: str,
        *,
        default_all: bool,
        minimum: int,
    ) -> tuple[tuple[str, ...], str] | None:
        """The vehicles a constraint concerns (``vehicles:`` or ``team:``) and the team's
        name ("" for a list); None when unusable (reported)."""
        given = [k for k in ("vehicles", "team") if k in fields]
        if len(given) > 1:
            self.r.error(
                fields["team"].key_node,
                join_path(path, "team"),
                "scope-conflict",
                f"{what} names both vehicles and a team",
                "keep one of vehicles: [...] and team: NAME",
            )
            return None
        if not given:
            if default_all:
                return tuple(self.ids), ""
            self.r.error(
                self.where(fields, path),
                join_path(path, "team"),
                "missing-key",
                f"{what} names no vehicles",
                "add team: NAME (a team of the fleet) or vehicles: [ID, ID]",
            )
            return None
        key = given[0]
        node = fields[key].value
        field = join_path(path, key)
        if key == "team":
            team = self.word(node, field, "a team name", "bc-team")
            if team is None:
                return None
            if team not in self.teams:
                close = suggest(team, list(self.teams))
                self.r.error(
                    node,
                    field,
                    "unknown-team",
                    f"{team} is not a team of the fleet"
                    + (f"; did you mean {close}?" if close else ""),
                    f"write {close}"
                    if close
                    else f"use one of {', '.join(self.teams) or '(declare teams: first)'}",
                )
                return None
            members = tuple(self.teams[team])
            if len(members) < minimum:
                self.r.error(
                    node,
                    field,
                    "too-few-vehicles",
                    f"{what} needs at least {minimum} vehicles, but team {team} has {len(members)}",
                    "name a larger team, or list the vehicles",
                )
                return None
            return members, team
        items = self.r.seq(node, field, f"the vehicles of {what}", "[uav-1, uav-2]")
        if items is None:
            return None
        out: list[str] = []
        ok = True
        for index, item in enumerate(items):
            vid = self.vehicle(item, f"{field}[{index}]")
            if vid is None:
                ok = False
            elif vid in out:
                self.r.error(
                    item,
                    f"{field}[{index}]",
                    "duplicate-entry",
                    f"{vid} is listed twice in {what}",
                    "remove one",
                )
                ok = False
            else:
                out.append(vid)
        if not ok:
            return None
        if len(out) < minimum:
            self.r.error(
                node,
                field,
                "too-few-vehicles",
                f"{what} needs at least {minimum} vehicles, not {len(out)}",
                "list more vehicles: [uav-1, uav-2]",
            )
            return None
        return tuple(out), ""

    def where(self, fields: dict[str, Entry], path: str) -> SourceLocation:
        first = next(iter(fields.values()), None)
        if first is None:
            return SourceLocation(self.source, 0, 0, path)
        return node_location(first.key_node, self.source, path)

    def playbooks(
        self, vehicles: Sequence[str], node: Node, path: str, what: str
    ) -> dict[str, Playbook] | None:
        """The playbooks of ``vehicles`` (those whose playbook did not load are left
        out: their errors are already reported); None when one has no playbook."""
        out: dict[str, Playbook] = {}
        missing = [v for v in vehicles if self.vehicles.get(v) is None and v not in self.unloaded]
        if missing:
            self.r.error(
                node,
                path,
                "no-playbook",
                f"{what} concerns {', '.join(missing)}, which "
                f"{'has' if len(missing) == 1 else 'have'} no playbook (a team constraint "
                "speaks of the regions and plays of the vehicles' playbooks)",
                f"give {', '.join(missing)} `playbook: FILE` in the fleet file",
            )
            return None
        for vid in vehicles:
            playbook = self.vehicles.get(vid)
            if playbook is not None:
                out[vid] = playbook
        return out

    def region(
        self, node: Node, path: str, playbooks: Mapping[str, Playbook], what: str
    ) -> str | None:
        name = self.word(node, path, "a region", "R_CS")
        if name is None:
            return None
        for vid, playbook in playbooks.items():
            if name not in playbook.region_names:
                close = suggest(name, playbook.region_names)
                self.r.error(
                    node,
                    path,
                    "unknown-region",
                    f"{name} is not a region of {vid}'s playbook {playbook.name}"
                    + (f"; did you mean {close}?" if close else ""),
                    f"{'write ' + close + '; ' if close else ''}its regions are: "
                    f"{', '.join(playbook.region_names)}",
                )
                return None
        return name

    def starts(
        self, region: str, vehicles: Sequence[str], playbooks: Mapping[str, Playbook]
    ) -> list[str]:
        """The vehicles of ``vehicles`` that start in ``region``."""
        return [v for v in vehicles if v in playbooks and playbooks[v].start == region]

    # --- the list -------------------------------------------------------------------

    def read(self, node: Node) -> list[TeamConstraint]:
        r = self.r
        items = r.seq(node, "constraints", "constraints", f"[{{at_most: {EXAMPLES['at_most']}}}]")
        out: list[TeamConstraint] = []
        names: dict[str, Node] = {}
        for index, item in enumerate(items or []):
            path = f"constraints[{index}]"
            fields = r.mapping(
                item, path, "a team constraint", f"{{at_most: {EXAMPLES['at_most']}}}"
            )
            if fields is None:
                continue
            r.check_keys(fields, CONSTRAINT_KEYS, path, "a team constraint")
            kinds = [k for k in CONSTRAINT_KINDS if k in fields]
            if not kinds and any(
                k not in CONSTRAINT_KEYS and suggest(k, CONSTRAINT_KINDS) for k in fields
            ):
                continue  # a misspelt kind: reported with its "did you mean" already
            if not kinds:
                r.error(
                    item,
                    path,
                    "missing-key",
                    "a team constraint needs one of " + ", ".join(CONSTRAINT_KINDS),
                    f"for example at_most: {EXAMPLES['at_most']} or coverage: "
                    f"{EXAMPLES['coverage']}",
                )
                continue
            if len(kinds) > 1:
                r.error(
                    fields[kinds[1]].key_node,
                    join_path(path, kinds[1]),
                    "constraint-kind",
                    f"a team constraint has one kind, this one has {' and '.join(kinds)}",
                    "write each as its own entry of constraints: (a list item each)",
                )
                continue
            kind = kinds[0]
            name = f"{kind}-{index + 1}"
            if "name" in fields:
                given = self.word(
                    fields["name"].value, f"{path}.name", "a constraint name", "one-at-cs"
                )
                if given is not None and not NAME.match(given):
                    fixed = re.sub(r"[^A-Za-z0-9_.-]", "-", given).strip("-.") or "name"
                    r.error(
                        fields["name"].value,
                        f"{path}.name",
                        "bad-name",
                        f"the constraint name '{given}' may use only letters, digits, '_', '-' "
                        "and '.'",
                        f"rename it, e.g. '{fixed}'",
                    )
                elif given is not None:
                    name = given
            if name in names:
                first = names[name].start_mark.line + 1
                r.error(
                    fields["name"].value if "name" in fields else item,
                    f"{path}.name",
                    "duplicate-entry",
                    f"two team constraints are named {name} (the first at line {first})",
                    "give each constraint a name of its own",
                )
                continue
            names[name] = fields["name"].value if "name" in fields else item
            description = ""
            if "description" in fields:
                value = fields["description"].value
                if isinstance(value, ScalarNode) and value.tag == STR_TAG:
                    description = scalar_text(value)
                else:
                    r.wrong_type(value, f"{path}.description", "the description", "string", '"..."')
            location = node_location(item, self.source, path)
            entry = fields[kind]
            field = join_path(path, kind)
            constraint: TeamConstraint | None
            if kind == "at_most":
                constraint = self.at_most(entry, field, name, location, description)
            elif kind == "coverage":
                constraint = self.coverage(entry, field, name, location, description)
            elif kind == "separation":
                constraint = self.separation(entry, field, name, location, description)
            else:
                constraint = self.formula(entry, field, kind, name, location, description)
            if constraint is not None:
                out.append(constraint)
        return out

    # --- the kinds --------------------------------------------------------------------

    def fields(
        self, entry: Entry, path: str, kind: str, keys: Sequence[str]
    ) -> dict[str, Entry] | None:
        fields = self.r.mapping(entry.value, path, kind, EXAMPLES[kind])
        if fields is None:
            return None
        self.r.check_keys(fields, keys, path, kind)
        return fields

    def require(
        self, fields: dict[str, Entry], key: str, path: str, what: str, example: str
    ) -> Node | None:
        if key in fields:
            return fields[key].value
        self.r.error(
            self.where(fields, path),
            join_path(path, key),
            "missing-key",
            f"{what} has no '{key}'",
            f"add '{key}: {example}'",
        )
        return None

    def at_most(
        self, entry: Entry, path: str, name: str, location: SourceLocation, description: str
    ) -> AtMost | None:
        fields = self.fields(entry, path, "at_most", AT_MOST_KEYS)
        if fields is None:
            return None
        what = f"at_most ({name})"
        count_node = self.require(fields, "count", path, what, "1")
        region_node = self.require(fields, "in", path, what, "R_CS")
        scope = self.scope(fields, path, what, default_all=True, minimum=1)
        if count_node is None or region_node is None or scope is None:
            return None
        vehicles, _team = scope
        count = self.count(count_node, f"{path}.count", "the count of at_most", "1", 0)
        playbooks = self.playbooks(vehicles, entry.key_node, path, what)
        if playbooks is None:
            return None
        region = self.region(region_node, f"{path}.in", playbooks, what)
        if count is None or region is None:
            return None
        if count >= len(vehicles):
            self.r.error(
                count_node,
                f"{path}.count",
                "count-too-large",
                f"at most {count} of {len(vehicles)} vehicles in {region} always holds",
                f"write a count below {len(vehicles)}, or remove the constraint",
            )
            return None
        starting = self.starts(region, vehicles, playbooks)
        if len(starting) > count:
            self.r.error(
                region_node,
                f"{path}.in",
                "start-conflict",
                f"{', '.join(starting)} start in {region} (their playbooks' start region), so "
                f"at most {count} in {region} fails at the start",
                f"raise the count to at least {len(starting)}, or constrain another region",
            )
            return None
        return AtMost(name, count, region, vehicles, location, description)

    def coverage(
        self, entry: Entry, path: str, name: str, location: SourceLocation, description: str
    ) -> Coverage | None:
        fields = self.fields(entry, path, "coverage", COVERAGE_KEYS)
        if fields is None:
            return None
        what = f"coverage ({name})"
        region_node = self.require(fields, "region", path, what, "R_BC")
        play_node = self.require(fields, "while", path, what, "TrackTargetBC")
        scope = self.scope(fields, path, what, default_all=False, minimum=1)
        if region_node is None or play_node is None or scope is None:
            return None
        vehicles, team = scope
        count = 1
        count_node = fields["count"].value if "count" in fields else None
        if count_node is not None:
            given = self.count(count_node, f"{path}.count", "the count of coverage", "1", 1)
            if given is None:
                return None
            count = given
        playbooks = self.playbooks(vehicles, entry.key_node, path, what)
        if playbooks is None:
            return None
        region = self.region(region_node, f"{path}.region", playbooks, what)
        play = self.word(play_node, f"{path}.while", "a play", "TrackTargetBC")
        if region is None or play is None:
            return None
        for vid, playbook in playbooks.items():
            if play not in playbook.commands:
                close = suggest(play, playbook.commands)
                self.r.error(
                    play_node,
                    f"{path}.while",
                    "unknown-play",
                    f"{vid}'s playbook {playbook.name} has no play {play}"
                    + (f"; did you mean {close}?" if close else ""),
                    f"{'write ' + close + '; ' if close else ''}its plays are: "
                    f"{', '.join(playbook.commands)}",
                )
                return None
        who = f"team {team}" if team else "the vehicles listed"
        if count > len(vehicles):
            assert count_node is not None
            self.r.error(
                count_node,
                f"{path}.count",
                "count-too-large",
                f"coverage needs {count} vehicles in {region}, but {who} has {len(vehicles)}",
                f"write a count of at most {len(vehicles)}, or add vehicles to {who}",
            )
            return None
        return Coverage(name, region, play, vehicles, count, team, location, description)

    def separation(
        self, entry: Entry, path: str, name: str, location: SourceLocation, description: str
    ) -> Separation | None:
        fields = self.fields(entry, path, "separation", SEPARATION_KEYS)
        if fields is None:
            return None
        what = f"separation ({name})"
        regions_node = self.require(fields, "not_same_region", path, what, "[R_BC]")
        scope = self.scope(fields, path, what, default_all=False, minimum=2)
        if regions_node is None or scope is None:
            return None
        vehicles, _team = scope
        playbooks = self.playbooks(vehicles, entry.key_node, path, what)
        if playbooks is None:
            return None
        field = f"{path}.not_same_region"
        items = self.r.seq(regions_node, field, "not_same_region", "[R_BC]")
        if items is None:
            return None
        if not items:
            self.r.error(
                regions_node,
                field,
                "empty",
                "not_same_region lists no region",
                "list the regions two vehicles may not share: [R_BC]",
            )
            return None
        regions: list[str] = []
        ok = True
        for index, item in enumerate(items):
            region = self.region(item, f"{field}[{index}]", playbooks, what)
            if region is None:
                ok = False
                continue
            if region in regions:
                self.r.error(
                    item,
                    f"{field}[{index}]",
                    "duplicate-entry",
                    f"{region} is listed twice",
                    "remove one",
                )
                ok = False
                continue
            starting = self.starts(region, vehicles, playbooks)
            if len(starting) > 1:
                self.r.error(
                    item,
                    f"{field}[{index}]",
                    "start-conflict",
                    f"{', '.join(starting)} all start in {region} (their playbooks' start "
                    "region), so they share it at the start",
                    f"remove {region} from not_same_region",
                )
                ok = False
                continue
            regions.append(region)
        if not ok:
            return None
        return Separation(name, vehicles, tuple(regions), location, description)

    def formula(
        self,
        entry: Entry,
        path: str,
        role: str,
        name: str,
        location: SourceLocation,
        description: str,
    ) -> TeamFormula | None:
        r = self.r
        node = entry.value
        example = EXAMPLES[role]
        if not (isinstance(node, ScalarNode) and node.tag == STR_TAG):
            r.wrong_type(node, path, f"a team {role}", "string", example)
            return None
        text = str(node.value)
        positions = ScalarPositions(node, self.text)
        problems = 0

        def error(index: int, code: str, message: str, fix: str) -> None:
            nonlocal problems
            problems += 1
            line, column = positions.at_index(index)
            r.error(SourceLocation(self.source, line, column), path, code, message, fix)

        label = f"team {role} {name}"
        try:
            formula = parse_team_formula(text, source=self.source)
        except FormulaSyntaxError as exc:
            line, column = positions.at_line_column(exc.location.line, exc.location.column)
            r.error(
                SourceLocation(self.source, line, column),
                path,
                "formula-syntax",
                f"{label} does not parse: {exc.message}",
                exc.fix,
            )
            return None
        for cmp in (n for n in walk(formula) if isinstance(n, Compare)):
            error(
                0,
                "formula-comparison",
                f"{label} uses a comparison ('{show(cmp)}'), but playbooks have no integer "
                "variables",
                "write propositions: uav-1.R_CS holds while uav-1 is in R_CS",
            )
        kinds = self.check_names(formula, text, label, error)
        parts, shape = split_parts(formula)
        for problem in shape:
            error(0, "formula-not-gr1", f"{label}: {problem.message}", problem.fix)
        if role == "assumption":
            self.check_environment(parts, kinds, text, label, error)
        if problems:
            return None
        mentioned = {q[0] for q in (split_qualified(n) for n in kinds) if q is not None}
        vehicles = tuple(v for v in self.ids if v in mentioned)
        assert role in ("guarantee", "assumption")
        return TeamFormula(
            name,
            role,  # type: ignore[arg-type]
            text,
            formula,
            vehicles,
            location,
            description,
        )

    def check_names(
        self,
        formula: Formula,
        text: str,
        label: str,
        error: _Error,
    ) -> dict[str, str]:
        """What each (known) qualified name of ``formula`` is; every other name reported."""
        kinds: dict[str, str] = {}
        seen: set[str] = set()
        for name, _primed in sorted(atoms(formula)):
            if name in seen:
                continue
            seen.add(name)
            at = _find(text, name)
            split = split_qualified(name)
            if split is None or split[0] not in self.vehicles:
                own = self.qualify_hint(name if split is None else split[1])
                if split is None:
                    error(
                        at,
                        "formula-unqualified-name",
                        f"'{name}' in {label} names no vehicle: a team formula speaks of "
                        "several vehicles, so every name is VEHICLE.NAME",
                        f"write {own}" if own else "write VEHICLE.NAME, e.g. uav-1.R_CS",
                    )
                else:
                    close = suggest(split[0], self.ids)
                    error(
                        at,
                        "unknown-vehicle",
                        f"'{name}' in {label}: {split[0]} is not a vehicle of the fleet"
                        + (f"; did you mean {close}?" if close else ""),
                        f"write {close}.{split[1]}"
                        if close
                        else f"use one of {', '.join(self.ids)}",
                    )
                continue
            vid, own_name = split
            playbook = self.vehicles.get(vid)
            if playbook is None:
                if vid not in self.unloaded:
                    error(
                        at,
                        "no-playbook",
                        f"'{name}' in {label}: {vid} has no playbook to name {own_name} in",
                        f"give {vid} `playbook: FILE` in the fleet file",
                    )
                continue
            vocabulary = _vocabulary(playbook)
            what = vocabulary.get(own_name)
            if what is None:
                matches = difflib.get_close_matches(own_name, list(vocabulary), n=1)
                error(
                    at,
                    "formula-unknown-name",
                    f"unknown proposition '{own_name}' of {vid} in {label}"
                    + (f"; did you mean '{vid}.{matches[0]}'?" if matches else ""),
                    (f"write '{vid}.{matches[0]}' " if matches else "use ")
                    + f"a region, behavior, sensor or play of {vid}'s playbook "
                    f"{playbook.name} (" + ", ".join(vocabulary) + ")",
                )
                continue
            kinds[name] = what
        return kinds

    def qualify_hint(self, own: str) -> str:
        """``uav-1.R_CS`` for ``R_CS``: the first vehicle whose playbook has the name."""
        for vid, playbook in self.vehicles.items():
            if playbook is not None and own in _vocabulary(playbook):
                return f"{vid}.{own}"
        return ""

    def check_environment(
        self,
        parts: Sequence[tuple[str, Formula]],
        kinds: Mapping[str, str],
        text: str,
        label: str,
        error: _Error,
    ) -> None:
        reported: set[tuple[str, bool]] = set()
        for part, body in parts:
            if part == "liveness":
                continue
            for name, primed in sorted(atoms(body)):
                what = kinds.get(name)
                if what is None or what in ENVIRONMENT:
                    continue
                if part == "init" and (name, False) not in reported:
                    reported.add((name, False))
                    error(
                        _find(text, name),
                        "formula-env-uses-system",
                        f"the initial condition of {label} mentions {name}, a {what}: an "
                        "assumption may constrain only the environment",
                        "mention only plays and sensors in an assumption's initial condition, "
                        "or make it a guarantee",
                    )
                elif part == "safety" and primed and (name, True) not in reported:
                    reported.add((name, True))
                    error(
                        _find(text, name),
                        "formula-env-uses-system",
                        f"{label} constrains the next value of {name} (X {name}), a {what}: "
                        "the environment cannot decide the vehicles' next step",
                        f"use the current value of {name} (drop the X), or make it a guarantee",
                    )


def _find(text: str, name: str) -> int:
    """Where ``name`` (a qualified name as parsed) is written in ``text``."""
    for match in QUALIFIED.finditer(text):
        if f"{match.group(1)}.{match.group(2)}" == name:
            return match.start()
    found = re.search(rf"(?<![A-Za-z0-9_.\-]){re.escape(name)}(?![A-Za-z0-9_.])", text)
    return found.start() if found else 0


def read_constraints(
    reader: NodeReader,
    node: Node | None,
    yaml_text: str,
    source: str,
    vehicles: Mapping[str, Playbook | None],
    unloaded: Collection[str],
    teams: Mapping[str, Sequence[str]],
) -> list[TeamConstraint]:
    """The constraints of the fleet file's ``constraints:`` value ``node`` (None: the key
    is absent), every problem reported through ``reader`` (the fleet loader's).

    ``vehicles``: every vehicle of the fleet, in file order, with its playbook (None: it
    has none); ``unloaded``: the vehicles whose playbook did not load (already reported,
    so not reported again); ``teams``: the fleet's teams."""
    if node is None:
        return []
    return _ConstraintReader(reader, yaml_text, source, vehicles, unloaded, teams).read(node)
