"""Team constraints: guarantees (and assumptions) across the vehicles of a fleet.

A fleet file's ``constraints:`` list (docs/team.md) states properties of several vehicles
at once, over their outputs (regions, behaviors) and inputs (plays called, sensors),
named ``VEHICLE.NAME`` (``uav-1.R_CS``). Each kind is a frozen dataclass; every one has
a ``name`` (unique in the fleet, used in provenance and in unrealizable cores) and the
``location`` of its entry in the fleet file.

* :class:`AtMost`: at most ``count`` of ``vehicles`` are in ``region`` at any step (a
  shared resource, such as one charging station).
* :class:`Coverage`: while every member of ``vehicles`` has the play ``play`` called, at
  least ``count`` of them are in ``region`` (held once reached, reached again and again;
  docs/team.md gives the exact formulas).
* :class:`Separation`: no two of ``vehicles`` are in the same region of ``regions``.
* :class:`TeamFormula`: a GR(1) formula over qualified names, a guarantee of the team or
  an assumption about its environment.

This module depends only on :mod:`playcall.errors` and :mod:`playcall.ltl`, so the fleet
model can hold constraints without importing the rest of :mod:`playcall.team`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.errors import SourceLocation
from playcall.ltl.ast import Formula

ConstraintKind: TypeAlias = Literal["at_most", "coverage", "separation", "guarantee", "assumption"]
CONSTRAINT_KINDS: tuple[ConstraintKind, ...] = (
    "at_most",
    "coverage",
    "separation",
    "guarantee",
    "assumption",
)

SEPARATOR = "."
"""Between a vehicle ID and one of its names: ``uav-1.R_CS``."""


def qualify(vehicle: str, name: str) -> str:
    """The team-level name of ``name`` (a variable or region of ``vehicle``'s spec)."""
    return f"{vehicle}{SEPARATOR}{name}"


def split_qualified(name: str) -> tuple[str, str] | None:
    """``("uav-1", "R_CS")`` for ``"uav-1.R_CS"``; None for a name without a vehicle.

    Vehicle IDs may contain dots themselves (``a.b``); playbook names never do, so the
    last dot separates them."""
    vehicle, sep, rest = name.rpartition(SEPARATOR)
    if not sep or not vehicle or not rest:
        return None
    return vehicle, rest


@dataclass(frozen=True, slots=True)
class AtMost:
    """At most ``count`` of ``vehicles`` in ``region`` at every step (an invariant)."""

    name: str
    count: int
    region: str
    vehicles: tuple[str, ...]
    location: SourceLocation | None = None
    description: str = ""

    @property
    def kind(self) -> ConstraintKind:
        return "at_most"

    def summary(self) -> str:
        return f"at most {self.count} of {', '.join(self.vehicles)} in {self.region}"


@dataclass(frozen=True, slots=True)
class Coverage:
    """While every one of ``vehicles`` has ``play`` called, at least ``count`` of them
    are in ``region``: reached again and again while the call lasts, and once reached
    kept for as long as it lasts."""

    name: str
    region: str
    play: str
    vehicles: tuple[str, ...]
    count: int = 1
    team: str = ""  # the team's name when the constraint names a team
    location: SourceLocation | None = None
    description: str = ""

    @property
    def kind(self) -> ConstraintKind:
        return "coverage"

    def summary(self) -> str:
        who = self.team or ", ".join(self.vehicles)
        many = "a vehicle" if self.count == 1 else f"{self.count} vehicles"
        return f"while {who} run {self.play}, {many} of {who} in {self.region}"


@dataclass(frozen=True, slots=True)
class Separation:
    """No two of ``vehicles`` in one region of ``regions`` at the same step."""

    name: str
    vehicles: tuple[str, ...]
    regions: tuple[str, ...]
    location: SourceLocation | None = None
    description: str = ""

    @property
    def kind(self) -> ConstraintKind:
        return "separation"

    def summary(self) -> str:
        return f"no two of {', '.join(self.vehicles)} together in {', '.join(self.regions)}"


@dataclass(frozen=True, slots=True)
class TeamFormula:
    """A GR(1) formula over qualified names (``G !(uav-1.R_CS & uav-2.R_CS)``): a
    guarantee of the team, or an assumption about its environment (``role``)."""

    name: str
    role: Literal["guarantee", "assumption"]
    text: str
    formula: Formula
    vehicles: tuple[str, ...]  # the vehicles it mentions, in fleet order
    location: SourceLocation | None = None
    description: str = ""

    @property
    def kind(self) -> ConstraintKind:
        return self.role

    def summary(self) -> str:
        return self.text


TeamConstraint: TypeAlias = AtMost | Coverage | Separation | TeamFormula
"""One entry of a fleet file's ``constraints:``."""


__all__ = [
    "CONSTRAINT_KINDS",
    "SEPARATOR",
    "AtMost",
    "ConstraintKind",
    "Coverage",
    "Separation",
    "TeamConstraint",
    "TeamFormula",
    "qualify",
    "split_qualified",
]
