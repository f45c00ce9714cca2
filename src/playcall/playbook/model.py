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

from collections.abc import Iterable
from dataclasses import dataclass, replace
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

    ``hold: k`` (health sensors only; docs/semantics.md, fix 8) is not an assumption but
    a filter the specification applies: the plays and contingencies see the sensor
    healthy only after it has read true for k consecutive steps, so one false reading
    counts as a failure for at least k steps (hysteresis). ``None``: the raw sensor.
    """

    name: str
    kind: SensorKind
    description: str = ""
    holds_until: str | None = None
    restored_by: str | None = None
    locations: Locations = ()
    hold: int | None = None


@dataclass(frozen=True, slots=True)
class SensorLiteral:
    """A mission sensor as a literal: ``Target`` or ``!Target``."""

    sensor: str
    positive: bool = True

    def __str__(self) -> str:
        return self.sensor if self.positive else f"!{self.sensor}"


MAX_CONFIRM = 16
"""The largest ``confirm:`` of a play and ``hold:`` of a health sensor (a counter of
k + 1 values in the specification; a filter longer than that is a design error)."""


def confirm_counter(literal: SensorLiteral) -> str:
    """The specification variable that counts the consecutive steps the mission sensor
    literal has read true (``confirm_Target``, ``confirm_not_Data``); one per literal,
    shared by every play that confirms it (docs/semantics.md, fix 8)."""
    return f"confirm_{'' if literal.positive else 'not_'}{literal.sensor}"


def hold_counter(sensor: str) -> str:
    """The specification variable that counts the consecutive steps the health sensor has
    read true (``hold_Fuel``; docs/semantics.md, fix 8)."""
    return f"hold_{sensor}"


@dataclass(frozen=True, slots=True)
class Play(_Located):
    """A Play Structure (Table 1). The play's key in the file is its Command.

    ``confirm: k`` (docs/semantics.md, fix 8): the mission sensor literal must read true
    for k consecutive steps before the play switches to behavior 2 (a counter in the
    specification); ``None`` (or 1): the paper's template (4), switching at once.
    """

    command: str
    behavior_1: str
    health: tuple[str, ...]
    region_1: str | None = None
    mission_sensor: SensorLiteral | None = None
    behavior_2: str | None = None
    region_2: str | None = None
    description: str = ""
    locations: Locations = ()
    confirm: int | None = None


@dataclass(frozen=True, slots=True)
class Contingency(_Located):
    """A Contingency Structure (Table 2), with an optional priority.

    ``priority`` (an integer, higher wins) orders contingencies that can fire together:
    while a contingency of higher priority is triggered, the template (7) of a lower one
    does not apply (docs/semantics.md, fix 7). ``None`` (no ``priority:`` in the file)
    takes part in no ordering: it neither masks nor is masked, as in the paper; equal
    priorities do not mask each other either.
    """

    index: int  # position in the file's list, 0-based
    behavior: str
    health_false: tuple[str, ...]
    health_true: tuple[str, ...] = ()
    region: str | None = None
    name: str = ""  # optional label; default "contingency N" (1-based)
    locations: Locations = ()
    priority: int | None = None

    @property
    def label(self) -> str:
        return self.name or f"contingency {self.index + 1}"

    @property
    def title(self) -> str:
        """The label for a sentence: ``contingency 'low-battery'`` or ``contingency 2``."""
        return f"contingency '{self.name}'" if self.name else self.label

    @property
    def trigger_text(self) -> str:
        """The trigger in words: ``Battery failed`` or ``Weather failed, Battery true``."""
        parts = []
        if self.health_false:
            parts.append(f"{', '.join(self.health_false)} failed")
        if self.health_true:
            parts.append(f"{', '.join(self.health_true)} true")
        return ", ".join(parts)

    @property
    def demand_text(self) -> str:
        """What it demands in words: ``Recharge in Dock`` (or ``Recharge`` anywhere)."""
        return f"{self.behavior} in {self.region}" if self.region else self.behavior


def may_fire_together(first: Contingency, second: Contingency) -> bool:
    """Whether the two triggers (⋀¬Hf ∧ ⋀Ht) can hold at once as far as their lists say:
    no sensor that one needs failed is one the other needs true. (The assumptions may
    still rule it out; :mod:`playcall.verify.warnings` checks that on the controller.)"""
    return not (
        set(first.health_false) & set(second.health_true)
        or set(second.health_false) & set(first.health_true)
    )


def conflicting_demands(first: Contingency, second: Contingency) -> str | None:
    """How the two contingencies' demands differ, in words, or None if they agree.

    They conflict when both name a region and the regions differ (the vehicle cannot be in
    both), or when their behaviors differ (it would run both, or alternate between them).
    """
    if first.region and second.region and first.region != second.region:
        return f"different regions ({first.region} and {second.region})"
    if first.behavior != second.behavior:
        return f"different behaviors ({first.behavior} and {second.behavior})"
    return None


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
class VehicleModel(_Located):
    """The physical model of a vehicle type: how fast it flies, how much fuel it holds and
    burns, how fast it refuels, fills and empties its storage (docs/derive.md).

    One type for every consumer: the continuous simulator flies it
    (:class:`~playcall.sim.continuous.ContinuousVehicle`), ``playcall derive`` computes
    the fuel thresholds of its health sensor from it, and it is read from a playbook's
    ``vehicle:`` section, a fleet file's ``vehicle_types:`` or the fleet's ``world:``.

    * ``speed``: map units per second; ``fuel_capacity``: fuel units;
    * ``fuel_burn``: fuel per second in transit (and idle); ``burn``: fuel per second
      while a behavior is performed in its region (searching may burn more than transit;
      with several behaviors performed, the largest rate), by behavior name;
    * ``fuel_reserve``: the one threshold of the fuel sensor (a fraction of the capacity)
      when no per-region ``fuel_thresholds`` are given;
    * ``refuel_rate``: fuel per second while the refuelling behavior is performed;
    * ``storage_fill``, ``deliver_rate``: fraction of the storage per second while
      searching, while delivering;
    * ``margin``: how much longer (a fraction) than its polygonal route a vehicle may fly
      (turns, acceleration, wind); ``playcall derive`` adds it to every route;
    * ``fuel_sensor``, ``charging_region``: which health sensor the thresholds are for and
      where it is restored (default: the playbook's Fuel/Battery sensor and the region of
      the contingency it triggers);
    * ``fuel_thresholds``: per region, the fuel at or below which the fuel sensor reads
      false (``playcall derive -o FILE``, referenced from a fleet file), from
      ``thresholds_source``.

    ``given`` names the fields the file set (the others are defaults), so that models
    layer: :meth:`overlay` takes only those. ``name`` is the vehicle type's name.
    """

    speed: float = 2.0
    fuel_capacity: float = 100.0
    fuel_burn: float = 0.5
    burn: tuple[tuple[str, float], ...] = ()
    fuel_reserve: float = 0.2
    refuel_rate: float = 25.0
    storage_fill: float = 0.05
    deliver_rate: float = 0.5
    margin: float = 0.1
    fuel_sensor: str | None = None
    charging_region: str | None = None
    fuel_thresholds: tuple[tuple[str, float], ...] = ()
    thresholds_source: str = ""
    name: str = ""
    source: str = ""
    given: tuple[str, ...] = ()
    locations: Locations = ()

    def burn_of(self, behavior: str) -> float:
        """Fuel per second while ``behavior`` is performed (``fuel_burn`` if not listed)."""
        for name, rate in self.burn:
            if name == behavior:
                return rate
        return self.fuel_burn

    def burn_rate(self, performing: Iterable[str]) -> float:
        """Fuel per second while the behaviors ``performing`` run (none: transit)."""
        return max((self.burn_of(b) for b in performing), default=self.fuel_burn)

    @property
    def max_burn(self) -> float:
        """The largest burn of the model: transit or any behavior's."""
        return max([self.fuel_burn, *(rate for _, rate in self.burn)])

    def threshold(self, region: str | None) -> float | None:
        """The per-region fuel threshold of ``region`` (None without thresholds)."""
        for name, value in self.fuel_thresholds:
            if name == region:
                return value
        return None

    def overlay(self, other: VehicleModel) -> VehicleModel:
        """This model with the fields ``other`` sets (its ``given``) taken from it."""
        if not other.given:
            return self
        values = {f: getattr(other, f) for f in other.given}
        given = tuple(dict.fromkeys((*self.given, *other.given)))
        return replace(
            self,
            **values,
            given=given,
            name=other.name or self.name,
            source=other.source or self.source,
            locations=other.locations + self.locations,
        )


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
    vehicle: VehicleModel | None = None  # the `vehicle:` section (docs/derive.md)

    # --- lookups ------------------------------------------------------------------

    def region(self, name: str) -> Region:
        return next(r for r in self.regions if r.name == name)

    def behavior(self, name: str) -> Behavior:
        return next(b for b in self.behaviors if b.name == name)

    def sensor(self, name: str) -> Sensor:
        return next(s for s in self.sensors if s.name == name)

    def play(self, command: str) -> Play:
        return next(p for p in self.plays if p.command == command)

    def masking(self, contingency: Contingency) -> tuple[Contingency, ...]:
        """The contingencies whose trigger masks ``contingency``'s template (7): those of a
        strictly higher priority whose triggers can hold together with its own (a trigger
        that never coincides with it would only add a redundant conjunct). Empty when
        ``contingency`` has no priority (docs/semantics.md, fix 7)."""
        if contingency.priority is None:
            return ()
        return tuple(
            other
            for other in self.contingencies
            if other.priority is not None
            and other.priority > contingency.priority
            and may_fire_together(other, contingency)
        )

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

    def confirm_counters(self) -> tuple[tuple[SensorLiteral, str, int], ...]:
        """Every mission sensor literal some play confirms (``confirm: k`` with k >= 2):
        the literal, its counter's name and the largest k, in the order of the plays."""
        out: dict[str, tuple[SensorLiteral, int]] = {}
        for play in self.plays:
            if play.mission_sensor is None or (play.confirm or 1) < 2:
                continue
            name = confirm_counter(play.mission_sensor)
            _, before = out.get(name, (play.mission_sensor, 0))
            out[name] = (play.mission_sensor, max(before, play.confirm or 1))
        return tuple((literal, name, k) for name, (literal, k) in out.items())

    def hold_counters(self) -> tuple[tuple[str, str, int], ...]:
        """Every health sensor with ``hold: k`` (k >= 2): the sensor, its counter's name
        and k, in the order of the sensors."""
        return tuple(
            (s.name, hold_counter(s.name), s.hold)
            for s in self.health_sensors
            if s.hold is not None and s.hold >= 2
        )
