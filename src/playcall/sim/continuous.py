"""Continuous simulation: vehicles flying between polygon regions under their controllers.

The discrete abstraction of the paper made concrete. A controller's step answers the
region the vehicle should be in and the behaviors it performs; here the vehicle is a
point that flies at a fixed speed, so the region the controller chose is the vehicle's
*goal*. The controller steps (one Mealy step of :class:`~playcall.runtime.executor.
Executor`) when

* its inputs change: a play call, or a sensor reading of the simulated world;
* the vehicle *arrives*: it enters the goal region of the last step (that step is then
  complete);
* it "settles": a step whose goal is the region the vehicle is already in is followed
  by another step (one per time step), until a controller state repeats (with the same
  inputs it would then only go round in place) or :data:`MAX_SETTLE` steps were made,
  so that the controller can make progress without moving.

Motion (:class:`RegionMap`). Regions are the playbook's polygons; the hub is
"everything else": its area is its polygon minus the other regions (or, without a
polygon, a frame around the map minus them), as in :mod:`playcall.playbook.geometry`.
A route to the goal goes through neighbouring regions of the playbook's adjacency and
never leaves them: from the vehicle's position to a point just inside the current
region near the shared boundary, across it, and on to a point inside the next region;
inside one region (the hub has holes) the shortest path of the visibility graph of its
slightly shrunk polygon is used.

World (:class:`WorldSettings`): fuel burns at ``fuel_burn`` units per second (plus any
leak); a refuelling behavior performed in its region fills the tank at ``refuel_rate``;
the fuel sensor turns false at the reserve and true again when the tank is full. Data
storage fills at ``storage_fill`` (fraction per second) while a search behavior is
performed in its region; the storage sensor (DataOut) turns true when it is full and
false only when delivery has emptied it. The target sensor is true while the vehicle is
in a region that holds a target and its sensor health is good. Faults are injected on a
schedule (``fail`` a health sensor, a fuel ``leak``) or at random with a seed.

Everything is deterministic given the settings (and their seed) and the fixed time step
``dt``: the model never reads a clock. Names of sensors and behaviors are matched to
their role in the world by :class:`Roles`.

Why one module of this size: the continuous world (polygons, motion, fuel, storage,
targets, faults) advances in one step function over one state.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
import warnings
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal, TypeAlias

import shapely
from shapely.geometry import LineString, MultiLineString, Polygon, box
from shapely.geometry import Point as ShapelyPoint
from shapely.ops import nearest_points, unary_union

from playcall.controller.model import view_valuation
from playcall.controller.symbolic import AnyController
from playcall.errors import PlaycallError
from playcall.playbook.model import Playbook, VehicleModel
from playcall.runtime.executor import StepResult
from playcall.runtime.symbolic import make_executor
from playcall.sim.classifier import Classifier, ClassifierModel

Point: TypeAlias = tuple[float, float]

MAX_SETTLE = 64
"""Consecutive in-place steps (the goal is the current region) at most."""

SEARCH_TASKS = ("AreaSearchTask", "LineSearchTask", "PointSearchTask")


class SimulationError(PlaycallError):
    """The playbook or the settings cannot be simulated (e.g. a region has no polygon)."""


# --- settings -----------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class TargetSpec:
    """A ground target at a fixed position, seen by the target sensors named in
    ``sensors`` (every target sensor when empty), there from time ``appears`` until
    ``leaves`` (None: for good)."""

    name: str
    position: Point
    sensors: tuple[str, ...] = ()
    appears: float = 0.0
    leaves: float | None = None

    def present(self, time: float) -> bool:
        return self.appears <= time + 1e-9 and (self.leaves is None or time < self.leaves)


FaultKind: TypeAlias = Literal["fail", "leak", "restore"]


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """A scheduled fault.

    * ``fail``: health sensor ``sensor`` fails at time ``at`` (for a fuel sensor: the
      tank drops below the reserve, which refuelling repairs; for any other health
      sensor: it reads false for ``duration`` seconds, or for good when None);
    * ``leak``: the fuel leaks ``rate`` units per second (for ``duration`` seconds);
    * ``restore``: health sensor ``sensor`` works again.
    """

    at: float
    vehicle: str
    kind: FaultKind
    sensor: str | None = None
    rate: float = 0.0
    duration: float | None = None


@dataclass(frozen=True, slots=True)
class RandomFaults:
    """Faults at random: each vehicle, each second, with probability ``rate``, gets one
    fault drawn from ``kinds`` (health sensor names, or ``leak``)."""

    rate: float
    kinds: tuple[str, ...]
    leak_rate: float = 1.0
    duration: float | None = None
    seed: int = 0


@dataclass(frozen=True, slots=True)
class Roles:
    """Which sensor and behavior names play which part in the simulated world."""

    fuel: tuple[str, ...] = ("Fuel", "Battery")
    storage: tuple[str, ...] = ("DataOut",)
    target: tuple[str, ...] = ("Target", "Intruder")
    sensor: tuple[str, ...] = ("Sensor",)
    refuel: tuple[str, ...] = ("Refuel", "Recharge")
    deliver: tuple[str, ...] = ("DeliverData",)
    search: tuple[str, ...] = ()  # besides every behavior whose task is a search task


ENERGY = "energy"
"""What the tank is called for a vehicle with no sensor of the ``fuel`` role."""


def energy_sensor(sensors: Iterable[str], roles: Roles | None = None) -> str | None:
    """The sensor that reads a vehicle's simulated tank: the first name of the ``fuel``
    role (``Fuel``, ``Battery`` by default) among ``sensors``, or None. Displays call the
    tank by this name (a UGV's ``Battery`` is not "fuel"), or :data:`ENERGY`."""
    names = set(sensors)
    return next((n for n in (roles or Roles()).fuel if n in names), None)


@dataclass(frozen=True, slots=True)
class WorldSettings:
    dt: float = 0.1
    speed: float = 2.0
    fuel_capacity: float = 100.0
    fuel_burn: float = 0.5
    fuel_reserve: float = 0.2  # fraction of the capacity
    refuel_rate: float = 25.0
    storage_fill: float = 0.05  # fraction of the storage per second
    deliver_rate: float = 0.5
    seed: int = 0
    targets: tuple[TargetSpec, ...] = ()
    faults: tuple[FaultSpec, ...] = ()
    random_faults: RandomFaults | None = None
    roles: Roles = field(default_factory=Roles)

    def vehicle_model(self) -> VehicleModel:
        """The world's vehicle parameters as a :class:`VehicleModel`: the model of every
        vehicle that has no model of its own (a fleet's ``world:`` is its default)."""
        return VehicleModel(
            speed=self.speed,
            fuel_capacity=self.fuel_capacity,
            fuel_burn=self.fuel_burn,
            fuel_reserve=self.fuel_reserve,
            refuel_rate=self.refuel_rate,
            storage_fill=self.storage_fill,
            deliver_rate=self.deliver_rate,
        )


# --- geometry -----------------------------------------------------------------------


def _coords(geometry: Any) -> list[Point]:
    """The vertices of a polygon or multipolygon (exterior and holes, no repeats)."""
    out: list[Point] = []
    parts = list(geometry.geoms) if hasattr(geometry, "geoms") else [geometry]
    for part in parts:
        if part.is_empty or not hasattr(part, "exterior"):
            continue
        rings = [part.exterior, *part.interiors]
        for ring in rings:
            pts = [(float(x), float(y)) for x, y in ring.coords]
            out.extend(pts[:-1])
    return out


def _lines(geometry: Any) -> list[Any]:
    """The line parts (positive length) of a geometry."""
    if geometry.is_empty:
        return []
    if isinstance(geometry, LineString):
        return [geometry] if geometry.length > 0 else []
    if isinstance(geometry, MultiLineString) or hasattr(geometry, "geoms"):
        out: list[Any] = []
        for part in geometry.geoms:
            out.extend(_lines(part))
        return out
    return []


class RegionMap:
    """The areas of a playbook's regions, which region a point is in, and routes."""

    def __init__(
        self,
        polygons: Mapping[str, Sequence[Point] | None],
        hub: str,
        neighbours: Mapping[str, Iterable[str]],
    ) -> None:
        missing = [n for n, p in polygons.items() if not p and n != hub]
        if missing:
            raise SimulationError(
                f"region(s) {', '.join(missing)} have no polygon; the continuous simulator "
                "needs a polygon for every region but the hub"
            )
        self.names = tuple(polygons)
        self.hub = hub
        self.neighbours = {n: tuple(neighbours.get(n, ())) for n in polygons}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            shapes: dict[str, Any] = {n: Polygon(p) for n, p in polygons.items() if p and n != hub}
            union = unary_union(list(shapes.values())) if shapes else Polygon()
            hub_points = polygons.get(hub)
            if hub_points:
                hub_area = Polygon(hub_points).difference(union)
            else:
                minx, miny, maxx, maxy = union.bounds
                margin = max(maxx - minx, maxy - miny, 1.0) * 0.1
                hub_area = box(minx - margin, miny - margin, maxx + margin, maxy + margin)
                hub_area = hub_area.difference(union)
            if hub in polygons:
                shapes[hub] = hub_area
            self.areas = shapes
            minx, miny, maxx, maxy = unary_union(list(shapes.values())).bounds
            self.size = max(maxx - minx, maxy - miny, 1e-9)
            self.margin = self.size * 0.005
            self._inner: dict[str, Any] = {}
            self._test: dict[str, Any] = {}
            for name, area in shapes.items():
                margin = self.margin
                inner = area.buffer(-margin, join_style="mitre")
                while inner.is_empty and margin > self.size * 1e-7:
                    margin /= 10
                    inner = area.buffer(-margin, join_style="mitre")
                if inner.is_empty:
                    inner = area
                test = area.buffer(-margin / 2, join_style="mitre")
                if test.is_empty:
                    test = area
                shapely.prepare(test)
                shapely.prepare(area)
                self._inner[name] = inner
                self._test[name] = test
        self._order = [n for n in self.names if n != hub] + ([hub] if hub in shapes else [])
        self._interior: dict[str, Point] = {}
        self._graphs: dict[str, tuple[list[Point], list[list[int]]]] = {}
        self._crossings: dict[tuple[str, str], list[Point]] = {}

    vehicle: VehicleModel | None = None
    """The vehicle model of the playbook the map is from (its ``vehicle:`` section): what
    a :class:`ContinuousVehicle` flies by default, over the world's parameters."""

    @classmethod
    def from_playbook(cls, playbook: Playbook) -> RegionMap:
        polygons = {r.name: r.polygon for r in playbook.regions}
        regions = cls(polygons, playbook.hub, dict(playbook.adjacency))
        regions.vehicle = playbook.vehicle
        return regions

    # --- queries --------------------------------------------------------------------

    def region_at(self, point: Point) -> str | None:
        """The region a point is in (regions before the hub, which is everything else)."""
        p = ShapelyPoint(point)
        for name in self._order:
            if self.areas[name].covers(p):
                return name
        return None

    def interior(self, region: str) -> Point:
        """A point well inside the region (its centroid when that is inside)."""
        if region not in self._interior:
            inner = self._inner[region]
            centroid = inner.centroid
            chosen = centroid if inner.contains(centroid) else inner.representative_point()
            self._interior[region] = (float(chosen.x), float(chosen.y))
        return self._interior[region]

    def contains(self, region: str, point: Point) -> bool:
        return bool(self.areas[region].covers(ShapelyPoint(point)))

    # --- the router's geometry, for derivations (playcall.derive) -------------------

    def crossings(self, a: str, b: str) -> list[Point]:
        """The points of the shared boundary of ``a`` and ``b`` where routes cross it (a
        route crosses only at one of these; empty when they share no boundary)."""
        return list(self._crossing_points(a, b))

    def inside_near(self, region: str, point: Point) -> Point:
        """The waypoint a route uses in ``region`` next to ``point`` (a crossing): the
        nearest point of the region shrunk by :attr:`margin`."""
        return self._inside_near(region, point)

    def flyable(self, region: str) -> Any:
        """The region shrunk by :attr:`margin`: where route waypoints lie."""
        return self._inner[region]

    def path_within(self, region: str, start: Point, end: Point) -> list[Point]:
        """The waypoints a route flies inside ``region`` from ``start`` to ``end`` (both
        moved just inside it first; ``start`` itself is not included)."""
        return self._within(region, start, end)

    def leg_graph(self, region: str) -> tuple[list[Point], list[list[int]], Any]:
        """How a route runs inside ``region``: the bend points (the vertices of the
        region shrunk by :attr:`margin`), which pairs of them see each other, and the
        polygon a straight leg must stay in. A leg from a to b is straight when the
        segment stays in it, else the shortest path through the bend points, else
        straight (see :meth:`route`)."""
        nodes, edges = self._graph(region)
        return nodes, edges, self._test[region]

    # --- routes ---------------------------------------------------------------------

    def region_path(self, here: str, goal: str) -> list[str] | None:
        """The shortest chain of neighbouring regions from ``here`` to ``goal``."""
        if here == goal:
            return [here]
        previous: dict[str, str] = {}
        queue = deque([here])
        seen = {here}
        while queue:
            current = queue.popleft()
            for nxt in self.neighbours.get(current, ()):
                if nxt in seen or nxt not in self.areas:
                    continue
                if not self._crossing_points(current, nxt):
                    continue
                seen.add(nxt)
                previous[nxt] = current
                if nxt == goal:
                    path = [goal]
                    while path[-1] != here:
                        path.append(previous[path[-1]])
                    return path[::-1]
                queue.append(nxt)
        return None

    def route(self, position: Point, here: str | None, goal: str) -> list[Point]:
        """Waypoints from ``position`` (in region ``here``) to a point inside ``goal``,
        through neighbouring regions only."""
        target = self.interior(goal)
        if here is None or here not in self.areas:
            return [target]
        chain = self.region_path(here, goal)
        if chain is None:
            return [target]
        points: list[Point] = []
        current = position
        for a, b in itertools.pairwise(chain):
            heading = self.interior(b)
            cross = min(
                self._crossing_points(a, b),
                key=lambda c: math.dist(current, c) + math.dist(c, heading),
            )
            inside_a = self._inside_near(a, cross)
            inside_b = self._inside_near(b, cross)
            points.extend(self._within(a, current, inside_a))
            points.append(inside_b)
            current = inside_b
        points.extend(self._within(goal, current, target))
        return points

    def _inside_near(self, region: str, point: Point) -> Point:
        inner = self._inner[region]
        p = ShapelyPoint(point)
        if inner.covers(p):
            return point
        near = nearest_points(inner, p)[0]
        return (float(near.x), float(near.y))

    def _crossing_points(self, a: str, b: str) -> list[Point]:
        key = (a, b) if a < b else (b, a)
        if key not in self._crossings:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                ga, gb = self.areas[key[0]], self.areas[key[1]]
                tol = self.size * 1e-6
                try:
                    shared = shapely.snap(ga, gb, tol).boundary.intersection(gb.boundary)
                except shapely.errors.GEOSException:  # pragma: no cover
                    shared = ga.boundary.intersection(gb.boundary)
                samples: list[Point] = []
                for line in _lines(shared):
                    count = max(2, min(64, int(line.length / self.margin)))
                    for k in range(count + 1):
                        q = line.interpolate(k / count, normalized=True)
                        samples.append((float(q.x), float(q.y)))
            self._crossings[key] = samples
        return self._crossings[key]

    def _graph(self, region: str) -> tuple[list[Point], list[list[int]]]:
        if region not in self._graphs:
            nodes = _coords(self._inner[region])
            test = self._test[region]
            edges: list[list[int]] = [[] for _ in nodes]
            for i in range(len(nodes)):
                for j in range(i + 1, len(nodes)):
                    if test.covers(LineString([nodes[i], nodes[j]])):
                        edges[i].append(j)
                        edges[j].append(i)
            self._graphs[region] = (nodes, edges)
        return self._graphs[region]

    def _within(self, region: str, start: Point, end: Point) -> list[Point]:
        """The shortest path from ``start`` to ``end`` inside ``region`` (both points are
        first moved just inside it); the start point itself is not included."""
        test = self._test[region]
        a = self._inside_near(region, start)
        b = self._inside_near(region, end)
        prefix = [a] if a != start else []
        if a == b:
            return prefix
        if test.covers(LineString([a, b])):
            return [*prefix, b]
        nodes, edges = self._graph(region)
        n = len(nodes)
        start_edges = [i for i in range(n) if test.covers(LineString([a, nodes[i]]))]
        end_edges = {i for i in range(n) if test.covers(LineString([nodes[i], b]))}
        # Dijkstra over the nodes; index n is the start, n + 1 the end
        best = {n: 0.0}
        back: dict[int, int] = {}
        heap: list[tuple[float, int]] = [(0.0, n)]
        while heap:
            dist, node = heapq.heappop(heap)
            if node == n + 1:
                break
            if dist > best.get(node, math.inf):
                continue
            here = a if node == n else nodes[node]
            options = start_edges if node == n else edges[node]
            steps = [(i, nodes[i]) for i in options]
            if node in end_edges:
                steps.append((n + 1, b))
            for nxt, point in steps:
                cost = dist + math.dist(here, point)
                if cost < best.get(nxt, math.inf):
                    best[nxt] = cost
                    back[nxt] = node
                    heapq.heappush(heap, (cost, nxt))
        if n + 1 not in back:
            return [*prefix, b]  # no path inside: go straight (the region is not connected)
        chain = [n + 1]
        while chain[-1] != n:
            chain.append(back[chain[-1]])
        chain.reverse()
        path = [nodes[i] if i < n else b for i in chain[1:]]
        return prefix + path


# --- the discrete stepping rule -------------------------------------------------------


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One step of the controller: the inputs it was given and what it answered."""

    step: int  # 0 for the reset
    time: float
    reason: str  # reset, call, sensors, arrival, settle
    inputs: tuple[tuple[str, int], ...]
    state: int | None
    values: tuple[tuple[str, int], ...]  # every variable, inputs and outputs
    play: str | None
    region: str | None
    behaviors: tuple[str, ...]
    events: tuple[tuple[str, str], ...] = ()  # (kind, description) of executor events

    @property
    def fallback(self) -> bool:
        return self.state is None

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "time": self.time,
            "reason": self.reason,
            "inputs": dict(self.inputs),
            "state": self.state,
            "values": dict(self.values),
            "play": self.play,
            "region": self.region,
            "behaviors": list(self.behaviors),
            "events": [list(e) for e in self.events],
        }


class Stepper:
    """Drives an :class:`Executor` with the discrete abstraction's stepping rule (see the
    module docstring): step on new inputs, on arrival in the goal region, or to settle."""

    def __init__(self, controller: AnyController, *, max_settle: int = MAX_SETTLE) -> None:
        self.controller = controller
        self.executor = make_executor(controller)
        spec = controller.spec
        self.commands = tuple(v.name for v in spec.variables if v.role == "command")
        self.sensor_names = tuple(
            v.name for v in spec.variables if v.owner == "env" and v.role != "command"
        )
        self.max_settle = max_settle
        self._inputs: dict[str, int] = {}
        self._stepped_inputs: dict[str, int] | None = None
        self._last: StepRecord | None = None
        self._pending_arrival = False
        self._visited: set[tuple[int | None, str | None, tuple[str, ...]]] = set()
        self._settle_due = False

    @property
    def inputs(self) -> dict[str, int]:
        return dict(self._inputs)

    @property
    def last(self) -> StepRecord:
        if self._last is None:
            raise SimulationError("the stepper has not been reset")
        return self._last

    @property
    def goal(self) -> str | None:
        return self._last.region if self._last is not None else None

    @property
    def play(self) -> str | None:
        return next((c for c in self.commands if self._inputs.get(c)), None)

    @property
    def flying(self) -> bool:
        """Whether the vehicle is on its way to the goal region of the last step."""
        return self._pending_arrival

    @property
    def inputs_pending(self) -> bool:
        """Whether the inputs changed since the last step (the next step is due)."""
        return self._stepped_inputs is None or self._inputs != self._stepped_inputs

    def reset(
        self, sensors: Mapping[str, bool | int] | None = None, *, time: float = 0.0
    ) -> StepRecord:
        inputs = self.executor.default_initial_inputs()
        for name, value in (sensors or {}).items():
            if name in inputs:
                inputs[name] = int(value)
        self._inputs = dict(inputs)
        result = self.executor.reset(inputs)
        self._pending_arrival = False
        self._visited = set()
        self._settle_due = False
        return self._record(result, "reset", time)

    def set_play(self, play: str | None) -> bool:
        """Call ``play`` (None: no play); True if the inputs changed."""
        if play is not None and play not in self.commands:
            raise SimulationError(f"unknown play {play!r}; plays are {', '.join(self.commands)}")
        before = dict(self._inputs)
        for command in self.commands:
            self._inputs[command] = int(command == play)
        return before != self._inputs

    def set_sensors(self, values: Mapping[str, bool | int]) -> bool:
        """Set sensor readings (names the controller does not know are ignored)."""
        before = dict(self._inputs)
        for name, value in values.items():
            if name in self._inputs and name not in self.commands:
                self._inputs[name] = int(bool(value))
        return before != self._inputs

    def due(self, physical: str | None) -> str | None:
        """Why the controller should step now, or None. ``physical`` is the region the
        vehicle is in (None: assume it is where the controller put it)."""
        if self._stepped_inputs is None or self._inputs != self._stepped_inputs:
            return "inputs"
        if self._pending_arrival and (physical is None or physical == self.goal):
            return "arrival"
        if self._settle_due:
            return "settle"
        return None

    def step(self, reason: str, *, time: float = 0.0, physical: str | None = None) -> StepRecord:
        previous = self._last
        result = self.executor.step(dict(self._inputs))
        record = self._record(result, reason, time)
        here = physical if physical is not None else record.region
        if reason != "settle":
            self._visited = {_key(previous)} if previous is not None else set()
        if record.region is not None and here != record.region:
            self._pending_arrival = True
            self._settle_due = False
            self._visited = set()
        else:
            # in place: step again until a state repeats (then, with the same inputs, the
            # controller would only go round in place)
            self._pending_arrival = False
            key = _key(record)
            if key in self._visited or len(self._visited) >= self.max_settle:
                self._settle_due = False
            else:
                self._visited.add(key)
                self._settle_due = True
        return record

    def _record(self, result: StepResult, reason: str, time: float) -> StepRecord:
        values = dict(result.values)
        view = view_valuation(self.controller.spec, values)
        self._stepped_inputs = dict(self._inputs)
        record = StepRecord(
            step=result.step,
            time=round(time, 9),
            reason=reason,
            inputs=tuple(sorted(self._inputs.items())),
            state=result.state,
            values=tuple(sorted(values.items())),
            play=view.play,
            region=view.region,
            behaviors=view.behaviors,
            events=tuple((e.kind, e.describe()) for e in result.events),
        )
        self._last = record
        return record


def _key(record: StepRecord) -> tuple[int | None, str | None, tuple[str, ...]]:
    return record.state, record.region, record.behaviors


# --- one simulated vehicle -----------------------------------------------------------


@dataclass(slots=True)
class Body:
    """The physical state of a simulated vehicle."""

    position: Point
    fuel: float
    storage: float = 0.0
    fuel_ok: bool = True
    leak: float = 0.0
    leak_until: float | None = None
    failed: dict[str, float | None] = field(default_factory=dict)  # sensor -> until
    overrides: dict[str, bool] = field(default_factory=dict)
    route: list[Point] = field(default_factory=list)
    route_goal: str | None = None


@dataclass(frozen=True, slots=True)
class TickResult:
    time: float
    steps: tuple[StepRecord, ...]
    sensor_changes: tuple[tuple[str, bool], ...]
    faults: tuple[str, ...]
    region: str | None
    region_changed: bool


class ContinuousVehicle:
    """A simulated vehicle: a :class:`Body` in a :class:`RegionMap` driven by a
    controller through a :class:`Stepper`.

    Its physics is ``model`` (a :class:`~playcall.playbook.model.VehicleModel`; by default
    the playbook's ``vehicle:`` section, :attr:`RegionMap.vehicle`, over the world's,
    :meth:`WorldSettings.vehicle_model`), flown at ``speed`` when that is given. With
    per-region ``model.fuel_thresholds`` the fuel sensor reads false at or below the
    threshold in force (:meth:`reserve`) instead of one global reserve.

    With a ``classifier`` (:mod:`playcall.sim.classifier`) the controller reads the
    sensors through it: one sample every ``classifier.period`` seconds, held in between.
    The controller then steps at every sample where it is not flying to a goal (reason
    ``sample``; instead of settling at every tick), so that ``confirm: k`` and ``hold: k``
    count samples; :attr:`truth` holds the world's true readings. The first sample is
    taken one period after :meth:`reset` (the start is the initial state (6), known)."""

    def __init__(
        self,
        vehicle: str,
        controller: AnyController,
        regions: RegionMap,
        world: WorldSettings,
        start: Point,
        *,
        behaviors_tasks: Mapping[str, str] | None = None,
        speed: float | None = None,
        model: VehicleModel | None = None,
        classifier: ClassifierModel | None = None,
        classifier_seed: int | str = 0,
    ) -> None:
        self.vehicle = vehicle
        self.classifier_model = classifier
        self._classifier_seed = f"{classifier_seed}/{vehicle}"
        self.classifier: Classifier | None = None
        self._next_sample = 0.0
        self._truth: dict[str, bool] = {}
        self.controller = controller
        self.regions = regions
        self.world = world
        self.start = start
        if model is not None:
            chosen = model
        elif regions.vehicle is not None:  # the playbook's vehicle: over the world's
            chosen = world.vehicle_model().overlay(regions.vehicle)
        else:
            chosen = world.vehicle_model()
        if speed is not None and speed != chosen.speed:
            chosen = replace(chosen, speed=speed)
        self.model = chosen
        self.speed = chosen.speed
        self._chains: dict[tuple[str, str], str | None] = {}
        self.stepper = Stepper(controller)
        spec = controller.spec
        health = {v.name for v in spec.variables if v.role == "health"}
        names = set(self.stepper.sensor_names)
        roles = world.roles
        self._fuel = tuple(n for n in roles.fuel if n in names)  # energy_sensor: the first
        self._storage = tuple(n for n in roles.storage if n in names)
        self._target = tuple(n for n in roles.target if n in names)
        self._health = tuple(sorted(health - set(self._fuel)))
        self._sensor_health = tuple(n for n in roles.sensor if n in names)
        tasks = dict(behaviors_tasks or {})
        behaviors: list[str] = []
        for var in spec.variables:
            if var.role == "behavior":
                behaviors.extend(var.values[1:] if var.kind == "enum" else (var.name,))
        self._search = {
            b for b in behaviors if b in roles.search or tasks.get(b, "") in SEARCH_TASKS
        }
        self._refuel = {b for b in behaviors if b in roles.refuel}
        self._deliver = {b for b in behaviors if b in roles.deliver}
        self._faults = sorted((f for f in world.faults if f.vehicle == vehicle), key=lambda f: f.at)
        rnd = world.random_faults
        self._random = random.Random(f"{rnd.seed if rnd else world.seed}/{vehicle}")
        self.time = 0.0
        self._ticks = 0
        self._fault_index = 0
        self.body = Body(position=start, fuel=chosen.fuel_capacity)
        self.region: str | None = regions.region_at(start)
        self._readings: dict[str, bool] = {}
        # no step in place before this mission time (a contracts-mode agent holding a
        # token in its region waits there: fleet.agent.RING_HOLD_S); new inputs still step
        self.settle_not_before: float | None = None

    # --- public -------------------------------------------------------------------

    def reset(self, inputs: Mapping[str, int] | None = None) -> StepRecord:
        """Back to the start; ``inputs``: initial values of inputs the simulation does
        not sense (a contracts-mode vehicle's ring inputs)."""
        self.time = 0.0
        self._ticks = 0
        self._fault_index = 0
        self.body = Body(position=self.start, fuel=self.model.fuel_capacity)
        self.region = self.regions.region_at(self.start)
        defaults = self.stepper.executor.default_initial_inputs()
        self._readings = {n: bool(defaults[n]) for n in self.stepper.sensor_names if n in defaults}
        self._readings.update(self._sense())
        self._truth = dict(self._readings)
        extra = {n: bool(v) for n, v in (inputs or {}).items() if n in defaults}
        if self.classifier_model is not None:
            # the first sample comes one period in: the mission starts in its initial
            # state (6), which the controller knows, not reads
            self.classifier = Classifier(self.classifier_model, self._classifier_seed)
            self._next_sample = self.classifier_model.period
        record = self.stepper.reset({**self._readings, **extra}, time=self.time)
        self._plan()
        if self.region == self.stepper.goal:
            self.body.route = []  # at the start: hold the start position
        return record

    @property
    def readings(self) -> dict[str, bool]:
        """What the controller reads (through the classifier, when there is one)."""
        return dict(self._readings)

    @property
    def truth(self) -> dict[str, bool]:
        """The world's true readings at the last tick (the readings without a classifier)."""
        return dict(self._truth)

    def call(self, play: str | None) -> StepRecord | None:
        """The operator calls ``play`` (None cancels): the controller steps at once."""
        if not self.stepper.set_play(play):
            return None
        return self._step("call")

    def inject(self, values: Mapping[str, bool | None]) -> StepRecord | None:
        """Force sensor readings from outside (fault injection or a real sensor).

        A fuel sensor set false empties the tank to below the reserve, true fills it;
        a storage sensor true fills the storage, false empties it; a health sensor false
        fails it until set true; any other sensor is overridden (None clears that)."""
        for name, value in values.items():
            if name in self._fuel:
                if value is False:
                    self._drain()
                elif value is True:
                    self.body.fuel = self.model.fuel_capacity
                    self.body.fuel_ok = True
            elif name in self._storage:
                if value is not None:
                    self.body.storage = 1.0 if value else 0.0
            elif name in self._health or name in self._sensor_health:
                if value is False:
                    self.body.failed[name] = None
                elif value is True:
                    self.body.failed.pop(name, None)
            elif value is None:
                self.body.overrides.pop(name, None)
            else:
                self.body.overrides[name] = bool(value)
        return self._refresh("sensors")

    def tick(self) -> TickResult:
        """Advance the world by ``dt`` and step the controller if that is due."""
        dt = self.world.dt
        self._ticks += 1
        self.time = round(self._ticks * dt, 9)
        faults = self._apply_faults()
        self._move(dt)
        self._consume(dt)
        before = self.region
        self.region = self.regions.region_at(self.body.position)
        readings = self._sense()
        self._truth.update(readings)
        sampled = False
        if self.classifier is not None and self.classifier_model is not None:
            if self.time >= self._next_sample - 1e-9:
                readings = self.classifier.sample(self._truth)
                self._next_sample += self.classifier_model.period
                sampled = True
            else:
                readings = dict(self._readings)
        changes = tuple((n, v) for n, v in sorted(readings.items()) if self._readings.get(n) != v)
        self._readings.update(readings)
        steps: list[StepRecord] = []
        if changes:
            self.stepper.set_sensors(readings)
        reason = self.stepper.due(self.region)
        wait = self.settle_not_before
        if reason == "settle" and wait is not None and self.time < wait - 1e-9:
            reason = None
        if self.classifier is not None:
            if reason == "settle":
                reason = None
            if reason is None and sampled and not self.stepper.flying:
                reason = "sample"
        if reason is not None:
            steps.append(self._step("sensors" if reason == "inputs" else reason))
        return TickResult(
            self.time, tuple(steps), changes, tuple(faults), self.region, before != self.region
        )

    def snapshot(self) -> dict[str, Any]:
        x, y = self.body.position
        return {
            "time": self.time,
            "position": [round(x, 4), round(y, 4)],
            "region": self.region,
            "fuel": round(self.body.fuel, 4),
            "storage": round(self.body.storage, 4),
            "leak": self.body.leak,
            "failed": sorted(self.body.failed),
        }

    # --- internals ------------------------------------------------------------------

    def step_in_place(self, reason: str) -> StepRecord:
        """Step the controller now with the inputs it has (a step in place its agent
        asks for, e.g. a contracts-mode holder that must keep stepping to let go)."""
        return self._step(reason)

    def _refresh(self, reason: str) -> StepRecord | None:
        readings = self._sense()
        self._truth.update(readings)
        if self.classifier is not None:
            return None  # the classifier reads the change at its next sample
        self._readings.update(readings)
        if not self.stepper.set_sensors(readings):
            return None
        return self._step(reason)

    def _step(self, reason: str) -> StepRecord:
        record = self.stepper.step(reason, time=self.time, physical=self.region)
        self._plan()
        return record

    def _plan(self) -> None:
        goal = self.stepper.goal
        if goal is None or goal not in self.regions.areas:
            self.body.route = []
            self.body.route_goal = None
            return
        if goal == self.body.route_goal and (self.body.route or self.region == goal):
            return
        self.body.route = self.regions.route(self.body.position, self.region, goal)
        self.body.route_goal = goal

    def _drain(self) -> None:
        """A fuel failure: the tank drops below the reserve. With per-region thresholds it
        drops to the threshold in force, as if the fuel had just burnt down to it here
        (the case the thresholds are derived for); else to half the global reserve."""
        if self.model.fuel_thresholds:
            self.body.fuel = min(self.body.fuel, self.reserve())
        else:
            reserve = self.model.fuel_reserve * self.model.fuel_capacity
            self.body.fuel = min(self.body.fuel, reserve * 0.5)
        self.body.fuel_ok = False

    def reserve(self) -> float:
        """The fuel at or below which the fuel sensor reads false now. Without per-region
        thresholds: ``fuel_reserve`` times the capacity. With them: the larger of the
        thresholds of the region the vehicle is in and of the next region on its route,
        so that it never enters a region with less fuel than that region's threshold
        (docs/derive.md). Outside every region: the global reserve."""
        model = self.model
        fallback = model.fuel_reserve * model.fuel_capacity
        if not model.fuel_thresholds:
            return fallback
        values = [model.threshold(self.region), model.threshold(self._next_region())]
        known = [v for v in values if v is not None]
        return max(known) if known else fallback

    def _next_region(self) -> str | None:
        """The region after the current one on the vehicle's route (None: no route, or
        the goal is the current region)."""
        here, goal = self.region, self.body.route_goal
        if here is None or goal is None or goal == here:
            return None
        key = (here, goal)
        if key not in self._chains:
            chain = self.regions.region_path(here, goal)
            self._chains[key] = chain[1] if chain and len(chain) > 1 else None
        return self._chains[key]

    def _apply_faults(self) -> list[str]:
        applied: list[str] = []
        body = self.body
        now = self.time
        while self._fault_index < len(self._faults) and self._faults[self._fault_index].at <= now:
            fault = self._faults[self._fault_index]
            self._fault_index += 1
            applied.append(self._fault(fault.kind, fault.sensor, fault.rate, fault.duration))
        rnd = self.world.random_faults
        if rnd is not None and rnd.kinds and self._random.random() < rnd.rate * self.world.dt:
            kind = self._random.choice(rnd.kinds)
            if kind == "leak":
                applied.append(self._fault("leak", None, rnd.leak_rate, rnd.duration))
            else:
                applied.append(self._fault("fail", kind, 0.0, rnd.duration))
        if body.leak_until is not None and now >= body.leak_until:
            body.leak = 0.0
            body.leak_until = None
        for name, until in list(body.failed.items()):
            if until is not None and now >= until:
                del body.failed[name]
        return applied

    def _fault(self, kind: str, sensor: str | None, rate: float, duration: float | None) -> str:
        body = self.body
        until = self.time + duration if duration is not None else None
        if kind == "leak":
            body.leak = rate
            body.leak_until = until
            return f"leak {rate:g}/s"
        if kind == "restore" and sensor is not None:
            body.failed.pop(sensor, None)
            return f"restore {sensor}"
        if sensor in self._fuel:
            self._drain()
            return f"fail {sensor}"
        if sensor is not None:
            body.failed[sensor] = until
            return f"fail {sensor}"
        return kind  # pragma: no cover - the loader rejects a fault without a sensor

    def _performing(self, behaviors: set[str]) -> bool:
        """Whether one of ``behaviors`` is on and the vehicle is in its region."""
        last = self.stepper.last
        return bool(behaviors.intersection(last.behaviors)) and last.region == self.region

    def _move(self, dt: float) -> None:
        body = self.body
        budget = self.speed * dt
        while budget > 1e-12 and body.route:
            target = body.route[0]
            distance = math.dist(body.position, target)
            if distance <= budget:
                body.position = target
                body.route.pop(0)
                budget -= distance
            else:
                x, y = body.position
                f = budget / distance
                body.position = (x + (target[0] - x) * f, y + (target[1] - y) * f)
                budget = 0.0

    def _consume(self, dt: float) -> None:
        body = self.body
        model = self.model
        last = self.stepper.last
        performed = last.behaviors if last.region == self.region else ()
        body.fuel = max(0.0, body.fuel - (model.burn_rate(performed) + body.leak) * dt)
        if self._refuel and self._performing(self._refuel):
            body.fuel = min(model.fuel_capacity, body.fuel + model.refuel_rate * dt)
            body.leak = 0.0
            body.leak_until = None
        if body.fuel_ok and body.fuel <= self.reserve():
            body.fuel_ok = False
        elif not body.fuel_ok and body.fuel >= model.fuel_capacity - 1e-9:
            body.fuel_ok = True
        if self._search and self._performing(self._search):
            body.storage = min(1.0, body.storage + model.storage_fill * dt)
        if self._deliver and self._performing(self._deliver):
            body.storage = max(0.0, body.storage - model.deliver_rate * dt)

    def _sense(self) -> dict[str, bool]:
        body = self.body
        out: dict[str, bool] = {}
        for name in self._fuel:
            out[name] = body.fuel_ok
        previous = self._readings
        for name in self._storage:
            if body.storage >= 1.0 - 1e-9:
                out[name] = True
            elif body.storage <= 1e-9:
                out[name] = False
            else:
                out[name] = previous.get(name, False)
        for name in self._health:
            out[name] = name not in body.failed
        for name in self._sensor_health:
            out[name] = name not in body.failed
        seeing = all(out.get(n, True) for n in self._sensor_health)
        here = self.region
        for name in self._target:
            out[name] = (
                seeing
                and here is not None
                and any(
                    self.regions.contains(here, t.position)
                    for t in self.world.targets
                    if (not t.sensors or name in t.sensors) and t.present(self.time)
                )
            )
        for name, value in body.overrides.items():
            out[name] = value
        return out


# --- a whole fleet, offline -------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class TimedCall:
    at: float
    vehicle: str
    play: str | None


def run_fleet(
    vehicles: Sequence[ContinuousVehicle],
    duration: float,
    calls: Sequence[TimedCall] = (),
) -> dict[str, list[StepRecord]]:
    """Run ``vehicles`` together for ``duration`` seconds of simulated time with the
    operator's ``calls``; return every controller step of each vehicle (reset first)."""
    out: dict[str, list[StepRecord]] = {v.vehicle: [v.reset()] for v in vehicles}
    pending = sorted(calls, key=lambda c: c.at)
    by_id = {v.vehicle: v for v in vehicles}
    if not vehicles:
        return out
    dt = vehicles[0].world.dt
    ticks = round(duration / dt)
    index = 0
    for tick in range(ticks + 1):
        now = round(tick * dt, 9)
        while index < len(pending) and pending[index].at <= now + 1e-9:
            call = pending[index]
            index += 1
            record = by_id[call.vehicle].call(call.play)
            if record is not None:
                out[call.vehicle].append(record)
        if tick == ticks:
            break
        for vehicle in vehicles:
            out[vehicle.vehicle].extend(vehicle.tick().steps)
    return out


__all__ = [
    "ENERGY",
    "MAX_SETTLE",
    "Body",
    "ContinuousVehicle",
    "FaultSpec",
    "RandomFaults",
    "RegionMap",
    "Roles",
    "SimulationError",
    "StepRecord",
    "Stepper",
    "TargetSpec",
    "TickResult",
    "TimedCall",
    "WorldSettings",
    "energy_sensor",
    "run_fleet",
]
