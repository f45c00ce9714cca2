"""The values ``playcall derive`` computes: fuel thresholds by region, the argument for
each, and the findings that no threshold can work (docs/derive.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from playcall.errors import SourceLocation
from playcall.playbook.model import VehicleModel
from playcall.playbook.vehicle import THRESHOLDS_FORMAT, THRESHOLDS_VERSION

Point = tuple[float, float]

MODEL_FIELDS = (
    "speed",
    "fuel_capacity",
    "fuel_burn",
    "fuel_reserve",
    "refuel_rate",
    "storage_fill",
    "deliver_rate",
    "margin",
)
"""The numbers of a :class:`VehicleModel` a thresholds file records."""


def model_to_json(model: VehicleModel) -> dict[str, Any]:
    """The numbers and names of ``model`` (not where they were written)."""
    out: dict[str, Any] = {key: getattr(model, key) for key in MODEL_FIELDS}
    out["burn"] = dict(model.burn)
    out["fuel_sensor"] = model.fuel_sensor
    out["charging_region"] = model.charging_region
    out["name"] = model.name
    return out


def model_from_json(data: dict[str, Any]) -> VehicleModel:
    """The inverse of :func:`model_to_json`."""
    return VehicleModel(
        speed=float(data["speed"]),
        fuel_capacity=float(data["fuel_capacity"]),
        fuel_burn=float(data["fuel_burn"]),
        fuel_reserve=float(data["fuel_reserve"]),
        refuel_rate=float(data["refuel_rate"]),
        storage_fill=float(data["storage_fill"]),
        deliver_rate=float(data["deliver_rate"]),
        margin=float(data["margin"]),
        burn=tuple((str(k), float(v)) for k, v in data["burn"].items()),
        fuel_sensor=data["fuel_sensor"],
        charging_region=data["charging_region"],
        name=data["name"],
    )


def _point_of(value: Any) -> Point:
    return (float(value[0]), float(value[1]))


def _pt(point: Point) -> str:
    return f"({point[0]:.2f}, {point[1]:.2f})"


@dataclass(frozen=True, slots=True)
class Leg:
    """One region of a worst-case route: flown inside ``region`` from ``start`` to the
    waypoint ``end`` next to the crossing into ``into`` (None: the leg ends in the
    charging region's boundary, the route's end), ``length`` long, plus the ``hop``
    across the boundary."""

    region: str
    start: Point
    end: Point
    length: float
    into: str | None
    hop: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return {
            "region": self.region,
            "from": [self.start[0], self.start[1]],
            "to": [self.end[0], self.end[1]],
            "length": self.length,
            "into": self.into,
            "hop": self.hop,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Leg:
        return cls(
            data["region"],
            _point_of(data["from"]),
            _point_of(data["to"]),
            float(data["length"]),
            data["into"],
            float(data["hop"]),
        )


@dataclass(frozen=True, slots=True)
class FuelArgument:
    """Why ``threshold`` fuel is enough to reach the charging region from anywhere in
    ``region``, with the numbers a reviewer checks (docs/derive.md, "The derivation").

    * ``chain``, ``legs``: the worst route (regions and legs), ``route`` its length
      (the legs and hops), ``band`` the first step from anywhere in the region onto the
      router's shrunk region, ``sampling`` the allowance for a start between sampled
      points (0 when exact), ``allowance`` the overshoot at ``crossings`` crossings;
      ``length`` = route + band + sampling + allowance;
    * ``flight`` = length × (1 + margin) / speed × burn; ``lag`` = the fuel burnt
      before the controller reacts (one step at the largest burn) and in one settle
      step (twice the transit burn for one step); ``threshold`` = flight + lag;
    * ``shortest``: no path from ``shortest_from`` to the charging region is shorter
      (straight to its convex hull), so ``necessary`` = shortest / speed × burn is less
      than any working threshold: a vehicle there with less runs dry whatever it does;
    * ``outbound``: the most fuel a flight from anywhere in the charging region to
      anywhere in this region takes (with the margin); ``arrival`` = capacity −
      outbound, the least a vehicle that left with a full tank has on arrival;
      ``endurance``: seconds of the plays' work (``work_burn`` per second) in this
      region before the sensor trips, for a region where plays work (``plays``).
    """

    region: str
    chain: tuple[str, ...]
    legs: tuple[Leg, ...]
    route: float
    band: float
    sampling: float
    crossings: int
    allowance: float
    length: float
    margin: float
    speed: float
    burn: float
    flight: float
    lag: float
    threshold: float
    shortest: float
    shortest_from: Point
    necessary: float
    outbound: float
    arrival: float
    capacity: float
    plays: tuple[str, ...] = ()
    work_burn: float | None = None
    endurance: float | None = None

    @property
    def share(self) -> float:
        """The threshold as a fraction of the tank."""
        return self.threshold / self.capacity

    def explain(self) -> str:
        """The argument in a few sentences (what ``playcall derive`` prints)."""
        per_unit = self.burn / self.speed
        if len(self.chain) == 1:
            route = f"{self.region} is the charging region: no flight is needed"
        else:
            parts = []
            for leg in self.legs:
                target = f"the crossing into {leg.into}" if leg.into else "its end"
                parts.append(
                    f"{leg.length:.2f} in {leg.region} from {_pt(leg.start)} to {_pt(leg.end)} "
                    f"({target})" + (f" + {leg.hop:.2f} across" if leg.hop > 0 else "")
                )
            extras = [f"{self.band:.2f} onto the route from the region's edge"]
            if self.sampling:
                extras.append(f"{self.sampling:.2f} between sampled starts")
            if self.crossings:
                extras.append(
                    f"{self.allowance:.2f} for overshooting {self.crossings} "
                    f"crossing{'s' if self.crossings != 1 else ''}"
                )
            route = (
                f"route {' -> '.join(self.chain)}: {'; '.join(parts)}; + "
                + ", ".join(extras)
                + f" = {self.length:.2f}"
            )
        text = (
            f"{self.region}: {route}. Fuel {self.length:.2f} x {1 + self.margin:.2f} (margin) "
            f"x {per_unit:.4g} per unit ({self.burn:g}/s at {self.speed:g} u/s) = "
            f"{self.flight:.2f}, + {self.lag:.2f} lag = {self.threshold:.2f} "
            f"({100 * self.share:.1f}% of the tank)."
        )
        if len(self.chain) > 1:
            text += (
                f" No route is shorter than {self.shortest:.2f} (from {_pt(self.shortest_from)} "
                f"straight to the charging region): below {self.necessary:.2f} a vehicle "
                "there runs dry whatever it does."
            )
        if self.endurance is not None and self.work_burn is not None:
            text += (
                f" Out from the charging region takes at most {self.outbound:.2f}, so a full "
                f"tank arrives with at least {self.arrival:.2f}: "
            )
            if self.endurance > 0:
                text += (
                    f"{self.endurance:.0f} s of {', '.join(self.plays)} at "
                    f"{self.work_burn:g}/s before the sensor trips."
                )
            else:
                text += "not above the threshold, so the sensor may trip on arrival."
        elif self.work_burn is not None and self.plays:
            text += f" {', '.join(self.plays)} burn nothing here: no limit on the work."
        return text

    def to_json(self) -> dict[str, Any]:
        return {
            "region": self.region,
            "threshold": self.threshold,
            "chain": list(self.chain),
            "legs": [leg.to_json() for leg in self.legs],
            "route": self.route,
            "band": self.band,
            "sampling": self.sampling,
            "crossings": self.crossings,
            "allowance": self.allowance,
            "length": self.length,
            "margin": self.margin,
            "speed": self.speed,
            "burn": self.burn,
            "flight": self.flight,
            "lag": self.lag,
            "shortest": self.shortest,
            "shortest_from": list(self.shortest_from),
            "necessary": self.necessary,
            "outbound": self.outbound,
            "arrival": self.arrival,
            "plays": list(self.plays),
            "work_burn": self.work_burn,
            "endurance": self.endurance,
            "capacity": self.capacity,
            "explanation": self.explain(),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> FuelArgument:
        def number(key: str) -> float:
            return float(data[key])

        def optional(key: str) -> float | None:
            return None if data[key] is None else float(data[key])

        return cls(
            region=data["region"],
            chain=tuple(data["chain"]),
            legs=tuple(Leg.from_json(leg) for leg in data["legs"]),
            route=number("route"),
            band=number("band"),
            sampling=number("sampling"),
            crossings=int(data["crossings"]),
            allowance=number("allowance"),
            length=number("length"),
            margin=number("margin"),
            speed=number("speed"),
            burn=number("burn"),
            flight=number("flight"),
            lag=number("lag"),
            threshold=number("threshold"),
            shortest=number("shortest"),
            shortest_from=_point_of(data["shortest_from"]),
            necessary=number("necessary"),
            outbound=number("outbound"),
            arrival=number("arrival"),
            capacity=number("capacity"),
            plays=tuple(data["plays"]),
            work_burn=optional("work_burn"),
            endurance=optional("endurance"),
        )


@dataclass(frozen=True, slots=True)
class Problem:
    """A fuel sensor that cannot work as designed, found before the mission: ``code``
    (``capacity-too-small``, ``no-route``, ``play-ignores-sensor``,
    ``competing-contingency``, ``not-refuelling``, ``refuel-too-slow``), the region it
    concerns (None: the whole playbook), what is wrong with the numbers, and a fix."""

    code: str
    region: str | None
    message: str
    fix: str
    location: SourceLocation | None = None

    def render(self) -> str:
        where = f"{self.location}: " if self.location else ""
        return f"{where}{self.message}\n    fix: {self.fix}"

    def to_json(self) -> dict[str, Any]:
        return {
            "code": self.code,
            "region": self.region,
            "message": self.message,
            "fix": self.fix,
            "location": None if self.location is None else self.location.to_json(),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Problem:
        where = data["location"]
        location = None if where is None else SourceLocation(**where)
        return cls(data["code"], data["region"], data["message"], data["fix"], location)


@dataclass(frozen=True, slots=True)
class FuelThresholds:
    """The derived fuel thresholds of one playbook for one vehicle model.

    ``arguments`` has one entry per region that has a threshold (regions the vehicle can
    reach from its start); ``problems`` lists the findings that no threshold works
    (``ok`` is False then); ``notes`` what the derivation assumes beyond the model;
    ``vehicles`` the fleet's vehicles it was derived for (``playcall derive --fleet``).
    :meth:`to_json` is the file ``playcall derive -o FILE`` writes, which a playbook's
    ``vehicle: {fuel_thresholds: FILE}`` reads; :meth:`from_json` reads it back.
    """

    playbook: str
    source: str
    sensor: str
    charging_region: str
    charging_behavior: str
    contingency: str
    model: VehicleModel
    dt: float
    arguments: tuple[FuelArgument, ...]
    problems: tuple[Problem, ...] = ()
    notes: tuple[str, ...] = ()
    unreachable: tuple[str, ...] = ()
    vehicles: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def thresholds(self) -> dict[str, float]:
        """Fuel at or below which the sensor must read false, by region."""
        return {a.region: a.threshold for a in self.arguments}

    def argument(self, region: str) -> FuelArgument:
        for argument in self.arguments:
            if argument.region == region:
                return argument
        raise KeyError(region)

    def to_json(self) -> dict[str, Any]:
        return {
            "format": THRESHOLDS_FORMAT,
            "version": THRESHOLDS_VERSION,
            "playbook": self.playbook,
            "source": self.source,
            "ok": self.ok,
            "sensor": self.sensor,
            "charging_region": self.charging_region,
            "charging_behavior": self.charging_behavior,
            "contingency": self.contingency,
            "dt": self.dt,
            "vehicles": list(self.vehicles),
            "model": model_to_json(self.model),
            "thresholds": self.thresholds,
            "arguments": [a.to_json() for a in self.arguments],
            "problems": [p.to_json() for p in self.problems],
            "notes": list(self.notes),
            "unreachable": list(self.unreachable),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> FuelThresholds:
        """The derivation :meth:`to_json` wrote (``ValueError`` when ``data`` is not a
        thresholds file of this version; ``KeyError``/``TypeError`` when one is
        damaged)."""
        if data.get("format") != THRESHOLDS_FORMAT or data.get("version") != THRESHOLDS_VERSION:
            raise ValueError(f"not a {THRESHOLDS_FORMAT} file of version {THRESHOLDS_VERSION}")
        return cls(
            playbook=data["playbook"],
            source=data["source"],
            sensor=data["sensor"],
            charging_region=data["charging_region"],
            charging_behavior=data["charging_behavior"],
            contingency=data["contingency"],
            model=model_from_json(data["model"]),
            dt=float(data["dt"]),
            arguments=tuple(FuelArgument.from_json(a) for a in data["arguments"]),
            problems=tuple(Problem.from_json(p) for p in data["problems"]),
            notes=tuple(data["notes"]),
            unreachable=tuple(data["unreachable"]),
            vehicles=tuple(data["vehicles"]),
        )
