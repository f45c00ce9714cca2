"""The first pass of the fleet loader: read the file, section by section.

:func:`read_sections` composes the YAML, refuses what no fleet file may contain (tags,
recursive aliases, a top level that is not a mapping), checks the top-level keys and
reads every section in the order of the format: the header (``fleet``, ``description``,
the fleet key), ``operators``, ``vehicles``, ``teams``, ``world``
(:mod:`playcall.fleet.load.world`), ``zenoh``, ``security`` and ``log``
(:mod:`playcall.fleet.load.network`), ``state_rate`` and ``script``. Each value is
checked on its own (types, ranges, names, files that must exist); what a section says
about another one (a team's members, a fault's vehicle and sensor, a scripted play, a
vehicle's playbook) is left in drafts for the second pass
(:mod:`playcall.fleet.load.resolve`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from yaml.nodes import MappingNode, Node, SequenceNode

from playcall.errors import SourceLocation
from playcall.fleet.load.context import (
    KEY_KEYS,
    OPERATOR_KEYS,
    RESERVED_VEHICLES,
    SCRIPT_KEYS,
    TOP_KEYS,
    VEHICLE_KEYS,
    Context,
)
from playcall.fleet.load.network import read_log, read_security, read_zenoh
from playcall.fleet.load.world import WorldDraft, read_world
from playcall.fleet.model import (
    DEFAULT_KEY_ENV,
    KeySource,
    LogSettings,
    OperatorSpec,
    SecuritySettings,
    VehicleSpec,
    ZenohSettings,
)
from playcall.nodereader import Entry, is_null, join_path
from playcall.playbook.yamlsrc import compose


@dataclass(frozen=True, slots=True)
class VehicleDraft:
    """A vehicle as read (``spec``), with its entries for the checks against its
    playbook."""

    spec: VehicleSpec
    fields: dict[str, Entry]
    path: str


@dataclass(frozen=True, slots=True)
class TeamDraft:
    """A team as read: its valid member names, each with its node."""

    name: str
    path: str
    members: list[tuple[str, Node]]


@dataclass(frozen=True, slots=True)
class ScriptDraft:
    """A scripted call as read: its time (None if wrong), play (None: cancel), and the
    vehicle or team (``which``) it is for."""

    path: str
    at: float | None
    play: str | None
    call: Node
    which: str
    name: str
    node: Node


@dataclass(frozen=True, slots=True)
class Sections:
    """What the first pass read: every section's values and drafts."""

    name: str
    description: str
    key_source: KeySource
    operators: list[OperatorSpec]
    vehicles: list[VehicleDraft]
    teams: list[TeamDraft]
    world: WorldDraft
    zenoh: ZenohSettings
    security: SecuritySettings
    log: LogSettings
    state_rate: float
    script: list[ScriptDraft]
    constraints: Node | None


def read_root(ctx: Context) -> MappingNode | None:
    """The fleet file's top-level mapping; None (with the error) for a YAML syntax
    error, a recursive alias or a file that is not a mapping."""
    composed = compose(ctx.text, ctx.source)
    if composed.error is not None:
        ctx.errors.append(composed.error)
        return None
    root = composed.root
    if root is not None and not ctx.scan(root):
        return None
    if root is None or not isinstance(root, MappingNode):
        ctx.error(
            root if root is not None else SourceLocation(ctx.source, 1, 1),
            "",
            "fleet-shape",
            "a fleet file must be a mapping with `fleet:` and `vehicles:`",
            "start with `fleet: NAME` and `vehicles: {ID: {playbook: FILE, start: [x, y]}}`",
        )
        return None
    return root


def read_sections(ctx: Context) -> Sections | None:
    """The first pass: every section of the file. None when the file cannot be read
    further (see :func:`read_root`)."""
    root = read_root(ctx)
    if root is None:
        return None
    top = ctx.mapping(root, "", "the fleet file", "{fleet: isr}") or {}
    ctx.check_keys(top, TOP_KEYS, "", "the fleet file")
    origin = SourceLocation(ctx.source, 1, 1)
    name = ""
    node = ctx.required(
        top,
        "fleet",
        origin,
        "",
        "the fleet file has no 'fleet' (its name)",
        "add 'fleet: NAME' at the top",
    )
    if node is not None:
        name = ctx.name(node, "fleet", "the fleet name", "isr") or ""
    description = ""
    if "description" in top:
        description = (
            ctx.string(
                top["description"].value, "description", "the description", '"..."', null_ok=True
            )
            or ""
        )
    key_source = read_key(ctx, top, "", "the operator key", example_env=DEFAULT_KEY_ENV)
    operators = read_operators(ctx, top)
    vehicles = read_vehicles(ctx, top, origin)
    teams = read_teams(ctx, top)
    world = read_world(ctx, top)
    zenoh = read_zenoh(ctx, top)
    security = read_security(ctx, top)
    log = read_log(ctx, top)
    state_rate = 2.0
    if "state_rate" in top:
        state_rate = (
            ctx.number(
                top["state_rate"].value,
                "state_rate",
                "state_rate (state messages per second)",
                "2",
                low=0.1,
                high=1000.0,
            )
            or 2.0
        )
    script = read_script(ctx, top)
    constraints = top["constraints"].value if "constraints" in top else None
    if constraints is not None and is_null(constraints):
        constraints = None  # an empty section, as every optional section of the file
    return Sections(
        name=name,
        description=description,
        # the fleet key signs the vehicles' messages and, without ``operators:``, the
        # calls of the single operator; by default it is in PLAYCALL_FLEET_KEY
        key_source=key_source if key_source is not None else KeySource("env", DEFAULT_KEY_ENV),
        operators=operators,
        vehicles=vehicles,
        teams=teams,
        world=world,
        zenoh=zenoh,
        security=security,
        log=log,
        state_rate=state_rate,
        script=script,
        constraints=constraints,
    )


# --- keys and operators -------------------------------------------------------------------


def read_key(
    ctx: Context, entries: dict[str, Entry], path: str, what: str, *, example_env: str
) -> KeySource | None:
    """The key given by one of ``key``, ``key_file``, ``key_env`` in ``entries`` (None:
    none given, or unusable; every problem reported): an inline key of at least 16
    bytes, a key file that exists (relative to the fleet file), or the name of an
    environment variable (read when the fleet starts)."""
    given = [k for k in KEY_KEYS if k in entries]
    for k in given[1:]:
        ctx.error(
            entries[k].key_node,
            join_path(path, k),
            "key-conflict",
            f"{what} is given twice ({', '.join(given)})",
            "keep one of key, key_file and key_env",
        )
    if not given:
        return None
    which = given[0]
    field = join_path(path, which)
    node = entries[which].value
    location = ctx.loc(node, field)
    text = ctx.string(node, field, f"`{which}`", '"a-long-random-secret"')
    if text is None:
        return None
    if which == "key":
        if len(text.encode("utf-8")) < 16:
            ctx.error(
                node,
                field,
                "weak-key",
                f"{what} is {len(text.encode('utf-8'))} bytes; it must be at least 16",
                "use a long random secret, e.g. the output of "
                "`python -c 'import secrets; print(secrets.token_hex(32))'`",
            )
        return KeySource("inline", text, location)
    if which == "key_file":
        file = ctx.base / text
        ctx.file_exists(file, node, field, "key")
        return KeySource("file", str(file), location)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", text):
        ctx.error(
            node,
            field,
            "bad-name",
            f"'{text}' is not an environment variable name",
            f"for example key_env: {example_env}",
        )
    return KeySource("env", text, location)


def read_operators(ctx: Context, top: dict[str, Entry]) -> list[OperatorSpec]:
    """``operators:``, a list of ``{name, key | key_file | key_env}``: who may call
    plays, each with a key of its own, checked as strictly as the fleet key; names
    unique (they are what calls are attributed to), inline keys distinct."""
    if "operators" not in top:
        return []
    example = "{name: alice, key_env: ALICE_KEY}"
    node = top["operators"].value
    items = ctx.seq(node, "operators", "operators", f"[{example}]", null_ok=True)
    if items is None:
        return []
    if not items:
        ctx.error(
            node,
            "operators",
            "empty",
            "operators: lists nobody, so no call could be signed",
            f"list the operators, e.g. operators: [{example}], or remove operators: to "
            "sign calls with the fleet key",
        )
        return []
    out: list[OperatorSpec] = []
    names: dict[str, Node] = {}
    inline: dict[str, str] = {}
    for index, path, item, entries in ctx.records(
        node, "operators", f"[{example}]", "an operator", example, OPERATOR_KEYS
    ):
        name: str | None = None
        name_node = ctx.required(
            entries,
            "name",
            item,
            path,
            "an operator has no 'name'",
            "add 'name: NAME' (the name its calls are attributed to)",
        )
        if name_node is not None:
            name = ctx.name(name_node, f"{path}.name", "an operator name", "alice")
        who = f"operator {name}" if name else f"operator {index + 1}"
        source = read_key(ctx, entries, path, f"{who}'s key", example_env="ALICE_KEY")
        if not any(k in entries for k in KEY_KEYS):
            ctx.error(
                item,
                f"{path}.key_env",
                "missing-key",
                f"{who} has no key",
                "give it one of key_env: VARIABLE, key_file: FILE or key: SECRET "
                "(its own, not the fleet key)",
            )
        if name is not None and name in names:
            first = names[name].start_mark.line + 1
            ctx.error(
                entries["name"].value,
                f"{path}.name",
                "duplicate-entry",
                f"operator {name} is listed twice (first at line {first})",
                "remove one of the two, or rename one",
            )
            continue
        if name is not None:
            names[name] = entries["name"].value
        if source is not None and source.kind == "inline":
            other = inline.get(source.value)
            if other is not None:
                ctx.error(
                    entries["key"].value,
                    f"{path}.key",
                    "same-key",
                    f"{who} has the same key as operator {other}",
                    "give each operator a key of its own: calls are attributed by the "
                    "key that signs them",
                )
                continue
            if name is not None:
                inline[source.value] = name
        if name is not None and source is not None:
            out.append(OperatorSpec(name, source, ctx.loc(item, path)))
    return out


# --- vehicles and teams -------------------------------------------------------------------


def read_vehicles(
    ctx: Context, top: dict[str, Entry], origin: SourceLocation
) -> list[VehicleDraft]:
    node = ctx.required(
        top,
        "vehicles",
        origin,
        "",
        "the fleet file has no 'vehicles'",
        "add 'vehicles: {uav-1: {playbook: playbook.yaml, start: [5, 6]}}'",
    )
    if node is None:
        return []
    entries = ctx.mapping(
        node,
        "vehicles",
        "vehicles",
        "{uav-1: {playbook: playbook.yaml, start: [5, 6]}}",
        null_ok=True,
    )
    if entries is None:
        return []
    if not entries:
        ctx.error(
            node, "vehicles", "empty", "the fleet has no vehicles", "add at least one vehicle"
        )
    out: list[VehicleDraft] = []
    for key, entry in entries.items():
        path = join_path("vehicles", key)
        vid = ctx.name(entry.key_node, path, "a vehicle ID", "uav-1")
        if vid is None:
            continue
        if vid in RESERVED_VEHICLES:
            ctx.error(
                entry.key_node,
                path,
                "reserved-name",
                f"'{vid}' is reserved in key expressions",
                f"rename the vehicle, e.g. '{vid}-1'",
            )
            continue
        draft = read_vehicle(ctx, vid, entry, path)
        if draft is not None:
            out.append(draft)
    return out


def read_vehicle(ctx: Context, vid: str, entry: Entry, path: str) -> VehicleDraft | None:
    fields = ctx.mapping(
        entry.value, path, f"vehicle {vid}", "{playbook: playbook.yaml, start: [5, 6]}"
    )
    if fields is None:
        return None
    ctx.check_keys(fields, VEHICLE_KEYS, path, f"vehicle {vid}")
    location = ctx.loc(entry.key_node, path)
    playbook: Path | None = None
    controller: Path | None = None
    if "playbook" in fields:
        text = ctx.string(
            fields["playbook"].value, join_path(path, "playbook"), "the playbook", "playbook.yaml"
        )
        if text is not None:
            playbook = ctx.base / text
    if "controller" in fields:
        field = join_path(path, "controller")
        node = fields["controller"].value
        text = ctx.string(node, field, "the controller", "isr.json")
        if text is not None:
            controller = ctx.base / text
            more = ", or write it with `playcall synth PLAYBOOK -o FILE`"
            ctx.file_exists(controller, node, field, "controller", more)
    if "playbook" not in fields and "controller" not in fields:
        ctx.error(
            location,
            path,
            "missing-key",
            f"vehicle {vid} has neither a 'playbook' nor a 'controller'",
            "add 'playbook: FILE' (relative to the fleet file)",
        )
    start: tuple[float, float] | None = None
    if "start" in fields:
        start = ctx.point(fields["start"].value, join_path(path, "start"), f"the start of {vid}")
    elif playbook is not None:
        ctx.error(
            location,
            join_path(path, "start"),
            "missing-key",
            f"vehicle {vid} has no 'start' position",
            "add 'start: [x, y]', a point inside the playbook's start region",
        )
    speed = ctx.number_at(fields, "speed", path, "the speed", "2.0", low=0.0, strict_low=True)
    spec = VehicleSpec(vid, playbook, controller, start, speed, location)
    return VehicleDraft(spec, fields, path)


def read_teams(ctx: Context, top: dict[str, Entry]) -> list[TeamDraft]:
    if "teams" not in top:
        return []
    entries = ctx.mapping(
        top["teams"].value, "teams", "teams", "{bc-team: [uav-1, uav-2]}", null_ok=True
    )
    out: list[TeamDraft] = []
    for key, entry in (entries or {}).items():
        path = join_path("teams", key)
        team = ctx.name(entry.key_node, path, "a team name", "bc-team")
        if team is None:
            continue
        members = ctx.names(entry.value, path, f"team {team}", "[uav-1, uav-2]")
        if not members and isinstance(entry.value, SequenceNode) and not entry.value.value:
            ctx.error(
                entry.value,
                path,
                "empty",
                f"team {team} has no members",
                "list its vehicles: [uav-1, uav-2]",
            )
        out.append(TeamDraft(team, path, members))
    return out


# --- the script ---------------------------------------------------------------------------


def read_script(ctx: Context, top: dict[str, Entry]) -> list[ScriptDraft]:
    if "script" not in top:
        return []
    out: list[ScriptDraft] = []
    for _, path, item, entries in ctx.records(
        top["script"].value,
        "script",
        "[{at: 1, call: PLAY, team: TEAM}]",
        "a scripted call",
        "{at: 1, call: PLAY, vehicle: VEHICLE}",
        SCRIPT_KEYS,
    ):
        at = None
        node = ctx.required(
            entries, "at", item, path, "a scripted call has no time 'at'", "add 'at: SECONDS'"
        )
        if node is not None:
            at = ctx.number(node, f"{path}.at", "the time of a call (seconds)", "1", low=0.0)
        call = ctx.required(
            entries,
            "call",
            item,
            path,
            "a scripted call has no 'call' (a play, or null to cancel)",
            "add 'call: PLAY'",
        )
        if call is None:
            continue
        play = None if is_null(call) else ctx.string(call, f"{path}.call", "the play", "PLAY")
        targets = [k for k in ("vehicle", "team") if k in entries]
        if len(targets) != 1:
            ctx.error(
                item,
                path,
                "call-target",
                "a scripted call needs exactly one of 'vehicle' and 'team'",
                "add 'vehicle: ID' or 'team: NAME'",
            )
            continue
        which = targets[0]
        node = entries[which].value
        name = ctx.name(node, f"{path}.{which}", f"the {which}", "uav-1")
        if name is not None:
            out.append(ScriptDraft(path, at, play, call, which, name, node))
    return out
