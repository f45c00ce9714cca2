"""The mission log: every call, sensor change, transition, task, fallback and connection
event of a mission, durably in SQLite, and its replay (docs/fleet.md, "Mission log").

Durability: the database is in WAL mode and every record is its own transaction,
committed before the writer goes on. With ``synchronous=NORMAL`` (the default) a
committed record survives a crash or kill of the writing process (it is in the WAL file
the operating system holds); only a power loss or an operating-system crash may lose the
last records. ``synchronous=FULL`` also syncs the WAL to disk at every commit, which
survives a power loss, at the cost of one fsync per record. Several processes may write
one log file on one machine (WAL allows one writer at a time; others wait up to
:data:`BUSY_TIMEOUT_MS`).

Closing: the last writer to close a log checkpoints it and switches it back to rollback
mode (``journal_mode=DELETE``), so a finished log is one file, with no ``-wal`` or
``-shm`` beside it, that readers open read-only without creating either (the next
writer switches it to WAL again). Readers (:func:`read_records`, :func:`replay`) never
write: a log in WAL mode without a ``-wal`` file (closed by an older writer) is read as
immutable, so reading it leaves nothing behind either.

Every record names its ``source`` (a vehicle ID, or ``operator:<id>``), the writer's
``boot`` (one per start of an agent or operator) and a ``seq`` that counts from 0 for
every (source, boot) without gaps, so a record can be inserted twice harmlessly
(``INSERT OR IGNORE``) and a missing one is detected.

Replay (:func:`replay`): for every boot of a vehicle, a fresh
:class:`~playcall.runtime.executor.Executor` of the logged controller is reset with the
logged initial inputs and stepped with every logged input valuation; each answer (state,
every variable's value, the executor's events) must equal the logged one.

Why one module of this size: the schema, the writer, the reader and the replay stay
together: the replay reads exactly what the writer writes, and the schema is their
contract.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import re
import sqlite3
import threading
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from playcall.controller.jsonio import controller_from_json, controller_to_json
from playcall.controller.symbolic import AnyController
from playcall.errors import Diagnostic, InputError, PlaycallError, SourceLocation, plural

SCHEMA_VERSION = 1
BUSY_TIMEOUT_MS = 10_000

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS controllers (
    hash     TEXT PRIMARY KEY,     -- SHA-256 of the compact controller JSON
    name     TEXT NOT NULL,
    vehicles TEXT NOT NULL,        -- JSON list of vehicle IDs
    json     TEXT NOT NULL         -- the controller file (docs/controller-format.md)
);
CREATE TABLE IF NOT EXISTS events (
    id       INTEGER PRIMARY KEY AUTOINCREMENT,
    ts_ms    INTEGER NOT NULL,     -- writer's wall clock, ms since the Unix epoch
    source   TEXT NOT NULL,        -- vehicle ID or operator:<id>
    boot     TEXT NOT NULL,        -- one per start of the writer
    seq      INTEGER NOT NULL,     -- 0, 1, 2 ... per (source, boot)
    vehicle  TEXT,                 -- the vehicle concerned (NULL: the whole fleet)
    kind     TEXT NOT NULL,        -- boot, reset, transition, call, rejected, ...
    step     INTEGER,              -- the executor's step (reset, transition)
    sim_time REAL,                 -- simulated time in seconds (simulated vehicles)
    data     TEXT NOT NULL,        -- the record's JSON object
    UNIQUE (source, boot, seq)
);
CREATE INDEX IF NOT EXISTS events_by_vehicle ON events (vehicle, kind);
"""

KINDS = (
    "boot",  # an agent starts: its controller, options
    "reset",  # the executor's initial state
    "transition",  # one executor step: inputs, state, values, events
    "call",  # an accepted play call
    "rejected",  # a message that was not accepted, with the reason
    "sensors",  # sensor readings changed (simulated, or from a message)
    "fault",  # a simulated fault was injected
    "task",  # a task message was emitted
    "fallback",  # an executor event: assumption-violation, fallback, resynchronized ...
    "state",  # a state message (only with log.states: all)
    "connection",  # the agent's session opened; a Zenoh connection went up or down
    "vehicle-lost",  # the operator saw a vehicle's liveliness token disappear
    "vehicle-found",  # ... appear
    "call-sent",  # the operator sent a call
    "stop",  # an agent stops
    "region",  # a simulated vehicle's body entered another region
    "directed",  # a directed vehicle applied its coordinator's directive (docs/team.md)
    "team-directive",  # the coordinator sent a vehicle its part of a joint step
    "team-hold",  # the coordinator holds a directive back until a constraint allows it
    "team-alert",  # a team alert: a vehicle the coordinator relies on lost, a cover lost
    "team-fallback",  # the team's safe fallback starts or ends
    "team-contracts",  # the contracts station starts: the rings and the hold bound
)


class MissionLogError(PlaycallError):
    """The mission log cannot be opened or read."""


@dataclass(frozen=True, slots=True)
class Record:
    ts_ms: int
    source: str
    boot: str
    seq: int
    kind: str
    data: Mapping[str, Any]
    vehicle: str | None = None
    step: int | None = None
    sim_time: float | None = None
    id: int | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "ts_ms": self.ts_ms,
            "source": self.source,
            "boot": self.boot,
            "seq": self.seq,
            "kind": self.kind,
            "vehicle": self.vehicle,
            "step": self.step,
            "sim_time": self.sim_time,
            "data": dict(self.data),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Record:
        try:
            return cls(
                ts_ms=int(data["ts_ms"]),
                source=str(data["source"]),
                boot=str(data["boot"]),
                seq=int(data["seq"]),
                kind=str(data["kind"]),
                data=dict(data["data"]),
                vehicle=None if data.get("vehicle") is None else str(data["vehicle"]),
                step=None if data.get("step") is None else int(data["step"]),
                sim_time=None if data.get("sim_time") is None else float(data["sim_time"]),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise MissionLogError(f"malformed log record: {error}") from None


_JSON_CACHE: dict[int, tuple[weakref.ref[AnyController], str, str]] = {}
_JSON_LOCK = threading.Lock()


def controller_json(controller: AnyController) -> tuple[str, str]:
    """The compact JSON of a controller and its SHA-256 (computed once per controller
    object: a fleet's agents usually share one)."""
    with _JSON_LOCK:
        cached = _JSON_CACHE.get(id(controller))
        if cached is not None and cached[0]() is controller:
            return cached[1], cached[2]
    text = json.dumps(controller_to_json(controller), separators=(",", ":"), sort_keys=True)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    with _JSON_LOCK:
        _JSON_CACHE[id(controller)] = (weakref.ref(controller), text, digest)
        for key in [k for k, (ref, _, _) in _JSON_CACHE.items() if ref() is None]:
            del _JSON_CACHE[key]
    return text, digest


class MissionLog:
    """A mission log file, open for writing (thread-safe: one connection, one lock)."""

    def __init__(
        self,
        path: str | Path,
        *,
        synchronous: Literal["NORMAL", "FULL"] = "NORMAL",
        clock: Any = time.time,
    ) -> None:
        self.path = Path(path)
        self.synchronous = synchronous
        self._clock = clock
        self._lock = threading.Lock()
        self._seq: dict[tuple[str, str], int] = {}
        self._controllers: set[str] = set()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            conn = sqlite3.connect(
                str(self.path),
                timeout=BUSY_TIMEOUT_MS / 1000,
                isolation_level=None,
                check_same_thread=False,
            )
            conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
            mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            if str(mode).lower() != "wal":
                raise MissionLogError(f"{self.path}: cannot use WAL mode (got {mode})")
            conn.execute(f"PRAGMA synchronous = {synchronous}")
            conn.executescript(SCHEMA)
            conn.execute(
                "INSERT OR IGNORE INTO meta (key, value) VALUES ('schema', ?)",
                (str(SCHEMA_VERSION),),
            )
        except sqlite3.Error as error:
            raise MissionLogError(f"cannot open the mission log {self.path}: {error}") from None
        self._conn: sqlite3.Connection | None = conn

    # --- writing ------------------------------------------------------------------

    def add_controller(self, controller: AnyController) -> str:
        text, digest = controller_json(controller)
        return self.add_controller_json(text, digest)

    def add_controller_json(self, text: str, digest: str | None = None) -> str:
        digest = digest or hashlib.sha256(text.encode("utf-8")).hexdigest()
        if digest in self._controllers:
            return digest
        data = json.loads(text)
        with self._lock:
            conn = self._connection()
            conn.execute(
                "INSERT OR IGNORE INTO controllers (hash, name, vehicles, json) "
                "VALUES (?, ?, ?, ?)",
                (digest, str(data.get("name", "")), json.dumps(data.get("vehicles", [])), text),
            )
            self._controllers.add(digest)
        return digest

    def write(
        self,
        source: str,
        boot: str,
        kind: str,
        data: Mapping[str, Any],
        *,
        vehicle: str | None = None,
        step: int | None = None,
        sim_time: float | None = None,
        ts_ms: int | None = None,
    ) -> Record:
        """Append a record (committed when this returns) and return it."""
        stamp = int(self._clock() * 1000) if ts_ms is None else ts_ms
        payload = json.dumps(dict(data), separators=(",", ":"), sort_keys=True)
        with self._lock:
            conn = self._connection()
            seq = self._seq.get((source, boot), 0)
            cursor = conn.execute(
                "INSERT INTO events (ts_ms, source, boot, seq, vehicle, kind, step, sim_time, "
                "data) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (stamp, source, boot, seq, vehicle, kind, step, sim_time, payload),
            )
            self._seq[(source, boot)] = seq + 1
            ident = cursor.lastrowid
        return Record(stamp, source, boot, seq, kind, dict(data), vehicle, step, sim_time, ident)

    def insert(self, record: Record) -> bool:
        """Insert a record written elsewhere (e.g. received on the log feed); False if it
        was already there."""
        payload = json.dumps(dict(record.data), separators=(",", ":"), sort_keys=True)
        with self._lock:
            conn = self._connection()
            cursor = conn.execute(
                "INSERT OR IGNORE INTO events (ts_ms, source, boot, seq, vehicle, kind, step, "
                "sim_time, data) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    record.ts_ms,
                    record.source,
                    record.boot,
                    record.seq,
                    record.vehicle,
                    record.kind,
                    record.step,
                    record.sim_time,
                    payload,
                ),
            )
            return cursor.rowcount > 0

    def recent(self, source: str, kind: str, since_ms: int) -> list[Record]:
        """The records of ``kind`` that ``source`` wrote since ``since_ms`` (any boot)."""
        with self._lock:
            rows = (
                self._connection()
                .execute(
                    "SELECT id, ts_ms, source, boot, seq, vehicle, kind, step, sim_time, data "
                    "FROM events WHERE source = ? AND kind = ? AND ts_ms >= ? ORDER BY id",
                    (source, kind, since_ms),
                )
                .fetchall()
            )
        return [
            Record(ts, src, boot, seq, k, json.loads(data), vehicle, step, sim_time, ident)
            for ident, ts, src, boot, seq, vehicle, k, step, sim_time, data in rows
        ]

    def close(self) -> None:
        """Close the log; the last writer also checkpoints it and leaves it in rollback
        mode, one file without ``-wal`` and ``-shm`` (see the module docstring). Other
        writers still at work make the switch fail at once, harmlessly: the last of
        them does it."""
        with self._lock:
            conn, self._conn = self._conn, None
        if conn is None:
            return
        with contextlib.suppress(sqlite3.Error):
            conn.execute("PRAGMA busy_timeout = 0")  # others writing: do not wait for them
            conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            conn.execute("PRAGMA journal_mode = DELETE")
        conn.close()

    def __enter__(self) -> MissionLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _connection(self) -> sqlite3.Connection:
        if self._conn is None:
            raise MissionLogError(f"the mission log {self.path} is closed")
        return self._conn


# --- reading ------------------------------------------------------------------------------


def _closed_wal(path: Path) -> bool:
    """Whether ``path`` is a database in WAL mode that nobody is writing: its header says
    WAL (file format bytes 18 and 19 are 2) and there is no ``-wal`` beside it. A
    read-only connection to it would create ``-wal`` and ``-shm`` and could not remove
    them; with nothing in a WAL, the file alone is the whole database."""
    try:
        with path.open("rb") as stream:
            header = stream.read(20)
    except OSError:
        return False
    wal = path.with_name(path.name + "-wal")
    return (
        header[:16] == b"SQLite format 3\x00"
        and header[18:20] == b"\x02\x02"
        and (not wal.exists())
    )


def _open_read(path: Path) -> sqlite3.Connection:
    if not path.is_file():
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(path)),
                    f"mission log not found: {path}",
                    "pass the file given to --log",
                    "file-not-found",
                )
            ]
        )
    try:
        conn = sqlite3.connect(
            f"{path.resolve().as_uri()}?mode=ro{'&immutable=1' if _closed_wal(path) else ''}",
            uri=True,
            timeout=BUSY_TIMEOUT_MS / 1000,
        )
        conn.execute("SELECT count(*) FROM events").fetchone()
        conn.execute("SELECT count(*) FROM controllers").fetchone()
    except sqlite3.Error as error:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(str(path)),
                    f"not a playcall mission log: {error}",
                    "pass a file written by `playcall fleet --log` or `playcall vehicle --log`",
                    "bad-mission-log",
                )
            ]
        ) from None
    return conn


def read_records(paths: Sequence[str | Path]) -> list[Record]:
    """Every record of the logs, each (source, boot, seq) once, in commit order of the
    first file that has it."""
    seen: set[tuple[str, str, int]] = set()
    out: list[Record] = []
    for path in paths:
        conn = _open_read(Path(path))
        try:
            rows = conn.execute(
                "SELECT id, ts_ms, source, boot, seq, vehicle, kind, step, sim_time, data "
                "FROM events ORDER BY id"
            ).fetchall()
        finally:
            conn.close()
        for ident, ts, source, boot, seq, vehicle, kind, step, sim_time, data in rows:
            key = (source, boot, seq)
            if key in seen:
                continue
            seen.add(key)
            out.append(
                Record(
                    ts, source, boot, seq, kind, json.loads(data), vehicle, step, sim_time, ident
                )
            )
    return out


def read_controllers(paths: Sequence[str | Path]) -> dict[str, str]:
    out: dict[str, str] = {}
    for path in paths:
        conn = _open_read(Path(path))
        try:
            for digest, text in conn.execute("SELECT hash, json FROM controllers"):
                out.setdefault(str(digest), str(text))
        finally:
            conn.close()
    return out


# --- replay ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Divergence:
    vehicle: str
    boot: str
    step: int | None
    seq: int | None
    what: str
    expected: Any = None
    got: Any = None

    def describe(self) -> str:
        where = f"{self.vehicle} (boot {self.boot})"
        if self.step is not None:
            where += f" step {self.step}"
        if self.seq is not None:
            where += f" [record seq {self.seq}]"
        text = f"{where}: {self.what}"
        if self.expected is not None or self.got is not None:
            text += f"\n    logged:   {json.dumps(self.expected, sort_keys=True)}"
            text += f"\n    replayed: {json.dumps(self.got, sort_keys=True)}"
        return text


@dataclass(frozen=True, slots=True)
class ReplayResult:
    boots: int
    transitions: int
    vehicles: tuple[str, ...]
    divergence: Divergence | None = None
    records: int = 0

    @property
    def ok(self) -> bool:
        return self.divergence is None

    def summary(self) -> str:
        if self.divergence is None:
            return (
                f"replay OK: {plural(self.transitions, 'transition')} of "
                f"{plural(len(self.vehicles), 'vehicle')} in {plural(self.boots, 'run')} "
                f"reproduced exactly ({plural(self.records, 'record')})"
            )
        return "replay DIVERGES at " + self.divergence.describe()


def _events(result: Any) -> list[str]:
    return [e.kind for e in result.events]


def _team_aliases(boot: Record) -> dict[str, str]:
    """A team coordinator's boot (``team`` and ``vehicles`` in its data): an alias per
    vehicle ID. Its joint controller names variables ``uav-1.region``, which the formula
    reader of controller files does not take (a ``-`` in a name), so it is read with the
    IDs aliased (``team_v0.region``) and its answers compared under the real names."""
    vehicles = boot.data.get("vehicles")
    if "team" not in boot.data or not isinstance(vehicles, list):
        return {}
    return {str(v): f"team_v{k}" for k, v in enumerate(vehicles)}


def _alias_text(text: str, aliases: Mapping[str, str]) -> str:
    for vehicle in sorted(aliases, key=len, reverse=True):
        pattern = r"(?<![\w.-])" + re.escape(vehicle) + r"\."
        text = re.sub(pattern, aliases[vehicle] + ".", text)
    return text


def _unalias(values: Mapping[str, int], aliases: Mapping[str, str]) -> dict[str, int]:
    back = {alias + ".": vehicle + "." for vehicle, alias in aliases.items()}
    out: dict[str, int] = {}
    for name, value in values.items():
        head, dot, rest = name.partition(".")
        out[back.get(head + dot, head + dot) + rest if dot else name] = value
    return out


def replay(paths: Sequence[str | Path]) -> ReplayResult:
    """Re-run every vehicle run of the logs and compare (see the module docstring)."""
    from playcall.runtime.executor import ExecutorError
    from playcall.runtime.symbolic import make_executor

    records = read_records(paths)
    controllers = read_controllers(paths)
    boots = [r for r in records if r.kind == "boot"]
    by_run: dict[tuple[str, str], list[Record]] = {}
    for record in records:
        by_run.setdefault((record.source, record.boot), []).append(record)
    transitions = 0
    vehicles: list[str] = []
    loaded: dict[str, AnyController] = {}

    def result_of(divergence: Divergence | None) -> ReplayResult:
        return ReplayResult(len(boots), transitions, tuple(vehicles), divergence, len(records))

    for boot in boots:
        vehicle = boot.vehicle or boot.source
        if vehicle not in vehicles:
            vehicles.append(vehicle)
        run = sorted(by_run.get((boot.source, boot.boot), []), key=lambda r: r.seq)
        for expected_seq, record in enumerate(run):
            if record.seq != expected_seq:
                return result_of(
                    Divergence(
                        vehicle,
                        boot.boot,
                        None,
                        expected_seq,
                        f"the log is incomplete: records {expected_seq}..{record.seq - 1} "
                        "are missing",
                    )
                )
        digest = str(boot.data.get("controller", ""))
        if digest not in controllers:
            return result_of(
                Divergence(
                    vehicle, boot.boot, None, boot.seq, f"controller {digest} is not in the log"
                )
            )
        aliases = _team_aliases(boot)
        if digest not in loaded:
            text = _alias_text(controllers[digest], aliases) if aliases else controllers[digest]
            loaded[digest] = controller_from_json(json.loads(text), f"log:{digest}")
        executor = make_executor(loaded[digest])
        started = False
        for record in run:
            if record.kind not in ("reset", "transition"):
                continue
            data = record.data
            inputs = {str(k): int(v) for k, v in dict(data.get("inputs", {})).items()}
            if aliases:
                inputs = {_alias_text(k, aliases): v for k, v in inputs.items()}
            try:
                if record.kind == "reset":
                    result = executor.reset(inputs)
                    started = True
                elif not started:
                    return result_of(
                        Divergence(
                            vehicle,
                            boot.boot,
                            record.step,
                            record.seq,
                            "a transition before the reset",
                        )
                    )
                else:
                    result = executor.step(inputs)
                    transitions += 1
            except ExecutorError as error:
                return result_of(
                    Divergence(
                        vehicle,
                        boot.boot,
                        record.step,
                        record.seq,
                        f"the executor refuses the logged inputs: {error}",
                    )
                )
            logged = {
                "step": data.get("step"),
                "state": data.get("state"),
                "values": dict(data.get("values", {})),
                "events": [e[0] if isinstance(e, list) else e for e in data.get("events", [])],
            }
            got = {
                "step": result.step,
                "state": result.state,
                "values": _unalias(result.values, aliases) if aliases else dict(result.values),
                "events": _events(result),
            }
            if logged != got:
                differing = [k for k in logged if logged[k] != got[k]]
                return result_of(
                    Divergence(
                        vehicle,
                        boot.boot,
                        record.step,
                        record.seq,
                        f"the replayed {record.kind} differs in {', '.join(differing)}",
                        {k: logged[k] for k in differing},
                        {k: got[k] for k in differing},
                    )
                )
    return result_of(None)


__all__ = [
    "KINDS",
    "SCHEMA",
    "Divergence",
    "MissionLog",
    "MissionLogError",
    "Record",
    "ReplayResult",
    "controller_json",
    "read_controllers",
    "read_records",
    "replay",
]
