"""The state the passes of the fleet loader share (:mod:`playcall.fleet.loader`).

A :class:`Context` is the fleet file's :class:`~playcall.nodereader.NodeReader` (every
error goes through it), the readers of the fleet's own values (names that are parts of
Zenoh key expressions, points, lists of names, the optional sections and their
entries), and the playbooks the vehicles name: each loaded once, whatever the spelling
of its path, and looked up by vehicle. The words of the format (keys, reserved names,
the endpoint syntax) are here too.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from pathlib import Path

from yaml.nodes import Node

from playcall.errors import InputError, SourceLocation
from playcall.fleet.model import VehicleSpec
from playcall.nodereader import Entry, NodeReader, join_path
from playcall.playbook.model import Playbook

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
KEY_KEYS = ("key", "key_file", "key_env")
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
OPERATOR_KEYS = ("name", *KEY_KEYS)
ENDPOINT = re.compile(
    r"(tcp|udp|tls|quic|ws|unixsock-stream)/(\[[0-9a-fA-F:.]+\]|[^/:\[\]]+):(\d+)\Z"
)


class Context(NodeReader):
    """One fleet file being loaded: its reader and the playbooks its vehicles name."""

    def __init__(self, text: str, source: str) -> None:
        super().__init__(source, "a fleet file")
        self.text = text
        self.base = Path(source).parent if source not in ("", "<fleet>") else Path(".")
        # the playbooks loaded, by resolved path: (the path as first written, playbook)
        self._playbooks: dict[Path, tuple[Path, Playbook]] = {}
        self._broken: set[Path] = set()  # resolved paths that did not load

    # --- the fleet's values -------------------------------------------------------------

    def name(self, node: Node, path: str, what: str, example: str) -> str | None:
        """A name of the fleet's: also a part of Zenoh key expressions."""
        text = super().name(node, path, what, example)
        if text is None:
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

    def word(
        self, node: Node, path: str, words: Sequence[str], fix: str, *, fold: bool = False
    ) -> str | None:
        """One of ``words`` (``bad-choice`` otherwise; with ``fold`` in any case, given
        back as written in ``words``)."""
        text = self.string(node, path, path, words[0])
        if text is None:
            return None
        chosen = text.upper() if fold else text
        if chosen not in words:
            self.error(
                node, path, "bad-choice", f"{path} must be {' or '.join(words)}, not '{text}'", fix
            )
            return None
        return chosen

    # --- sections and their entries -----------------------------------------------------

    def section(
        self,
        entries: dict[str, Entry],
        key: str,
        path: str,
        keys: Sequence[str],
        example: str,
        *,
        null_ok: bool = True,
    ) -> dict[str, Entry] | None:
        """The entries of the optional mapping ``key`` of ``entries`` (at ``path``), its
        unknown keys reported; None when it is absent or not a mapping."""
        if key not in entries:
            return None
        section = self.mapping(entries[key].value, path, path, example, null_ok=null_ok)
        if section is not None:
            self.check_keys(section, keys, path, path)
        return section

    def records(
        self,
        node: Node,
        path: str,
        example: str,
        what: str,
        item_example: str,
        keys: Sequence[str],
    ) -> Iterator[tuple[int, str, Node, dict[str, Entry]]]:
        """The mappings of the list ``node`` at ``path`` (null: none): index, path, node
        and entries of each (``what``: one of them, e.g. "a fault"), its unknown keys
        reported."""
        items = self.seq(node, path, path, example, null_ok=True)
        for index, item in enumerate(items or []):
            item_path = f"{path}[{index}]"
            entries = self.mapping(item, item_path, what, item_example)
            if entries is None:
                continue
            self.check_keys(entries, keys, item_path, what)
            yield index, item_path, item, entries

    def required(
        self,
        entries: dict[str, Entry],
        key: str,
        owner: Node | SourceLocation,
        path: str,
        what: str,
        fix: str,
    ) -> Node | None:
        """The value of ``key``; a ``missing-key`` error (``what`` has no ...) at
        ``owner`` when it is absent."""
        entry = entries.get(key)
        if entry is None:
            self.error(owner, join_path(path, key), "missing-key", what, fix)
            return None
        return entry.value

    def number_at(
        self,
        entries: dict[str, Entry],
        key: str,
        path: str,
        what: str,
        example: str,
        *,
        low: float | None = None,
        high: float | None = None,
        strict_low: bool = False,
    ) -> float | None:
        """The number ``key`` of ``entries`` (None: absent or wrong, reported)."""
        if key not in entries:
            return None
        return self.number(
            entries[key].value,
            join_path(path, key),
            what,
            example,
            low=low,
            high=high,
            strict_low=strict_low,
        )

    def file_exists(self, file: Path, node: Node, path: str, what: str, more: str = "") -> bool:
        """Whether ``file`` (named at ``node``) is a file; a ``file-not-found`` error
        otherwise (``what``: "key", "playbook"; ``more``: the end of the fix)."""
        if file.is_file():
            return True
        self.error(
            node,
            path,
            "file-not-found",
            f"{what} file not found: {file}",
            "check the path (relative to the fleet file)" + more,
        )
        return False

    # --- the vehicles' playbooks ---------------------------------------------------------

    def load_playbook(self, path: Path, node: Node, field: str) -> Playbook | None:
        """The playbook at ``path`` (named at ``node``), loaded once: a missing file or
        a playbook with errors is reported once (its errors with its own file)."""
        from playcall.playbook import load_playbook

        key = path.resolve()
        if key in self._playbooks:
            return self._playbooks[key][1]
        if key in self._broken:
            return None
        if not self.file_exists(path, node, field, "playbook"):
            self._broken.add(key)
            return None
        try:
            playbook = load_playbook(path)
        except InputError as error:
            self.errors.extend(error.diagnostics)
            self._broken.add(key)
            return None
        self._playbooks[key] = (path, playbook)
        return playbook

    def playbook_of(self, spec: VehicleSpec) -> Playbook | None:
        """The playbook of the vehicle ``spec``, None when it has none or it did not load."""
        if spec.playbook is None:
            return None
        loaded = self._playbooks.get(spec.playbook.resolve())
        return loaded[1] if loaded is not None else None

    def playbooks(self) -> tuple[tuple[Path, Playbook], ...]:
        """Every playbook loaded, with its path as first written, in the order loaded."""
        return tuple(self._playbooks.values())
