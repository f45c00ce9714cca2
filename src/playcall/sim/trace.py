"""A run of a controller, step by step, in the playbook's own terms.

This is what the simulator produces, what the pictures draw, what ``--format json``
prints, and what the explanation layer shows for a counter-play.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, slots=True)
class TraceStep:
    """One step: the inputs the environment chose and the outputs the vehicle answered.

    ``play`` is the command that is true (at most one, by assumption (5)), ``sensors``
    the value of every mission and health sensor, ``region`` the region the vehicle is in,
    ``behaviors`` the behaviors that are on, ``state`` the controller state id (None when
    running from the symbolic strategy or in fallback), ``events`` what the executor
    reported at this step (for example ``assumption-violation``, ``fallback``).
    """

    step: int
    play: str | None
    sensors: tuple[tuple[str, bool], ...]
    region: str
    behaviors: tuple[str, ...]
    state: int | None = None
    goal: int | None = None
    events: tuple[str, ...] = ()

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
        }
        if self.goal is not None:
            out["goal"] = self.goal
        out["events"] = list(self.events)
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
