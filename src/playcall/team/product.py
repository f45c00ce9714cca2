"""The joint specification of a team: the product of its vehicles' specs and the team
constraints, one :class:`~playcall.spec.model.GR1Spec`.

Every vehicle's spec (its playbook compiled by :func:`~playcall.spec.compiler.compile_playbook`)
is renamed into the team's name space: the variable ``region`` of uav-1 becomes
``uav-1.region`` with the values ``uav-1.R_o``, ``uav-1.R_CS``, ...; the command
``TrackTargetBC`` becomes ``uav-1.TrackTargetBC``, and so on (:func:`~playcall.team.model.qualify`).
Its assumptions and guarantees are kept, with provenance naming the vehicle
(``play uav-1.TrackTargetBC``, ``map: uav-1: R_CS moves only to itself or a neighbour``,
the playbook's own file and line). The team constraints (:mod:`playcall.team.compile`)
are added with provenance naming the constraint and its line in the fleet file.

The product is a GR(1) specification like any other: :func:`playcall.pipeline.synthesize`
solves it, :mod:`playcall.verify` checks and explains it, and
:class:`~playcall.runtime.symbolic.SymbolicExecutor` runs its controller. A joint
valuation splits into one valuation per vehicle in the vehicle's own names
(:meth:`TeamProduct.split`), which is what a coordinator sends each vehicle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Protocol, TypeAlias

from playcall.controller.model import StateView, view_valuation
from playcall.errors import PlaycallError
from playcall.playbook.model import Playbook
from playcall.spec.compiler import compile_playbook
from playcall.spec.model import PARTS, GR1Spec, Part, Provenance, SpecFormula, Variable
from playcall.team.compile import compile_constraint
from playcall.team.model import TeamConstraint, qualify
from playcall.team.names import map_names

__all__ = [
    "Member",
    "TeamError",
    "TeamMode",
    "TeamProduct",
    "TeamSource",
    "build_product",
    "product_of_fleet",
]

TeamMode: TypeAlias = Literal["joint"]
"""How a team's guarantees are made real. ``joint``: one controller for the whole team,
synthesized from the product (this module). A contracts mode (each vehicle synthesized
alone against assumptions about the others) would be another value, built from the same
compiled constraints."""


class TeamError(PlaycallError):
    """A team cannot be built as asked (a member without a playbook, a constraint on
    vehicles outside the team ...). Exit code 2."""


class TeamSource(Protocol):
    """What the team layer needs of a fleet (:class:`playcall.fleet.model.Fleet` is one)."""

    @property
    def name(self) -> str: ...

    @property
    def source(self) -> Path: ...

    @property
    def vehicle_ids(self) -> tuple[str, ...]: ...

    @property
    def constraints(self) -> tuple[TeamConstraint, ...]: ...

    def team(self, name: str) -> tuple[str, ...]: ...

    def playbook_of(self, vehicle_id: str) -> Playbook | None: ...


@dataclass(frozen=True, slots=True)
class Member:
    """One vehicle of the product: its own spec and the renaming into the team's names."""

    vehicle: str
    playbook: Playbook
    spec: GR1Spec  # in the vehicle's own names
    names: tuple[tuple[str, str], ...]  # own variable or enum value name -> qualified

    @property
    def variables(self) -> tuple[str, ...]:
        """The qualified names of the vehicle's variables, in its spec's order."""
        return tuple(qualify(self.vehicle, v.name) for v in self.spec.variables)


@dataclass(frozen=True)
class TeamProduct:
    """The joint specification of ``members`` under ``constraints``.

    ``skipped``: constraints of the fleet that concern none of the members (they are
    another team's business)."""

    name: str
    spec: GR1Spec
    members: tuple[Member, ...]
    constraints: tuple[TeamConstraint, ...]
    skipped: tuple[TeamConstraint, ...] = ()
    mode: TeamMode = "joint"

    @property
    def vehicles(self) -> tuple[str, ...]:
        return tuple(m.vehicle for m in self.members)

    def member(self, vehicle: str) -> Member:
        for member in self.members:
            if member.vehicle == vehicle:
                return member
        raise TeamError(
            f"vehicle {vehicle!r} is not in team {self.name!r}; its vehicles are "
            f"{', '.join(self.vehicles)}"
        )

    def split(self, values: Mapping[str, int]) -> dict[str, dict[str, int]]:
        """A joint valuation as one valuation per vehicle, in each vehicle's own names."""
        out: dict[str, dict[str, int]] = {}
        for member in self.members:
            out[member.vehicle] = {
                var.name: int(values[qualify(member.vehicle, var.name)])
                for var in member.spec.variables
            }
        return out

    def join(self, per_vehicle: Mapping[str, Mapping[str, int]]) -> dict[str, int]:
        """Per-vehicle valuations (own names) as one joint valuation; a vehicle's names
        not given are left out."""
        out: dict[str, int] = {}
        for member in self.members:
            given = per_vehicle.get(member.vehicle, {})
            for var in member.spec.variables:
                if var.name in given:
                    out[qualify(member.vehicle, var.name)] = int(given[var.name])
        return out

    def views(self, values: Mapping[str, int]) -> dict[str, StateView]:
        """Each vehicle's part of a joint valuation in playbook terms (play, sensors,
        region, behaviors)."""
        split = self.split(values)
        return {m.vehicle: view_valuation(m.spec, split[m.vehicle]) for m in self.members}


def _label(label: str, vehicle: str) -> str:
    head, sep, rest = label.partition(":")
    if head == "init" or not sep:
        return f"{label}:{vehicle}"
    return f"{head}:{qualify(vehicle, rest)}"


def _provenance(prov: Provenance, vehicle: str) -> Provenance:
    if prov.kind == "map" and prov.name == "regions":
        name = prov.name  # exactly one region: implied by the encoding, per vehicle
    else:
        name = qualify(vehicle, prov.name) if prov.name else vehicle
    detail = prov.detail
    if prov.kind not in ("assumption", "guarantee"):
        detail = f"{vehicle}: {detail}" if detail else vehicle
    return Provenance(prov.kind, name, prov.template, prov.location, detail)


def _rename_spec(
    spec: GR1Spec, vehicle: str
) -> tuple[tuple[Variable, ...], dict[Part, list[SpecFormula]], dict[str, str]]:
    names: dict[str, str] = {}
    for var in spec.variables:
        for value in var.values:
            names[value] = qualify(vehicle, value)
    for var in spec.variables:  # a variable's name wins over a value of the same name
        names[var.name] = qualify(vehicle, var.name)
    variables = tuple(
        Variable(
            qualify(vehicle, v.name),
            v.owner,
            v.kind,
            v.low,
            v.high,
            tuple(qualify(vehicle, x) for x in v.values),
            v.role,
            f"{vehicle}: {v.description}" if v.description else vehicle,
        )
        for v in spec.variables
    )
    parts: dict[Part, list[SpecFormula]] = {}
    for part, items in spec.parts():
        parts[part] = [
            SpecFormula(
                map_names(item.formula, names),
                tuple(_provenance(p, vehicle) for p in item.provenance),
                _label(item.label, vehicle),
            )
            for item in items
        ]
    return variables, parts, names


def build_product(
    members: Sequence[tuple[str, Playbook]],
    constraints: Sequence[TeamConstraint] = (),
    *,
    name: str = "team",
    source: str = "",
    skipped: Sequence[TeamConstraint] = (),
) -> TeamProduct:
    """The joint specification of the vehicles ``members`` (ID, playbook) under
    ``constraints``, which may mention only those vehicles (:class:`TeamError` names a
    constraint that mentions another)."""
    if not members:
        raise TeamError(f"team {name!r} has no vehicles")
    ids = [vid for vid, _ in members]
    if len(set(ids)) != len(ids):
        raise TeamError(f"team {name!r} lists a vehicle twice: {', '.join(ids)}")
    for constraint in constraints:
        outside = [v for v in constraint.vehicles if v not in ids]
        if outside:
            raise TeamError(_outside_message(constraint, outside, name))
    compiled: dict[int, GR1Spec] = {}
    variables: list[Variable] = []
    parts: dict[Part, list[SpecFormula]] = {part: [] for part in PARTS}
    built: list[Member] = []
    for vid, playbook in members:
        spec = compiled.get(id(playbook))
        if spec is None:
            spec = compiled[id(playbook)] = compile_playbook(playbook)
        own_vars, own_parts, names = _rename_spec(spec, vid)
        variables.extend(own_vars)
        for part in PARTS:
            parts[part].extend(own_parts.get(part, []))
        built.append(Member(vid, playbook, spec, tuple(names.items())))
    for constraint in constraints:
        for part, formula in compile_constraint(constraint).formulas:
            parts[part].append(formula)
    options = (("team", "joint"), ("vehicles", ",".join(ids)))
    spec = GR1Spec(
        name=name,
        variables=tuple(variables),
        env_init=tuple(parts["env_init"]),
        env_safety=tuple(parts["env_safety"]),
        env_liveness=tuple(parts["env_liveness"]),
        sys_init=tuple(parts["sys_init"]),
        sys_safety=tuple(parts["sys_safety"]),
        sys_liveness=tuple(parts["sys_liveness"]),
        options=options,
        source=source,
    )
    return TeamProduct(name, spec, tuple(built), tuple(constraints), tuple(skipped))


def _outside_message(constraint: TeamConstraint, outside: list[str], team: str) -> str:
    where = f" ({constraint.location})" if constraint.location is not None else ""
    return (
        f"team constraint {constraint.name}{where} concerns {', '.join(outside)}, which "
        f"{'is' if len(outside) == 1 else 'are'} not in team {team}: a joint controller "
        "can guarantee it only with every vehicle it names; check a team that has them all "
        "(or the whole fleet: no --team)"
    )


def product_of_fleet(fleet: TeamSource, team: str | None = None) -> TeamProduct:
    """The joint specification of a fleet's team ``team`` (None: every vehicle of the
    fleet) under the fleet's constraints: those that concern only the team's vehicles
    are kept, those that concern none of them are skipped (``TeamProduct.skipped``), and
    one that concerns some of them and another vehicle is an error (:class:`TeamError`):
    the team alone cannot guarantee it."""
    ids = fleet.team(team) if team is not None else fleet.vehicle_ids
    label = f"{fleet.name}/{team}" if team is not None else fleet.name
    members: list[tuple[str, Playbook]] = []
    for vid in ids:
        playbook = fleet.playbook_of(vid)
        if playbook is None:
            raise TeamError(
                f"vehicle {vid} of fleet {fleet.name} has no playbook, and joint synthesis "
                "builds the team's controller from the playbooks; give it "
                "`playbook: FILE` in the fleet file"
            )
        members.append((vid, playbook))
    kept: list[TeamConstraint] = []
    skipped: list[TeamConstraint] = []
    for constraint in fleet.constraints:
        inside = [v for v in constraint.vehicles if v in ids]
        outside = [v for v in constraint.vehicles if v not in ids]
        if not inside:
            skipped.append(constraint)
        elif outside:
            raise TeamError(_outside_message(constraint, outside, team or fleet.name))
        else:
            kept.append(constraint)
    return build_product(members, kept, name=label, source=str(fleet.source), skipped=skipped)
