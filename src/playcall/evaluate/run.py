"""Bounded simulated missions with sampled classifier errors (``playcall evaluate``).

Each run flies one vehicle of the playbook in the continuous simulator
(:mod:`playcall.sim.continuous`) for ``duration`` seconds with one play called at the
start, while the controller reads its sensors through a classifier
(:mod:`playcall.sim.classifier`). The world knows the truth; the metrics compare what the
vehicle does with what the truth calls for (docs/evaluate.md, "Metrics"):

* the *demand* of the truth: the called play's behavior 1 or 2 by its mission sensor's
  true value, while its health sensors truly hold; the behavior of every contingency
  whose trigger truly holds (masked by priorities as in fix 7);
* **time to first correct behavior**: from the moment the play's mission sensor literal
  first turns true in the world (the mission event) to the first moment the vehicle
  performs behavior 2 in its region;
* **wrong-behavior time**: seconds the vehicle performs, in its region, a behavior the
  truth does not demand;
* **wrong switches**: controller steps that turn on a behavior the truth does not demand;
  **false alarms** those of them that turn on behavior 2 (a wrong TrackTarget switch);
* **fallbacks** (the executor left the controller) and **assumption violations**;
* **fuel incidents**: the tank ran dry;
* **mission success**: no fuel incident, no fallback, and behavior 2 performed after the
  mission event when there was one.

The mission event: for a play whose mission sensor is a target sensor (the simulator's
``target`` role) a target appears in the play's region 2 (else region 1) at a time drawn
in [0.3, 0.6] of the mission; a storage sensor (``DataOut``) turns true when the storage
is full, as the physics says; any other mission sensor is set true at that drawn time.
Everything is drawn from ``seed``: run r uses ``f"{seed}/{r}"``, so two controllers
evaluated with one seed meet the same worlds and, until they act differently, the same
classifier errors.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from playcall.controller.symbolic import AnyController
from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.evaluate.stats import Estimate, mean_interval, share_interval
from playcall.playbook.model import Play, Playbook
from playcall.sim.classifier import ClassifierModel, SensorError
from playcall.sim.continuous import ContinuousVehicle, RegionMap, TargetSpec, WorldSettings

DRY = 1e-9
"""A tank at or below this is empty (a fuel incident)."""

DEFAULT_FALSE_POSITIVE = 0.05
"""The mission sensors' false-positive rate without a classifier file."""

EVENT_WINDOW = (0.3, 0.6)
"""When the mission event happens, as shares of the mission's duration."""


@dataclass(frozen=True, slots=True)
class RunMetrics:
    """What one simulated mission measured (see the module docstring)."""

    run: int
    play: str
    event_at: float | None
    first_correct: float | None
    wrong_time: float
    wrong_switches: int
    false_alarms: int
    fallbacks: int
    violations: int
    dry: bool
    success: bool
    samples: int
    wrong_readings: int

    def to_json(self) -> dict[str, Any]:
        return {
            "run": self.run,
            "play": self.play,
            "event_at": self.event_at,
            "first_correct": self.first_correct,
            "wrong_time": round(self.wrong_time, 6),
            "wrong_switches": self.wrong_switches,
            "false_alarms": self.false_alarms,
            "fallbacks": self.fallbacks,
            "violations": self.violations,
            "dry": self.dry,
            "success": self.success,
            "samples": self.samples,
            "wrong_readings": self.wrong_readings,
        }


METRICS: tuple[tuple[str, str, str], ...] = (
    ("first_correct", "time to first correct behavior", "s"),
    ("wrong_time", "wrong-behavior time", "s"),
    ("wrong_switches", "wrong switches", "/run"),
    ("false_alarms", "false alarms (wrong switches to behavior 2)", "/run"),
    ("fallbacks", "fallbacks", "/run"),
    ("violations", "assumption violations", "/run"),
    ("fuel_incidents", "fuel incidents (tank dry)", "share"),
    ("success", "mission success", "share"),
)
"""The reported metrics: key, name, unit (``share``: a share of the runs)."""


@dataclass(frozen=True, slots=True)
class Summary:
    """The metrics of a set of runs, each with its 95 % interval."""

    estimates: tuple[tuple[str, Estimate], ...]
    runs: int

    def of(self, key: str) -> Estimate:
        return dict(self.estimates)[key]

    def to_json(self) -> dict[str, Any]:
        return {key: e.to_json() for key, e in self.estimates}


def summarize(runs: Sequence[RunMetrics]) -> Summary:
    n = len(runs)
    firsts = [r.first_correct for r in runs if r.first_correct is not None]
    estimates = (
        ("first_correct", mean_interval(firsts)),
        ("wrong_time", mean_interval([r.wrong_time for r in runs])),
        ("wrong_switches", mean_interval([float(r.wrong_switches) for r in runs])),
        ("false_alarms", mean_interval([float(r.false_alarms) for r in runs])),
        ("fallbacks", mean_interval([float(r.fallbacks) for r in runs])),
        ("violations", mean_interval([float(r.violations) for r in runs])),
        ("fuel_incidents", share_interval(sum(r.dry for r in runs), n)),
        ("success", share_interval(sum(r.success for r in runs), n)),
    )
    return Summary(estimates, n)


def default_classifier(
    playbook: Playbook, plays: Sequence[str], rate: float = DEFAULT_FALSE_POSITIVE
) -> ClassifierModel:
    """Without a classifier file: the mission sensors of ``plays`` have false-positive
    rate ``rate`` (per sample, single wrong readings), every other sensor is perfect; one
    sample a second."""
    names = dict.fromkeys(
        p.mission_sensor.sensor for p in playbook.plays if p.command in plays and p.mission_sensor
    )
    return ClassifierModel(
        tuple((n, SensorError(false_positive=rate)) for n in names),
        name=f"default: false_positive {rate:g} on the mission sensors",
    )


def with_false_positive(
    model: ClassifierModel, playbook: Playbook, plays: Sequence[str], rate: float
) -> ClassifierModel:
    """``model`` with the false-positive rate of the mission sensors of ``plays`` set to
    ``rate`` (the other parameters kept): one point of the sweep."""
    out = model
    for name in dict.fromkeys(
        p.mission_sensor.sensor for p in playbook.plays if p.command in plays and p.mission_sensor
    ):
        out = out.with_sensor(name, replace(model.of(name), false_positive=rate))
    return out


def with_confirm(playbook: Playbook, confirm: int | None) -> Playbook:
    """``playbook`` with ``confirm: confirm`` on every play with a mission sensor (None or
    1: no confirm anywhere)."""
    plays = tuple(
        replace(p, confirm=confirm) if p.mission_sensor is not None else p for p in playbook.plays
    )
    return replace(playbook, plays=plays)


def confirms_of(playbook: Playbook) -> int | None:
    """The largest ``confirm:`` of the playbook's plays (None: none above 1)."""
    values = [p.confirm for p in playbook.plays if p.confirm is not None and p.confirm >= 2]
    return max(values) if values else None


def check_plays(playbook: Playbook, plays: Sequence[str]) -> tuple[str, ...]:
    """The plays to evaluate: ``plays`` (each must exist), else every play with a mission
    sensor, else every play."""
    if plays:
        known = playbook.commands
        bad = [p for p in plays if p not in known]
        if bad:
            raise InputError(
                [
                    Diagnostic(
                        SourceLocation(playbook.source, field="plays"),
                        f"unknown play {bad[0]!r} (the playbook's plays: {', '.join(known)})",
                        "pass one of the playbook's plays to --play",
                        "unknown-play",
                    )
                ]
            )
        return tuple(plays)
    with_sensor = tuple(p.command for p in playbook.plays if p.mission_sensor is not None)
    return with_sensor or playbook.commands


def _demand(playbook: Playbook, play: Play, truth: dict[str, bool]) -> set[str]:
    out: set[str] = set()
    triggered = [
        c
        for c in playbook.contingencies
        if all(not truth.get(h, True) for h in c.health_false)
        and all(truth.get(h, True) for h in c.health_true)
    ]
    for c in triggered:
        if not any(m in triggered for m in playbook.masking(c)):
            out.add(c.behavior)
    if all(truth.get(h, True) for h in play.health):
        if play.mission_sensor is None or play.behavior_2 is None:
            out.add(play.behavior_1)
        else:
            literal = play.mission_sensor
            holds = truth.get(literal.sensor, False) == literal.positive
            out.add(play.behavior_2 if holds else play.behavior_1)
    return out


def run_missions(
    playbook: Playbook,
    controller: AnyController,
    classifier: ClassifierModel,
    *,
    runs: int,
    seed: int,
    duration: float,
    plays: Sequence[str],
    dt: float = 0.1,
) -> tuple[RunMetrics, ...]:
    """Fly ``runs`` missions of ``duration`` seconds (see the module docstring)."""
    regions = RegionMap.from_playbook(playbook)
    tasks = {b.name: b.task for b in playbook.behaviors}
    base = WorldSettings(dt=dt)
    roles = base.roles
    start = regions.interior(playbook.start)
    out: list[RunMetrics] = []
    for run in range(runs):
        rng = random.Random(f"{seed}/{run}")
        play = playbook.play(rng.choice(list(plays)))
        drawn = round(rng.uniform(*EVENT_WINDOW) * duration, 1)
        literal = play.mission_sensor
        targets: tuple[TargetSpec, ...] = ()
        override_at: float | None = None
        if literal is not None and literal.sensor in roles.target:
            where = play.region_2 or play.region_1 or playbook.start
            targets = (TargetSpec("target", regions.interior(where), appears=drawn),)
        elif literal is not None and literal.sensor not in roles.storage:
            override_at = drawn
        world = replace(base, seed=seed * 1000 + run, targets=targets)
        vehicle = ContinuousVehicle(
            "vehicle",
            controller,
            regions,
            world,
            start,
            behaviors_tasks=tasks,
            classifier=classifier,
            classifier_seed=f"{seed}/{run}",
        )
        records = [vehicle.reset()]
        called = vehicle.call(play.command)
        if called is not None:
            records.append(called)
        event_at: float | None = None
        first_correct: float | None = None
        wrong_time = 0.0
        wrong_switches = false_alarms = fallbacks = violations = 0
        dry = False
        previous: set[str] = set()
        in_fallback = False
        ticks = round(duration / dt)

        def account(steps: Sequence[Any], truth: dict[str, bool], play: Play) -> None:
            nonlocal previous, in_fallback, wrong_switches, false_alarms, fallbacks, violations
            demand = _demand(playbook, play, truth)
            for record in steps:
                kinds = [kind for kind, _ in record.events]
                violations += kinds.count("assumption-violation")
                if record.fallback and not in_fallback:
                    fallbacks += 1
                in_fallback = record.fallback
                now = set(record.behaviors)
                new = now - previous
                if new - demand:
                    wrong_switches += 1
                    if play.behavior_2 is not None and play.behavior_2 in new - demand:
                        false_alarms += 1
                previous = now

        account(records, vehicle.truth, play)
        for tick in range(ticks):
            now = round((tick + 1) * dt, 9)
            if override_at is not None and literal is not None and now >= override_at - 1e-9:
                vehicle.body.overrides[literal.sensor] = True
                override_at = None
            result = vehicle.tick()
            truth = vehicle.truth
            account(result.steps, truth, play)
            if (
                literal is not None
                and event_at is None
                and truth.get(literal.sensor, False) == literal.positive
            ):
                event_at = vehicle.time
            last = vehicle.stepper.last
            performed = set(last.behaviors) if last.region == vehicle.region else set()
            if performed - _demand(playbook, play, truth):
                wrong_time += dt
            if (
                event_at is not None
                and first_correct is None
                and play.behavior_2 is not None
                and play.behavior_2 in performed
            ):
                first_correct = round(vehicle.time - event_at, 9)
            if vehicle.body.fuel <= DRY:
                dry = True
        reached = event_at is None or first_correct is not None
        samples = vehicle.classifier.samples if vehicle.classifier is not None else 0
        wrong = vehicle.classifier.wrong if vehicle.classifier is not None else 0
        out.append(
            RunMetrics(
                run,
                play.command,
                event_at,
                first_correct,
                wrong_time,
                wrong_switches,
                false_alarms,
                fallbacks,
                violations,
                dry,
                not dry and fallbacks == 0 and reached,
                samples,
                wrong,
            )
        )
    return tuple(out)


__all__ = [
    "DEFAULT_FALSE_POSITIVE",
    "DRY",
    "METRICS",
    "RunMetrics",
    "Summary",
    "check_plays",
    "confirms_of",
    "default_classifier",
    "run_missions",
    "summarize",
    "with_confirm",
    "with_false_positive",
]
