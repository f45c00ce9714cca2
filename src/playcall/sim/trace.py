"""A run of a controller, step by step, in the playbook's own terms.

This is what the simulator produces, what the pictures draw, what ``--format json``
prints, and what the explanation layer shows for a counter-play.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, slots=True)
class TraceEvent:
    """What the executor reported at a step, with its details.

    ``kind`` is the event's kind (``assumption-violation``, ``fallback``,
    ``unsafe-fallback``, ``resynchronized``) and ``message`` says it in a sentence. For an
    assumption violation, ``labels``, ``descriptions`` (provenance, e.g. ``mutex
    SearchForest (5) @ playbook.yaml:44:3``) and ``formulas`` (in the formula syntax, e.g.
    ``G (X SearchForest -> !X TrackTargetBC & !X SearchForestPerimeter)``) name the broken
    formulas, one entry each; ``reason`` is why a fallback happened (None for the other
    kinds).
    """

    kind: str
    message: str = ""
    labels: tuple[str, ...] = ()
    descriptions: tuple[str, ...] = ()
    formulas: tuple[str, ...] = ()
    reason: str | None = None

    def lines(self) -> list[str]:
        """The event for a reader: a broken assumption as its label and formula, then its
        provenance on the next line; other events as ``kind: message``."""
        if self.kind != "assumption-violation" or not self.labels:
            return [f"{self.kind}: {self.reason or self.message}"]
        out: list[str] = []
        for label, formula, where in zip(
            self.labels, self.formulas or ("",) * len(self.labels), self.descriptions, strict=True
        ):
            out.append(f"assumption broken: {label}  {formula}".rstrip())
            out.append(f"  ← {where}")
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "message": self.message,
            "labels": list(self.labels),
            "descriptions": list(self.descriptions),
            "formulas": list(self.formulas),
            "reason": self.reason,
        }


@dataclass(frozen=True, slots=True)
class TraceStep:
    """One step: the inputs the environment chose and the outputs the vehicle answered.

    ``play`` is the command that is true (at most one, by assumption (5)), ``sensors``
    the value of every mission and health sensor, ``region`` the region the vehicle is in,
    ``behaviors`` the behaviors that are on, ``state`` the controller state id (None when
    running from the symbolic strategy or in fallback), ``goal`` the goal the controller
    pursues (None in fallback), ``events`` the kinds of what the executor reported at
    this step (for example ``assumption-violation``, ``fallback``) and ``details`` the
    same events with their details, in the same order. ``values`` is the full valuation
    of the specification's variables (spec order; empty when not recorded), which
    expectations about goals evaluate (:mod:`playcall.sim.expect`); it is not part of
    :meth:`to_json`.
    """

    step: int
    play: str | None
    sensors: tuple[tuple[str, bool], ...]
    region: str
    behaviors: tuple[str, ...]
    state: int | None = None
    goal: int | None = None
    events: tuple[str, ...] = ()
    details: tuple[TraceEvent, ...] = ()
    values: tuple[tuple[str, int], ...] = ()

    def sensor(self, name: str) -> bool:
        return dict(self.sensors)[name]

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "step": self.step,
            "play": self.play,
            "sensors": dict(self.sensors),
            "region": self.region,
            "behaviors": list(self.behaviors),
            "state": self.state,
            "goal": self.goal,
            "events": list(self.events),
            "event_details": [e.to_json() for e in self.details],
        }
        return out


@dataclass(frozen=True, slots=True)
class Lanes:
    """What a timeline shows, in order: plays (commands), sensors, behaviors, regions."""

    plays: tuple[str, ...]
    mission_sensors: tuple[str, ...]
    health_sensors: tuple[str, ...]
    behaviors: tuple[str, ...]
    regions: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Trace:
    title: str
    lanes: Lanes
    steps: tuple[TraceStep, ...] = field(default=())

    def to_json(self) -> list[dict[str, Any]]:
        return [s.to_json() for s in self.steps]

    @property
    def regions_visited(self) -> tuple[str, ...]:
        """Regions in visiting order, consecutive repeats collapsed."""
        out: list[str] = []
        for s in self.steps:
            if not out or out[-1] != s.region:
                out.append(s.region)
        return tuple(out)
