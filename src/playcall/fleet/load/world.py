"""The fleet file's ``world:`` (docs/fleet.md), read by the first pass of the fleet loader.

The simulated world's numbers (the vehicle model's ranges, :data:`~playcall.playbook.
vehicle.NUMBERS`, and the step ``dt``), its seed, targets and roles are read here whole.
The faults are drafts: which vehicle a fault strikes and which of its playbook's health
sensors it fails are the second pass's to check (:mod:`playcall.fleet.load.resolve`), and
so are the sensors a random fault may fail.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from yaml.nodes import Node

from playcall.fleet.load.context import (
    FAULT_KEYS,
    RANDOM_KEYS,
    ROLE_KEYS,
    TARGET_KEYS,
    WORLD_KEYS,
    Context,
)
from playcall.nodereader import Entry
from playcall.playbook.vehicle import NUMBERS
from playcall.sim.continuous import (
    FaultKind,
    FaultSpec,
    RandomFaults,
    Roles,
    TargetSpec,
    WorldSettings,
)

BOUNDS: dict[str, tuple[float, float | None, bool, str]] = {
    "dt": (0.0, 10.0, True, "0.1"),
    **{key: NUMBERS[key][:4] for key in WORLD_KEYS if key in NUMBERS},
}
"""The numbers of ``world:``: low, high, whether low is excluded, an example."""

FAULT_KINDS: tuple[FaultKind, ...] = ("fail", "leak", "restore")


@dataclass(frozen=True, slots=True)
class FaultDraft:
    """A fault as read: ``vehicle`` and ``sensor`` (a name and its node) are checked by
    the second pass; ``kind`` is None when the fault has not exactly one kind."""

    path: str
    at: float | None
    vehicle: tuple[str, Node] | None
    kind: FaultKind | None
    sensor: tuple[str, Node] | None = None
    rate: float = 0.0
    duration: float | None = None


@dataclass(frozen=True, slots=True)
class RandomDraft:
    """``random_faults`` as read; ``kinds`` None when it is not given (every kind)."""

    rate: float
    kinds: list[tuple[str, Node]] | None
    leak_rate: float
    duration: float | None
    seed: int
    path: str = "world.random_faults"


@dataclass(frozen=True, slots=True)
class WorldDraft:
    """``world:`` as read: everything but the faults, which are drafts."""

    values: dict[str, float] = field(default_factory=dict)
    seed: int = WorldSettings().seed
    targets: tuple[TargetSpec, ...] = ()
    roles: Roles = field(default_factory=Roles)
    faults: list[FaultDraft] = field(default_factory=list)
    random: RandomDraft | None = None


def read_world(ctx: Context, top: dict[str, Entry]) -> WorldDraft:
    fields = ctx.section(top, "world", "world", WORLD_KEYS, "{speed: 2.0}")
    if fields is None:
        return WorldDraft()
    values: dict[str, float] = {}
    for key, (low, high, strict, example) in BOUNDS.items():
        value = ctx.number_at(
            fields, key, "world", f"world.{key}", example, low=low, high=high, strict_low=strict
        )
        if value is not None:
            values[key] = value
    seed = WorldSettings().seed
    if "seed" in fields:
        seed = ctx.integer(fields["seed"].value, "world.seed", "world.seed", "7") or 0
    targets = read_targets(ctx, fields)
    roles = read_roles(ctx, fields)
    faults = read_faults(ctx, fields)
    random = read_random_faults(ctx, fields)
    return WorldDraft(values, seed, tuple(targets), roles, faults, random)


def world_settings(
    draft: WorldDraft, faults: tuple[FaultSpec, ...], random: RandomFaults | None
) -> WorldSettings:
    """The world of ``draft`` with the faults the second pass resolved."""
    default, values = WorldSettings(), draft.values
    return WorldSettings(
        dt=values.get("dt", default.dt),
        speed=values.get("speed", default.speed),
        fuel_capacity=values.get("fuel_capacity", default.fuel_capacity),
        fuel_burn=values.get("fuel_burn", default.fuel_burn),
        fuel_reserve=values.get("fuel_reserve", default.fuel_reserve),
        refuel_rate=values.get("refuel_rate", default.refuel_rate),
        storage_fill=values.get("storage_fill", default.storage_fill),
        deliver_rate=values.get("deliver_rate", default.deliver_rate),
        seed=draft.seed,
        targets=draft.targets,
        faults=faults,
        random_faults=random,
        roles=draft.roles,
    )


def read_targets(ctx: Context, fields: dict[str, Entry]) -> list[TargetSpec]:
    if "targets" not in fields:
        return []
    out: list[TargetSpec] = []
    for index, path, item, entries in ctx.records(
        fields["targets"].value,
        "world.targets",
        "[{at: [8, 2]}]",
        "a target",
        "{name: truck, at: [8, 2]}",
        TARGET_KEYS,
    ):
        name = f"target-{index + 1}"
        if "name" in entries:
            name = (
                ctx.name(entries["name"].value, f"{path}.name", "the target's name", "truck")
                or name
            )
        node = ctx.required(
            entries, "at", item, path, "a target has no position 'at'", "add 'at: [x, y]'"
        )
        if node is None:
            continue
        point = ctx.point(node, f"{path}.at", "the target's position")
        sensors: tuple[str, ...] = ()
        if "sensor" in entries:
            sensor = ctx.name(entries["sensor"].value, f"{path}.sensor", "the sensor", "Target")
            sensors = (sensor,) if sensor else ()
        if point is not None:
            out.append(TargetSpec(name, point, sensors))
    return out


def read_roles(ctx: Context, fields: dict[str, Entry]) -> Roles:
    entries = ctx.section(fields, "roles", "world.roles", ROLE_KEYS, "{fuel: [Fuel]}")
    if entries is None:
        return Roles()
    default = Roles()
    chosen: dict[str, tuple[str, ...]] = {}
    for key in ROLE_KEYS:
        if key in entries:
            path = f"world.roles.{key}"
            chosen[key] = tuple(n for n, _ in ctx.names(entries[key].value, path, path, "[Fuel]"))
    return Roles(**{k: chosen.get(k, getattr(default, k)) for k in ROLE_KEYS})


def read_faults(ctx: Context, fields: dict[str, Entry]) -> list[FaultDraft]:
    if "faults" not in fields:
        return []
    out: list[FaultDraft] = []
    example = "{at: 30, vehicle: uav-2, fail: Fuel}"
    for _, path, item, entries in ctx.records(
        fields["faults"].value, "world.faults", f"[{example}]", "a fault", example, FAULT_KEYS
    ):
        at = None
        node = ctx.required(
            entries, "at", item, path, "a fault has no time 'at'", "add 'at: SECONDS'"
        )
        if node is not None:
            at = ctx.number(node, f"{path}.at", "the time of a fault (seconds)", "30", low=0.0)
        vehicle = None
        node = ctx.required(
            entries, "vehicle", item, path, "a fault has no 'vehicle'", "add 'vehicle: ID'"
        )
        if node is not None:
            name = ctx.name(node, f"{path}.vehicle", "the faulty vehicle", "uav-2")
            vehicle = (name, node) if name is not None else None
        kinds = [k for k in FAULT_KINDS if k in entries]
        if len(kinds) != 1:
            ctx.error(
                item,
                path,
                "fault-kind",
                "a fault must have exactly one of 'fail: SENSOR', 'leak: RATE' or "
                f"'restore: SENSOR' (this one has {', '.join(kinds) or 'none'})",
                f"for example {example}",
            )
            out.append(FaultDraft(path, at, vehicle, None))
            continue
        kind = kinds[0]
        duration = ctx.number_at(
            entries,
            "for",
            path,
            "the fault's duration (seconds)",
            "10",
            low=0.0,
            strict_low=True,
        )
        sensor: tuple[str, Node] | None = None
        rate = 0.0
        if kind == "leak":
            rate = (
                ctx.number_at(
                    entries,
                    "leak",
                    path,
                    "the leak rate (fuel per second)",
                    "2.0",
                    low=0.0,
                    strict_low=True,
                )
                or 0.0
            )
        else:
            node = entries[kind].value
            name = ctx.name(node, f"{path}.{kind}", "the faulty sensor", "Fuel")
            if name is None:
                out.append(FaultDraft(path, at, vehicle, None))
                continue
            sensor = (name, node)
        out.append(FaultDraft(path, at, vehicle, kind, sensor, rate, duration))
    return out


def read_random_faults(ctx: Context, fields: dict[str, Entry]) -> RandomDraft | None:
    path = "world.random_faults"
    entries = ctx.section(
        fields,
        "random_faults",
        path,
        RANDOM_KEYS,
        "{rate: 0.01, kinds: [Sensor, leak]}",
        null_ok=False,
    )
    if entries is None:
        return None
    rate = 0.0
    node = ctx.required(
        entries,
        "rate",
        fields["random_faults"].value,
        path,
        "random_faults has no 'rate'",
        "add 'rate: 0.01' (faults per vehicle per second)",
    )
    if node is not None:
        rate = (
            ctx.number(
                node,
                f"{path}.rate",
                "the fault rate (per vehicle and second)",
                "0.01",
                low=0.0,
                high=1.0,
            )
            or 0.0
        )
    kinds = None
    if "kinds" in entries:
        kinds = ctx.names(
            entries["kinds"].value, f"{path}.kinds", f"{path}.kinds", "[Sensor, leak]"
        )
    leak_rate = (
        ctx.number_at(entries, "leak_rate", path, "the leak rate", "1.0", low=0.0, strict_low=True)
        or 1.0
    )
    duration = ctx.number_at(
        entries, "for", path, "the duration of a random fault", "10", low=0.0, strict_low=True
    )
    seed = 0
    if "seed" in entries:
        seed = ctx.integer(entries["seed"].value, f"{path}.seed", "the seed", "7") or 0
    return RandomDraft(rate, kinds, leak_rate, duration, seed)
