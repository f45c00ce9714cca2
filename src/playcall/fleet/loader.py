"""Read a fleet file (YAML) and validate it like a playbook (docs/fleet.md).

Every problem of the file is reported at once in one :class:`~playcall.errors.InputError`:
each :class:`~playcall.errors.Diagnostic` has the file, line and column of the offending
value, its field path (``vehicles.uav-1.start``), a stable code and a concrete fix.
Playbooks named by the vehicles are loaded (their own errors are reported with their
own files), and every cross reference is checked: team members and fault targets are
vehicles of the fleet, a start position lies in the start region of the vehicle's
playbook, faulted sensors and scripted plays exist in it.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.fleet.model import (
    DEFAULT_KEY_ENV,
    DEFAULT_TLS_ENDPOINT,
    Fleet,
    KeySource,
    LogSettings,
    OperatorSpec,
    ScriptCall,
    SecuritySettings,
    TlsSettings,
    VehicleSpec,
    ZenohSettings,
)
from playcall.nodereader import (
    INT_TAG,
    STR_TAG,
    Entry,
    NodeReader,
    is_null,
    join_path,
    node_location,
    scalar_text,
    suggest,
)
from playcall.playbook.model import Playbook
from playcall.playbook.yamlsrc import compose, read_source
from playcall.sim.continuous import (
    FaultSpec,
    RandomFaults,
    RegionMap,
    Roles,
    SimulationError,
    TargetSpec,
    WorldSettings,
)
from playcall.team.model import TeamConstraint

NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*\Z")
"""Fleet, vehicle and team names: safe as key expression chunks (no / * $ # ?)."""
RESERVED_VEHICLES = ("team", "log")

TOP_KEYS = (
    "fleet",
    "description",
    "key",
    "key_file",
    "key_env",
    "operators",
    "vehicles",
    "teams",
    "world",
    "zenoh",
    "security",
    "log",
    "state_rate",
    "script",
    "constraints",
)
VEHICLE_KEYS = ("playbook", "controller", "start", "speed", "description")
WORLD_KEYS = (
    "dt",
    "speed",
    "fuel_capacity",
    "fuel_burn",
    "fuel_reserve",
    "refuel_rate",
    "storage_fill",
    "deliver_rate",
    "seed",
    "targets",
    "faults",
    "random_faults",
    "roles",
)
TARGET_KEYS = ("name", "at", "sensor")
FAULT_KEYS = ("at", "vehicle", "fail", "leak", "restore", "for")
RANDOM_KEYS = ("rate", "kinds", "leak_rate", "for", "seed")
ROLE_KEYS = ("fuel", "storage", "target", "sensor", "refuel", "deliver", "search")
ZENOH_KEYS = ("mode", "listen", "connect", "multicast_scouting", "gossip", "lease_ms", "tls")
TLS_KEYS = ("ca", "cert", "key")
SECURITY_KEYS = ("window_s", "max_skew_s")
LOG_KEYS = ("synchronous", "states")
SCRIPT_KEYS = ("at", "call", "vehicle", "team")
OPERATOR_KEYS = ("name", "key", "key_file", "key_env")
ENDPOINT = re.compile(
    r"(tcp|udp|tls|quic|ws|unixsock-stream)/(\[[0-9a-fA-F:.]+\]|[^/:\[\]]+):(\d+)\Z"
)


class _Reader(NodeReader):
    """The fleet file's reader: :class:`~playcall.nodereader.NodeReader` and the fleet's
    names (parts of Zenoh key expressions) and points."""

    def __init__(self, source: str) -> None:
        super().__init__(source, "a fleet file")

    def name(self, node: Node, path: str, what: str, example: str) -> str | None:
        if isinstance(node, ScalarNode) and node.tag in (STR_TAG, INT_TAG):
            text = scalar_text(node)
        else:
            self.wrong_type(node, path, what, "name", example)
            return None
        if not NAME.match(text):
            fixed = re.sub(r"[^A-Za-z0-9_.-]", "-", text).strip("-.") or "name"
            self.error(
                node,
                path,
                "bad-name",
                f"{what} '{text}' may use only letters, digits, '_', '-' and '.' (it is part "
                "of Zenoh key expressions, where / * $ # ? are special)",
                f"rename it, e.g. '{fixed}'",
            )
            return None
        return text

    def point(self, node: Node, path: str, what: str) -> tuple[float, float] | None:
        items = self.seq(node, path, what, "[5, 6]")
        if items is None:
            return None
        if len(items) != 2:
            self.error(
                node,
                path,
                "wrong-type",
                f"{what} must be a point [x, y], not a list of {len(items)}",
                "write [x, y], e.g. [5, 6]",
            )
            return None
        x = self.number(items[0], f"{path}[0]", f"the x of {what}", "5", finite=True)
        y = self.number(items[1], f"{path}[1]", f"the y of {what}", "6", finite=True)
        if x is None or y is None:
            return None
        return (x, y)

    def names(self, node: Node, path: str, what: str, example: str) -> list[tuple[str, Node]]:
        items = self.seq(node, path, what, example)
        out: list[tuple[str, Node]] = []
        for index, item in enumerate(items or []):
            value = self.name(
                item, f"{path}[{index}]", f"an entry of {what}", example.strip("[]").split(",")[0]
            )
            if value is not None:
                out.append((value, item))
        return out


class _FleetLoader:
    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self.base = Path(source).parent if source not in ("", "<fleet>") else Path(".")
        self.r = _Reader(source)
        self.playbooks: dict[Path, Playbook] = {}
        self.broken_playbooks: set[Path] = set()

    def run(self) -> Fleet | None:
        composed = compose(self.text, self.source)
        if composed.error is not None:
            self.r.errors.append(composed.error)
            return None
        root = composed.root
        r = self.r
        if root is not None and not r.scan(root):
            return None
        if root is None or not isinstance(root, MappingNode):
            r.error(
                root if root is not None else SourceLocation(self.source, 1, 1),
                "",
                "fleet-shape",
                "a fleet file must be a mapping with `fleet:` and `vehicles:`",
                "start with `fleet: NAME` and `vehicles: {ID: {playbook: FILE, start: [x, y]}}`",
            )
            return None
        top = r.mapping(root, "", "the fleet file", "{fleet: isr}") or {}
        r.check_keys(top, TOP_KEYS, "", "the fleet file")
        origin = SourceLocation(self.source, 1, 1)
        name = ""
        if "fleet" not in top:
            r.error(
                origin,
                "fleet",
                "missing-key",
                "the fleet file has no 'fleet' (its name)",
                "add 'fleet: NAME' at the top",
            )
        else:
            name = r.name(top["fleet"].value, "fleet", "the fleet name", "isr") or ""
        description = ""
        if "description" in top:
            description = (
                r.string(
                    top["description"].value,
                    "description",
                    "the description",
                    '"..."',
                    null_ok=True,
                )
                or ""
            )
        key_source = self.key(top)
        operators = self.operators(top)
        vehicles = self.vehicles(top, origin)
        ids = [v.id for v in vehicles]
        teams = self.teams(top, ids)
        world = self.world(top, vehicles)
        zenoh = self.zenoh(top)
        security = self.security(top)
        log = self.log(top)
        state_rate = 2.0
        if "state_rate" in top:
            state_rate = (
                r.number(
                    top["state_rate"].value,
                    "state_rate",
                    "state_rate (state messages per second)",
                    "2",
                    low=0.1,
                    high=1000.0,
                )
                or 2.0
            )
        script = self.script(top, vehicles, dict(teams))
        constraints = self.constraints(top, vehicles, dict(teams))
        if r.errors:
            return None
        return Fleet(
            name=name,
            source=Path(self.source),
            vehicles=tuple(vehicles),
            teams=tuple((t, tuple(m)) for t, m in teams),
            world=world,
            zenoh=zenoh,
            security=security,
            log=log,
            key_source=key_source,
            state_rate=state_rate,
            script=tuple(script),
            description=description,
            playbooks=tuple(self.playbooks.items()),
            operators=tuple(operators),
            constraints=tuple(constraints),
        )

    # --- sections -----------------------------------------------------------------

    def key(self, top: dict[str, Entry]) -> KeySource:
        """The fleet key (``key``, ``key_file`` or ``key_env``; default the variable
        PLAYCALL_FLEET_KEY): it signs the vehicles' messages and, without ``operators:``,
        the calls of the single operator."""
        source = self.key_fields(top, "", "the operator key", example_env=DEFAULT_KEY_ENV)
        return source if source is not None else KeySource("env", DEFAULT_KEY_ENV)

    def key_fields(
        self, entries: dict[str, Entry], path: str, what: str, *, example_env: str
    ) -> KeySource | None:
        """The key given by one of ``key``, ``key_file``, ``key_env`` in ``entries``
        (None: none given, or unusable; every problem reported): an inline key of at
        least 16 bytes, a key file that exists (relative to the fleet file), or the name
        of an environment variable (read when the fleet starts)."""
        r = self.r
        given = [k for k in ("key", "key_file", "key_env") if k in entries]
        if len(given) > 1:
            for k in given[1:]:
                r.error(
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
        location = node_location(node, self.source, field)
        text = r.string(node, field, f"`{which}`", '"a-long-random-secret"')
        if text is None:
            return None
        if which == "key":
            if len(text.encode("utf-8")) < 16:
                r.error(
                    node,
                    field,
                    "weak-key",
                    f"{what} is {len(text.encode('utf-8'))} bytes; it must be at least 16",
                    "use a long random secret, e.g. the output of "
                    "`python -c 'import secrets; print(secrets.token_hex(32))'`",
                )
            return KeySource("inline", text, location)
        if which == "key_file":
            file = self.base / text
            if not file.is_file():
                r.error(
                    node,
                    field,
                    "file-not-found",
                    f"key file not found: {file}",
                    "check the path (relative to the fleet file)",
                )
            return KeySource("file", str(file), location)
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", text):
            r.error(
                node,
                field,
                "bad-name",
                f"'{text}' is not an environment variable name",
                f"for example key_env: {example_env}",
            )
        return KeySource("env", text, location)

    def operators(self, top: dict[str, Entry]) -> list[OperatorSpec]:
        """``operators:``, a list of ``{name, key | key_file | key_env}``: who may call
        plays, each with a key of its own, checked as strictly as the fleet key; names
        unique (they are what calls are attributed to), inline keys distinct."""
        r = self.r
        if "operators" not in top:
            return []
        example = "[{name: alice, key_env: ALICE_KEY}]"
        node = top["operators"].value
        items = r.seq(node, "operators", "operators", example, null_ok=True)
        if items is None:
            return []
        if not items:
            r.error(
                node,
                "operators",
                "empty",
                "operators: lists nobody, so no call could be signed",
                f"list the operators, e.g. operators: {example}, or remove operators: to "
                "sign calls with the fleet key",
            )
            return []
        out: list[OperatorSpec] = []
        names: dict[str, Node] = {}
        inline: dict[str, str] = {}
        for index, item in enumerate(items):
            path = f"operators[{index}]"
            entries = r.mapping(item, path, "an operator", "{name: alice, key_env: ALICE_KEY}")
            if entries is None:
                continue
            r.check_keys(entries, OPERATOR_KEYS, path, "an operator")
            name: str | None = None
            if "name" in entries:
                name = r.name(entries["name"].value, f"{path}.name", "an operator name", "alice")
            else:
                r.error(
                    item,
                    f"{path}.name",
                    "missing-key",
                    "an operator has no 'name'",
                    "add 'name: NAME' (the name its calls are attributed to)",
                )
            who = f"operator {name}" if name else f"operator {index + 1}"
            source = self.key_fields(entries, path, f"{who}'s key", example_env="ALICE_KEY")
            if not any(k in entries for k in ("key", "key_file", "key_env")):
                r.error(
                    item,
                    f"{path}.key_env",
                    "missing-key",
                    f"{who} has no key",
                    "give it one of key_env: VARIABLE, key_file: FILE or key: SECRET "
                    "(its own, not the fleet key)",
                )
            if name is not None and name in names:
                first = names[name].start_mark.line + 1
                r.error(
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
                    r.error(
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
                out.append(OperatorSpec(name, source, node_location(item, self.source, path)))
        return out

    def vehicles(self, top: dict[str, Entry], origin: SourceLocation) -> list[VehicleSpec]:
        r = self.r
        if "vehicles" not in top:
            r.error(
                origin,
                "vehicles",
                "missing-key",
                "the fleet file has no 'vehicles'",
                "add 'vehicles: {uav-1: {playbook: playbook.yaml, start: [5, 6]}}'",
            )
            return []
        entries = r.mapping(
            top["vehicles"].value,
            "vehicles",
            "vehicles",
            "{uav-1: {playbook: playbook.yaml, start: [5, 6]}}",
            null_ok=True,
        )
        if entries is None:
            return []
        if not entries:
            r.error(
                top["vehicles"].value,
                "vehicles",
                "empty",
                "the fleet has no vehicles",
                "add at least one vehicle",
            )
        out: list[VehicleSpec] = []
        for key, entry in entries.items():
            path = join_path("vehicles", key)
            vid = r.name(entry.key_node, path, "a vehicle ID", "uav-1")
            if vid is None:
                continue
            if vid in RESERVED_VEHICLES:
                r.error(
                    entry.key_node,
                    path,
                    "reserved-name",
                    f"'{vid}' is reserved in key expressions",
                    f"rename the vehicle, e.g. '{vid}-1'",
                )
                continue
            spec = self.vehicle(vid, entry, path)
            if spec is not None:
                out.append(spec)
        return out

    def vehicle(self, vid: str, entry: Entry, path: str) -> VehicleSpec | None:
        r = self.r
        fields = r.mapping(
            entry.value, path, f"vehicle {vid}", "{playbook: playbook.yaml, start: [5, 6]}"
        )
        if fields is None:
            return None
        r.check_keys(fields, VEHICLE_KEYS, path, f"vehicle {vid}")
        location = node_location(entry.key_node, self.source, path)
        playbook_path: Path | None = None
        controller_path: Path | None = None
        if "playbook" in fields:
            text = r.string(
                fields["playbook"].value,
                join_path(path, "playbook"),
                "the playbook",
                "playbook.yaml",
            )
            if text is not None:
                playbook_path = self.base / text
        if "controller" in fields:
            text = r.string(
                fields["controller"].value,
                join_path(path, "controller"),
                "the controller",
                "isr.json",
            )
            if text is not None:
                controller_path = self.base / text
                if not controller_path.is_file():
                    r.error(
                        fields["controller"].value,
                        join_path(path, "controller"),
                        "file-not-found",
                        f"controller file not found: {controller_path}",
                        "check the path (relative to the fleet file), or write it with "
                        "`playcall synth PLAYBOOK -o FILE`",
                    )
        if "playbook" not in fields and "controller" not in fields:
            r.error(
                location,
                path,
                "missing-key",
                f"vehicle {vid} has neither a 'playbook' nor a 'controller'",
                "add 'playbook: FILE' (relative to the fleet file)",
            )
        start: tuple[float, float] | None = None
        if "start" in fields:
            start = r.point(fields["start"].value, join_path(path, "start"), f"the start of {vid}")
        elif playbook_path is not None:
            r.error(
                location,
                join_path(path, "start"),
                "missing-key",
                f"vehicle {vid} has no 'start' position",
                "add 'start: [x, y]', a point inside the playbook's start region",
            )
        speed = None
        if "speed" in fields:
            speed = r.number(
                fields["speed"].value,
                join_path(path, "speed"),
                "the speed",
                "2.0",
                low=0.0,
                strict_low=True,
            )
        if playbook_path is not None:
            playbook = self.playbook(
                playbook_path, fields["playbook"].value, join_path(path, "playbook")
            )
            if playbook is not None:
                self.check_vehicle(vid, playbook, fields, path, start)
        return VehicleSpec(vid, playbook_path, controller_path, start, speed, location)

    def playbook(self, path: Path, node: Node, field: str) -> Playbook | None:
        from playcall.playbook import load_playbook

        key = path.resolve()
        for known, playbook in self.playbooks.items():
            if known.resolve() == key:
                return playbook
        if any(p.resolve() == key for p in self.broken_playbooks):
            return None
        if not path.is_file():
            self.r.error(
                node,
                field,
                "file-not-found",
                f"playbook file not found: {path}",
                "check the path (relative to the fleet file)",
            )
            self.broken_playbooks.add(path)
            return None
        try:
            playbook = load_playbook(path)
        except InputError as error:
            self.r.errors.extend(error.diagnostics)
            self.broken_playbooks.add(path)
            return None
        self.playbooks[path] = playbook
        return playbook

    def check_vehicle(
        self,
        vid: str,
        playbook: Playbook,
        fields: dict[str, Entry],
        path: str,
        start: tuple[float, float] | None,
    ) -> None:
        r = self.r
        if playbook.vehicles and vid not in playbook.vehicles:
            r.error(
                fields["playbook"].value,
                join_path(path, "playbook"),
                "vehicle-not-in-playbook",
                f"playbook {playbook.name} ({playbook.source}) is not for vehicle {vid}: its "
                f"vehicles are {', '.join(playbook.vehicles)}",
                f"add {vid} to the playbook's `vehicles:` list, or use one of its vehicle IDs",
            )
        if start is None:
            return
        try:
            regions = RegionMap.from_playbook(playbook)
        except SimulationError as error:
            r.error(
                fields["start"].value,
                join_path(path, "start"),
                "no-geometry",
                str(error),
                "give every region a polygon in the playbook",
            )
            return
        where = regions.region_at(start)
        if where != playbook.start:
            inner = regions.interior(playbook.start)
            actually = f"it is in region {where}" if where else "it is outside every region"
            r.error(
                fields["start"].value,
                join_path(path, "start"),
                "start-outside-region",
                f"the start [{start[0]:g}, {start[1]:g}] of {vid} is not in the playbook's start "
                f"region {playbook.start}: {actually}",
                f"move it inside {playbook.start}, e.g. start: [{inner[0]:.3g}, {inner[1]:.3g}]",
            )

    def teams(self, top: dict[str, Entry], ids: list[str]) -> list[tuple[str, list[str]]]:
        r = self.r
        if "teams" not in top:
            return []
        entries = r.mapping(
            top["teams"].value, "teams", "teams", "{bc-team: [uav-1, uav-2]}", null_ok=True
        )
        out: list[tuple[str, list[str]]] = []
        for key, entry in (entries or {}).items():
            path = join_path("teams", key)
            team = r.name(entry.key_node, path, "a team name", "bc-team")
            if team is None:
                continue
            members: list[str] = []
            for member, node in r.names(entry.value, path, f"team {team}", "[uav-1, uav-2]"):
                if member not in ids:
                    close = suggest(member, ids)
                    r.error(
                        node,
                        path,
                        "unknown-vehicle",
                        f"team {team} lists {member}, which is not a vehicle of the fleet"
                        + (f"; did you mean {close}?" if close else ""),
                        f"use one of {', '.join(ids)}" if ids else "declare the vehicle first",
                    )
                elif member in members:
                    r.error(
                        node,
                        path,
                        "duplicate-entry",
                        f"{member} is listed twice in team {team}",
                        "remove one",
                    )
                else:
                    members.append(member)
            if not members and isinstance(entry.value, SequenceNode) and not entry.value.value:
                r.error(
                    entry.value,
                    path,
                    "empty",
                    f"team {team} has no members",
                    "list its vehicles: [uav-1, uav-2]",
                )
            out.append((team, members))
        return out

    def world(self, top: dict[str, Entry], vehicles: list[VehicleSpec]) -> WorldSettings:
        r = self.r
        if "world" not in top:
            return WorldSettings()
        fields = r.mapping(top["world"].value, "world", "world", "{speed: 2.0}", null_ok=True)
        if fields is None:
            return WorldSettings()
        r.check_keys(fields, WORLD_KEYS, "world", "world")
        default = WorldSettings()
        values: dict[str, float] = {}
        bounds: dict[str, tuple[float, float | None, bool, str]] = {
            "dt": (0.0, 10.0, True, "0.1"),
            "speed": (0.0, None, True, "2.0"),
            "fuel_capacity": (0.0, None, True, "100"),
            "fuel_burn": (0.0, None, False, "0.5"),
            "fuel_reserve": (0.0, 1.0, False, "0.2"),
            "refuel_rate": (0.0, None, True, "25"),
            "storage_fill": (0.0, None, False, "0.05"),
            "deliver_rate": (0.0, None, True, "0.5"),
        }
        for key, (low, high, strict, example) in bounds.items():
            if key in fields:
                value = r.number(
                    fields[key].value,
                    f"world.{key}",
                    f"world.{key}",
                    example,
                    low=low,
                    high=high,
                    strict_low=strict,
                )
                if value is not None:
                    values[key] = value
        seed = default.seed
        if "seed" in fields:
            seed = r.integer(fields["seed"].value, "world.seed", "world.seed", "7") or 0
        targets = self.targets(fields)
        roles = self.roles(fields)
        sensors = self.vehicle_sensors(vehicles)
        faults = self.faults(fields, vehicles, sensors)
        random_faults = self.random_faults(fields, sensors)
        return WorldSettings(
            dt=values.get("dt", default.dt),
            speed=values.get("speed", default.speed),
            fuel_capacity=values.get("fuel_capacity", default.fuel_capacity),
            fuel_burn=values.get("fuel_burn", default.fuel_burn),
            fuel_reserve=values.get("fuel_reserve", default.fuel_reserve),
            refuel_rate=values.get("refuel_rate", default.refuel_rate),
            storage_fill=values.get("storage_fill", default.storage_fill),
            deliver_rate=values.get("deliver_rate", default.deliver_rate),
            seed=seed,
            targets=tuple(targets),
            faults=tuple(faults),
            random_faults=random_faults,
            roles=roles,
        )

    def vehicle_sensors(self, vehicles: list[VehicleSpec]) -> dict[str, tuple[str, ...] | None]:
        """Health sensors of each vehicle's playbook (None when unknown)."""
        out: dict[str, tuple[str, ...] | None] = {}
        for spec in vehicles:
            playbook = next(
                (
                    p
                    for path, p in self.playbooks.items()
                    if spec.playbook is not None and path == spec.playbook
                ),
                None,
            )
            out[spec.id] = tuple(s.name for s in playbook.health_sensors) if playbook else None
        return out

    def targets(self, fields: dict[str, Entry]) -> list[TargetSpec]:
        r = self.r
        if "targets" not in fields:
            return []
        out: list[TargetSpec] = []
        for index, item in enumerate(
            r.seq(
                fields["targets"].value,
                "world.targets",
                "world.targets",
                "[{at: [8, 2]}]",
                null_ok=True,
            )
            or []
        ):
            path = f"world.targets[{index}]"
            entries = r.mapping(item, path, "a target", "{name: truck, at: [8, 2]}")
            if entries is None:
                continue
            r.check_keys(entries, TARGET_KEYS, path, "a target")
            name = f"target-{index + 1}"
            if "name" in entries:
                name = (
                    r.name(entries["name"].value, f"{path}.name", "the target's name", "truck")
                    or name
                )
            if "at" not in entries:
                r.error(
                    item,
                    f"{path}.at",
                    "missing-key",
                    "a target has no position 'at'",
                    "add 'at: [x, y]'",
                )
                continue
            point = r.point(entries["at"].value, f"{path}.at", "the target's position")
            sensors: tuple[str, ...] = ()
            if "sensor" in entries:
                sensor = r.name(entries["sensor"].value, f"{path}.sensor", "the sensor", "Target")
                sensors = (sensor,) if sensor else ()
            if point is not None:
                out.append(TargetSpec(name, point, sensors))
        return out

    def roles(self, fields: dict[str, Entry]) -> Roles:
        r = self.r
        if "roles" not in fields:
            return Roles()
        entries = r.mapping(
            fields["roles"].value, "world.roles", "world.roles", "{fuel: [Fuel]}", null_ok=True
        )
        if entries is None:
            return Roles()
        r.check_keys(entries, ROLE_KEYS, "world.roles", "world.roles")
        default = Roles()
        chosen: dict[str, tuple[str, ...]] = {}
        for key in ROLE_KEYS:
            if key in entries:
                chosen[key] = tuple(
                    n
                    for n, _ in r.names(
                        entries[key].value, f"world.roles.{key}", f"world.roles.{key}", "[Fuel]"
                    )
                )
        return Roles(**{k: chosen.get(k, getattr(default, k)) for k in ROLE_KEYS})

    def faults(
        self,
        fields: dict[str, Entry],
        vehicles: list[VehicleSpec],
        sensors: dict[str, tuple[str, ...] | None],
    ) -> list[FaultSpec]:
        r = self.r
        if "faults" not in fields:
            return []
        ids = [v.id for v in vehicles]
        out: list[FaultSpec] = []
        items = r.seq(
            fields["faults"].value,
            "world.faults",
            "world.faults",
            "[{at: 30, vehicle: uav-2, fail: Fuel}]",
            null_ok=True,
        )
        for index, item in enumerate(items or []):
            path = f"world.faults[{index}]"
            entries = r.mapping(item, path, "a fault", "{at: 30, vehicle: uav-2, fail: Fuel}")
            if entries is None:
                continue
            r.check_keys(entries, FAULT_KEYS, path, "a fault")
            at = None
            if "at" in entries:
                at = r.number(
                    entries["at"].value,
                    f"{path}.at",
                    "the time of a fault (seconds)",
                    "30",
                    low=0.0,
                )
            else:
                r.error(
                    item,
                    f"{path}.at",
                    "missing-key",
                    "a fault has no time 'at'",
                    "add 'at: SECONDS'",
                )
            vehicle = None
            if "vehicle" in entries:
                node = entries["vehicle"].value
                vehicle = r.name(node, f"{path}.vehicle", "the faulty vehicle", "uav-2")
                if vehicle is not None and vehicle not in ids:
                    close = suggest(vehicle, ids)
                    r.error(
                        node,
                        f"{path}.vehicle",
                        "unknown-vehicle",
                        f"{vehicle} is not a vehicle of the fleet"
                        + (f"; did you mean {close}?" if close else ""),
                        f"use one of {', '.join(ids)}",
                    )
                    vehicle = None
            else:
                r.error(
                    item,
                    f"{path}.vehicle",
                    "missing-key",
                    "a fault has no 'vehicle'",
                    "add 'vehicle: ID'",
                )
            kinds = [k for k in ("fail", "leak", "restore") if k in entries]
            if len(kinds) != 1:
                r.error(
                    item,
                    path,
                    "fault-kind",
                    "a fault must have exactly one of 'fail: SENSOR', 'leak: RATE' or "
                    f"'restore: SENSOR' (this one has {', '.join(kinds) or 'none'})",
                    "for example {at: 30, vehicle: uav-2, fail: Fuel}",
                )
                continue
            kind = kinds[0]
            duration = None
            if "for" in entries:
                duration = r.number(
                    entries["for"].value,
                    f"{path}.for",
                    "the fault's duration (seconds)",
                    "10",
                    low=0.0,
                    strict_low=True,
                )
            sensor: str | None = None
            rate = 0.0
            if kind == "leak":
                rate = (
                    r.number(
                        entries["leak"].value,
                        f"{path}.leak",
                        "the leak rate (fuel per second)",
                        "2.0",
                        low=0.0,
                        strict_low=True,
                    )
                    or 0.0
                )
            else:
                node = entries[kind].value
                sensor = r.name(node, f"{path}.{kind}", "the faulty sensor", "Fuel")
                known = sensors.get(vehicle) if vehicle else None
                if sensor is not None and known is not None and sensor not in known:
                    close = suggest(sensor, known)
                    r.error(
                        node,
                        f"{path}.{kind}",
                        "unknown-sensor",
                        f"{sensor} is not a health sensor of {vehicle}'s playbook"
                        + (f"; did you mean {close}?" if close else ""),
                        f"health sensors are: {', '.join(known) or 'none'}",
                    )
                    sensor = None
                if sensor is None:
                    continue
            if at is None or vehicle is None:
                continue
            out.append(FaultSpec(at, vehicle, kind, sensor, rate, duration))
        return out

    def random_faults(
        self, fields: dict[str, Entry], sensors: dict[str, tuple[str, ...] | None]
    ) -> RandomFaults | None:
        r = self.r
        if "random_faults" not in fields:
            return None
        entries = r.mapping(
            fields["random_faults"].value,
            "world.random_faults",
            "world.random_faults",
            "{rate: 0.01, kinds: [Sensor, leak]}",
        )
        if entries is None:
            return None
        path = "world.random_faults"
        r.check_keys(entries, RANDOM_KEYS, path, path)
        rate = 0.0
        if "rate" in entries:
            rate = (
                r.number(
                    entries["rate"].value,
                    f"{path}.rate",
                    "the fault rate (per vehicle and second)",
                    "0.01",
                    low=0.0,
                    high=1.0,
                )
                or 0.0
            )
        else:
            r.error(
                entries_location(fields["random_faults"].value, self.source),
                f"{path}.rate",
                "missing-key",
                "random_faults has no 'rate'",
                "add 'rate: 0.01' (faults per vehicle per second)",
            )
        kinds: list[str] = []
        every = {s for known in sensors.values() if known for s in known}
        if "kinds" in entries:
            for kind, node in r.names(
                entries["kinds"].value, f"{path}.kinds", f"{path}.kinds", "[Sensor, leak]"
            ):
                if kind != "leak" and every and kind not in every:
                    r.error(
                        node,
                        f"{path}.kinds",
                        "unknown-sensor",
                        f"{kind} is neither 'leak' nor a health sensor of the fleet's playbooks",
                        f"use leak or one of {', '.join(sorted(every))}",
                    )
                    continue
                kinds.append(kind)
        else:
            kinds = ["leak", *sorted(every)]
        leak_rate = 1.0
        if "leak_rate" in entries:
            leak_rate = (
                r.number(
                    entries["leak_rate"].value,
                    f"{path}.leak_rate",
                    "the leak rate",
                    "1.0",
                    low=0.0,
                    strict_low=True,
                )
                or 1.0
            )
        duration = None
        if "for" in entries:
            duration = r.number(
                entries["for"].value,
                f"{path}.for",
                "the duration of a random fault",
                "10",
                low=0.0,
                strict_low=True,
            )
        seed = 0
        if "seed" in entries:
            seed = r.integer(entries["seed"].value, f"{path}.seed", "the seed", "7") or 0
        return RandomFaults(rate, tuple(kinds), leak_rate, duration, seed)

    def zenoh(self, top: dict[str, Entry]) -> ZenohSettings:
        r = self.r
        default = ZenohSettings()
        if "zenoh" not in top:
            return default
        entries = r.mapping(
            top["zenoh"].value, "zenoh", "zenoh", "{listen: [tcp/127.0.0.1:7447]}", null_ok=True
        )
        if entries is None:
            return default
        r.check_keys(entries, ZENOH_KEYS, "zenoh", "zenoh")
        mode = default.mode
        if "mode" in entries:
            text = r.string(entries["mode"].value, "zenoh.mode", "zenoh.mode", "peer")
            if text is not None and text not in ("peer", "client"):
                r.error(
                    entries["mode"].value,
                    "zenoh.mode",
                    "bad-choice",
                    f"zenoh.mode must be peer or client, not '{text}'",
                    "write mode: peer (vehicles are peers) or client (with a Zenoh router)",
                )
            elif text is not None:
                mode = text  # type: ignore[assignment]
        tls = self.tls(entries)
        if tls is not None:  # nothing listens or connects in plain TCP
            default = ZenohSettings(
                listen=(DEFAULT_TLS_ENDPOINT,), connect=(DEFAULT_TLS_ENDPOINT,), tls=tls
            )
        listen = self.endpoints(entries, "listen", default.listen, tls="tls" in entries)
        connect = self.endpoints(entries, "connect", default.connect, tls="tls" in entries)
        multicast = default.multicast_scouting
        if "multicast_scouting" in entries:
            value = r.boolean(
                entries["multicast_scouting"].value,
                "zenoh.multicast_scouting",
                "zenoh.multicast_scouting",
                "false",
            )
            multicast = bool(value) if value is not None else multicast
        gossip = default.gossip
        if "gossip" in entries:
            value = r.boolean(entries["gossip"].value, "zenoh.gossip", "zenoh.gossip", "false")
            gossip = bool(value) if value is not None else gossip
        lease = default.lease_ms
        if "lease_ms" in entries:
            number = r.integer(
                entries["lease_ms"].value, "zenoh.lease_ms", "zenoh.lease_ms", "1000", low=100
            )
            lease = number if number is not None else lease
        return ZenohSettings(mode, listen, connect, multicast, gossip, lease, tls)

    def tls(self, entries: dict[str, Entry]) -> TlsSettings | None:
        """``zenoh.tls: {ca, cert, key}``: PEM files relative to the fleet file, each
        checked now (exists, readable, PEM of the right kind; docs/fleet.md "TLS")."""
        from playcall.fleet.tls import check_pem_file

        r = self.r
        if "tls" not in entries:
            return None
        example = "{ca: certs/ca.pem, cert: certs/fleet.pem, key: certs/fleet-key.pem}"
        node = entries["tls"].value
        section = r.mapping(node, "zenoh.tls", "zenoh.tls", example)
        if section is None:
            return None
        r.check_keys(section, TLS_KEYS, "zenoh.tls", "zenoh.tls")
        paths: dict[str, Path] = {}
        for field_ in TLS_KEYS:
            path = f"zenoh.tls.{field_}"
            if field_ not in section:
                r.error(
                    node,
                    path,
                    "missing-key",
                    f"zenoh.tls has no '{field_}' (it needs ca, cert and key)",
                    f"add '{field_}: FILE.pem' (see docs/fleet.md, section TLS)",
                )
                continue
            value = section[field_].value
            text = r.string(value, path, path, f"certs/{field_}.pem")
            if text is None:
                continue
            resolved = (self.base / text).resolve()
            problem = check_pem_file(resolved, field_, self.base / text)  # type: ignore[arg-type]
            if problem is not None:
                r.error(value, path, problem.code, problem.message, problem.fix)
                continue
            paths[field_] = resolved
        if len(paths) != len(TLS_KEYS):
            return None
        return TlsSettings(paths["ca"], paths["cert"], paths["key"])

    def endpoints(
        self,
        entries: dict[str, Entry],
        key: str,
        default: tuple[str, ...],
        *,
        tls: bool = False,
    ) -> tuple[str, ...]:
        r = self.r
        if key not in entries:
            return default
        path = f"zenoh.{key}"
        out: list[str] = []
        items = r.seq(entries[key].value, path, path, "[tcp/127.0.0.1:7447]")
        for index, item in enumerate(items or []):
            text = r.string(item, f"{path}[{index}]", "an endpoint", "tcp/127.0.0.1:7447")
            if text is None:
                continue
            match = ENDPOINT.match(text)
            if match is None or int(match.group(3)) > 65535:
                r.error(
                    item,
                    f"{path}[{index}]",
                    "bad-endpoint",
                    f"'{text}' is not a Zenoh endpoint PROTOCOL/HOST:PORT",
                    "for example tcp/127.0.0.1:7447",
                )
                continue
            if tls and match.group(1) != "tls":
                r.error(
                    item,
                    f"{path}[{index}]",
                    "plain-endpoint",
                    f"'{text}' is not a TLS endpoint, and with zenoh.tls nothing may "
                    f"{'listen' if key == 'listen' else 'connect'} in plain "
                    f"{match.group(1).upper()}",
                    f"write tls/{text.split('/', 1)[1]}",
                )
                continue
            out.append(text)
        return tuple(out)

    def security(self, top: dict[str, Entry]) -> SecuritySettings:
        r = self.r
        default = SecuritySettings()
        if "security" not in top:
            return default
        entries = r.mapping(
            top["security"].value, "security", "security", "{window_s: 30}", null_ok=True
        )
        if entries is None:
            return default
        r.check_keys(entries, SECURITY_KEYS, "security", "security")
        window = default.window_s
        skew = default.max_skew_s
        if "window_s" in entries:
            window = (
                r.number(
                    entries["window_s"].value,
                    "security.window_s",
                    "security.window_s",
                    "30",
                    low=0.1,
                    high=3600,
                )
                or window
            )
        if "max_skew_s" in entries:
            value = r.number(
                entries["max_skew_s"].value,
                "security.max_skew_s",
                "security.max_skew_s",
                "1.0",
                low=0.0,
                high=3600,
            )
            skew = value if value is not None else skew
        return SecuritySettings(window, skew)

    def log(self, top: dict[str, Entry]) -> LogSettings:
        r = self.r
        default = LogSettings()
        if "log" not in top:
            return default
        entries = r.mapping(
            top["log"].value, "log", "log", "{synchronous: NORMAL}", null_ok=True
        )
        if entries is None:
            return default
        r.check_keys(entries, LOG_KEYS, "log", "log")
        synchronous = default.synchronous
        states = default.states
        if "synchronous" in entries:
            text = r.string(
                entries["synchronous"].value, "log.synchronous", "log.synchronous", "NORMAL"
            )
            if text is not None and text.upper() not in ("NORMAL", "FULL"):
                r.error(
                    entries["synchronous"].value,
                    "log.synchronous",
                    "bad-choice",
                    f"log.synchronous must be NORMAL or FULL, not '{text}'",
                    "write synchronous: NORMAL (survives a crash of the process) "
                    "or FULL (also a power loss)",
                )
            elif text is not None:
                synchronous = text.upper()  # type: ignore[assignment]
        if "states" in entries:
            text = r.string(entries["states"].value, "log.states", "log.states", "changes")
            if text is not None and text not in ("changes", "all"):
                r.error(
                    entries["states"].value,
                    "log.states",
                    "bad-choice",
                    f"log.states must be changes or all, not '{text}'",
                    "write states: changes (log a state when it changes) or all",
                )
            elif text is not None:
                states = text  # type: ignore[assignment]
        return LogSettings(synchronous, states)

    def script(
        self, top: dict[str, Entry], vehicles: list[VehicleSpec], teams: dict[str, list[str]]
    ) -> list[ScriptCall]:
        r = self.r
        if "script" not in top:
            return []
        ids = [v.id for v in vehicles]
        out: list[ScriptCall] = []
        items = r.seq(
            top["script"].value,
            "script",
            "script",
            "[{at: 1, call: PLAY, team: TEAM}]",
            null_ok=True,
        )
        for index, item in enumerate(items or []):
            path = f"script[{index}]"
            entries = r.mapping(
                item, path, "a scripted call", "{at: 1, call: PLAY, vehicle: VEHICLE}"
            )
            if entries is None:
                continue
            r.check_keys(entries, SCRIPT_KEYS, path, "a scripted call")
            at = None
            if "at" in entries:
                at = r.number(
                    entries["at"].value, f"{path}.at", "the time of a call (seconds)", "1", low=0.0
                )
            else:
                r.error(
                    item,
                    f"{path}.at",
                    "missing-key",
                    "a scripted call has no time 'at'",
                    "add 'at: SECONDS'",
                )
            play: str | None = None
            if "call" in entries:
                node = entries["call"].value
                if not is_null(node):
                    play = r.string(node, f"{path}.call", "the play", "PLAY")
            else:
                r.error(
                    item,
                    f"{path}.call",
                    "missing-key",
                    "a scripted call has no 'call' (a play, or null to cancel)",
                    "add 'call: PLAY'",
                )
                continue
            targets = [k for k in ("vehicle", "team") if k in entries]
            if len(targets) != 1:
                r.error(
                    item,
                    path,
                    "call-target",
                    "a scripted call needs exactly one of 'vehicle' and 'team'",
                    "add 'vehicle: ID' or 'team: NAME'",
                )
                continue
            which = targets[0]
            node = entries[which].value
            name = r.name(node, f"{path}.{which}", f"the {which}", "uav-1")
            if name is None:
                continue
            members: list[str]
            if which == "vehicle":
                if name not in ids:
                    r.error(
                        node,
                        f"{path}.vehicle",
                        "unknown-vehicle",
                        f"{name} is not a vehicle of the fleet",
                        f"use one of {', '.join(ids)}",
                    )
                    continue
                members = [name]
            else:
                if name not in teams:
                    r.error(
                        node,
                        f"{path}.team",
                        "unknown-team",
                        f"{name} is not a team of the fleet",
                        f"use one of {', '.join(teams) or '(declare teams first)'}",
                    )
                    continue
                members = teams[name]
            if play is not None:
                for member in members:
                    playbook = next(
                        (
                            p
                            for path_, p in self.playbooks.items()
                            for v in vehicles
                            if v.id == member and v.playbook == path_
                        ),
                        None,
                    )
                    if playbook is not None and play not in playbook.commands:
                        r.error(
                            entries["call"].value,
                            f"{path}.call",
                            "unknown-play",
                            f"{member}'s playbook {playbook.name} has no play {play}",
                            f"its plays are: {', '.join(playbook.commands)}",
                        )
                        break
            if at is not None:
                out.append(
                    ScriptCall(
                        at,
                        play,
                        name if which == "vehicle" else None,
                        name if which == "team" else None,
                    )
                )
        return sorted(out, key=lambda c: c.at)

    def constraints(
        self, top: dict[str, Entry], vehicles: list[VehicleSpec], teams: dict[str, list[str]]
    ) -> list[TeamConstraint]:
        """``constraints:``, the team constraints (read by :mod:`playcall.team.constraints`,
        docs/team.md), against the vehicles' playbooks and the teams."""
        from playcall.team.constraints import read_constraints

        def playbook_of(spec: VehicleSpec) -> Playbook | None:
            if spec.playbook is None:
                return None
            key = spec.playbook.resolve()
            return next((p for k, p in self.playbooks.items() if k.resolve() == key), None)

        playbooks = {v.id: playbook_of(v) for v in vehicles}
        unloaded = {v.id for v in vehicles if v.playbook is not None and playbooks[v.id] is None}
        node = top["constraints"].value if "constraints" in top else None
        if node is not None and is_null(node):
            node = None  # an empty section, as every optional section of the file
        return read_constraints(self.r, node, self.text, self.source, playbooks, unloaded, teams)


def entries_location(node: Node, source: str) -> SourceLocation:
    return node_location(node, source)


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
    loader = _FleetLoader(text, source)
    fleet = loader.run()
    if fleet is None or loader.r.errors:
        raise InputError(_sorted(loader.r.errors, source))
    return fleet


def load_fleet(path: str | Path) -> Fleet:
    """Read and validate the fleet file at ``path``."""
    return parse_fleet(read_source(path, "fleet"), str(path))


__all__ = ["load_fleet", "parse_fleet"]
