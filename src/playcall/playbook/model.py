"""The validated Playbook: immutable, with the source position of every field.

A Playbook (Apker, Johnson and Humphrey, "LTL Templates for Play-Calling Supervisory
Control", section IV.A) holds, for the vehicles that load its controller: a map of
mutually exclusive regions and their adjacency, the behaviors (CMASI tasks) and sensors
the plays refer to, the Play Structures (Table 1) and the Contingency Structures
(Table 2), plus optional user assumptions and guarantees in formula syntax.

This layer knows nothing of BDDs or of the GR(1) encoding; :mod:`playcall.spec` turns a
Playbook into a :class:`~playcall.spec.model.GR1Spec`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.errors import Diagnostic, SourceLocation
from playcall.ltl.ast import Formula

SensorKind: TypeAlias = Literal["mission", "health"]
AdjacencyMode: TypeAlias = Literal["star", "explicit", "geometry"]
ContingencySemantics: TypeAlias = Literal["triggered", "paper"]

Point: TypeAlias = tuple[float, float]
Locations: TypeAlias = tuple[tuple[str, SourceLocation], ...]


def _where(locations: Locations, field: str, default: SourceLocation | None) -> SourceLocation:
    for name, loc in locations:
        if name == field:
            return loc
    for name, loc in locations:
        if name == "":
            return SourceLocation(loc.file, loc.line, loc.column, field)
    if default is not None:
        return default
    return SourceLocation("<playbook>", 0, 0, field)


class _Located:
    """Mixin: ``where(field)`` gives the source location of a field of this object."""

    __slots__ = ()
    locations: Locations

    def where(self, field: str = "") -> SourceLocation:
        return _where(self.locations, field, None)


@dataclass(frozen=True, slots=True)
class Region(_Located):
    name: str
    polygon: tuple[Point, ...] | None = None
    description: str = ""
    locations: Locations = ()


@dataclass(frozen=True, slots=True)
class Behavior(_Located):
    name: str
    task: str = ""  # CMASI task type, e.g. AreaSearchTask
    parameters: tuple[tuple[str, object], ...] = ()
    description: str = ""
    locations: Locations = ()


@dataclass(frozen=True, slots=True)
class Sensor(_Located):
    """A mission or health sensor (environment proposition).

    Shorthand assumptions (each becomes an environment formula with provenance
    ``sensor``):

    * ``holds_until: B`` — once true, the sensor stays true until behavior B is performed:
      □((S ∧ ¬B) → ◯S). For a mission sensor such as DataOut ("storage full until
      DeliverData").
    * ``restored_by: B`` — performing B persistently brings the sensor back:
      □◇(B → S). For a health sensor such as Fuel ("refuelling restores fuel").
    """

    name: str
    kind: SensorKind
    description: str = ""
    holds_until: str | None = None
    restored_by: str | None = None
    locations: Locations = ()


@dataclass(frozen=True, slots=True)
class SensorLiteral:
    """A mission sensor as a literal: ``Target`` or ``!Target``."""

    sensor: str
    positive: bool = True

    def __str__(self) -> str:
        return self.sensor if self.positive else f"!{self.sensor}"


@dataclass(frozen=True, slots=True)
class Play(_Located):
    """A Play Structure (Table 1). The play's key in the file is its Command."""

    command: str
    behavior_1: str
    health: tuple[str, ...]
    region_1: str | None = None
    mission_sensor: SensorLiteral | None = None
    behavior_2: str | None = None
    region_2: str | None = None
    description: str = ""
    locations: Locations = ()


@dataclass(frozen=True, slots=True)
class Contingency(_Located):
    """A Contingency Structure (Table 2)."""

    index: int  # position in the file's list, 0-based
    behavior: str
    health_false: tuple[str, ...]
    health_true: tuple[str, ...] = ()
    region: str | None = None
    name: str = ""  # optional label; default "contingency N" (1-based)
    locations: Locations = ()

    @property
    def label(self) -> str:
        return self.name or f"contingency {self.index + 1}"


@dataclass(frozen=True, slots=True)
class UserFormula(_Located):
    """An assumption or guarantee written by the play designer, parsed."""

    text: str
    formula: Formula
    locations: Locations = ()


@dataclass(frozen=True, slots=True)
class Options:
    """Compiler options a playbook may set under ``options:``.

    * ``contingency``: ``triggered`` (default; Bc only while the listed health sensors
      have failed: □(Bc ↔ (R ∧ ⋀¬Hf ∧ ⋀Ht))) or ``paper`` (the printed (7):
      □(Bc ↔ (R ∧ ⋀Ht))). See docs/semantics.md, fix 3.
    * ``exclusive_behaviors``: if true, behaviors are one enumeration (at most one runs
      at a time, ``idle_behavior`` when none); default false, as in the paper
      (docs/semantics.md, fix 5).
    * ``merge_behaviors``: if true (default), all uses of one behavior are merged into
      one biconditional (docs/semantics.md, fix 2); false reproduces the paper's literal,
      unrealizable encoding.
    * ``adjacency_tolerance``: only for ``adjacency: geometry``; regions are adjacent when
      their boundaries share more than this length, and overlap when their intersection
      is larger than this length times the map's size. ``None`` means the default, 1e-6
      of the map's size (see docs/playbook.md).
    """

    contingency: ContingencySemantics = "triggered"
    exclusive_behaviors: bool = False
    idle_behavior: str = "Idle"
    merge_behaviors: bool = True
    adjacency_tolerance: float | None = None


@dataclass(frozen=True, slots=True)
class Playbook(_Located):
    name: str
    vehicles: tuple[str, ...]
    hub: str
    regions: tuple[Region, ...]
    adjacency: tuple[tuple[str, tuple[str, ...]], ...]  # region -> neighbours (resolved)
    adjacency_mode: AdjacencyMode
    start: str
    behaviors: tuple[Behavior, ...]
    sensors: tuple[Sensor, ...]
    plays: tuple[Play, ...]
    contingencies: tuple[Contingency, ...] = ()
    assumptions: tuple[UserFormula, ...] = ()
    guarantees: tuple[UserFormula, ...] = ()
    options: Options = Options()
    source: str = "<playbook>"
    locations: Locations = ()
    description: str = ""
    # Problems that do not stop compilation (unreachable regions, unused declarations,
    # unknown CMASI task types, ...). Each Diagnostic has a stable ``code``.
    warnings: tuple[Diagnostic, ...] = ()

    # --- lookups ------------------------------------------------------------------

    def region(self, name: str) -> Region:
        return next(r for r in self.regions if r.name == name)

    def behavior(self, name: str) -> Behavior:
        return next(b for b in self.behaviors if b.name == name)

    def sensor(self, name: str) -> Sensor:
        return next(s for s in self.sensors if s.name == name)

    def play(self, command: str) -> Play:
        return next(p for p in self.plays if p.command == command)

    def neighbours(self, region: str) -> tuple[str, ...]:
        for name, near in self.adjacency:
            if name == region:
                return near
        return ()

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.regions)

    @property
    def behavior_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.behaviors)

    @property
    def sensor_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sensors)

    @property
    def commands(self) -> tuple[str, ...]:
        return tuple(p.command for p in self.plays)

    @property
    def mission_sensors(self) -> tuple[Sensor, ...]:
        return tuple(s for s in self.sensors if s.kind == "mission")

    @property
    def health_sensors(self) -> tuple[Sensor, ...]:
        return tuple(s for s in self.sensors if s.kind == "health")
