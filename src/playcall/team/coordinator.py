"""The coordinator: a team's joint controller run on the operator side.

In joint mode one controller decides for the whole team (:mod:`playcall.team.joint`).
The :class:`Coordinator` holds it: it keeps what each vehicle has been called to do and
what its sensors read, steps the joint controller once for all of them (a Mealy step of
:class:`~playcall.runtime.symbolic.SymbolicExecutor`, with its assumption monitoring and
safe fallback), and answers each vehicle's part, in the vehicle's own names: the region
it must go to and the behaviors it performs (:class:`TeamStep`). A vehicle agent takes
that answer as its goal; here the vehicles are simulated (:func:`simulate_team`); in the
fleet, :mod:`playcall.fleet.teamrun` feeds it the vehicles' states and sends the answers.

:func:`simulate_team` plays a random environment against the coordinator: every step
each vehicle's call and sensors may change at random (seeded, so a run is reproducible),
and only into inputs every environment assumption of the product allows (checked with
the explicit evaluator of :mod:`playcall.spec.evaluate`, which shares no code with the
BDDs). The run is what tests and ``playcall team simulate`` check the team constraints
on.
"""

from __future__ import annotations

import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from playcall.controller.model import StateView
from playcall.controller.symbolic import SymbolicController
from playcall.runtime.executor import Executor, RuntimeEvent, StepResult
from playcall.runtime.symbolic import SymbolicExecutor
from playcall.spec.evaluate import EnumTable, compile_safety
from playcall.team.model import TeamConstraint, qualify
from playcall.team.product import TeamError, TeamProduct

__all__ = [
    "ConstraintCheck",
    "Coordinator",
    "RandomEnvironment",
    "TeamRun",
    "TeamStep",
    "check_run",
    "simulate_team",
]


@dataclass(frozen=True)
class TeamStep:
    """One step of the joint controller: the joint valuation, each vehicle's part of it
    in its own names (``vehicles``: inputs and outputs; ``views``: play, sensors, region,
    behaviors), the controller state (None in fallback) and the executor's events."""

    step: int
    values: Mapping[str, int]
    vehicles: Mapping[str, Mapping[str, int]]
    views: Mapping[str, StateView]
    state: int | None
    events: tuple[RuntimeEvent, ...] = ()

    @property
    def in_fallback(self) -> bool:
        return self.state is None

    def region(self, vehicle: str) -> str | None:
        return self.views[vehicle].region

    def in_region(self, region: str) -> tuple[str, ...]:
        """The vehicles in ``region`` at this step."""
        return tuple(v for v, view in self.views.items() if view.region == region)


class Coordinator:
    """Runs a team's joint controller for the operator (see the module docstring).

    ``call`` and ``sense`` change what the next :meth:`step` gives the controller;
    :meth:`step_inputs` steps with a whole joint input valuation instead."""

    def __init__(self, product: TeamProduct, controller: SymbolicController) -> None:
        if tuple(v.name for v in controller.spec.variables) != tuple(
            v.name for v in product.spec.variables
        ):
            raise TeamError(
                f"the controller {controller.name!r} is not the joint controller of team "
                f"{product.name!r} (its variables differ)"
            )
        self.product = product
        self.controller = controller
        self.executor: Executor = SymbolicExecutor(controller)
        self._inputs = tuple(v.name for v in product.spec.inputs)
        self._pending: dict[str, int] = {}
        self.last: TeamStep | None = None

    # --- what the operator does -------------------------------------------------------

    def reset(self, inputs: Mapping[str, int] | None = None) -> TeamStep:
        """Start: the controller's initial state for the joint ``inputs`` (None: its
        smallest admissible ones: no play, mission sensors false, health sensors true)."""
        result = self.executor.reset(inputs)
        self._pending = {n: int(result.values[n]) for n in self._inputs}
        return self._record(result)

    def call(self, play: str | None, vehicles: Sequence[str]) -> None:
        """Call ``play`` (None: cancel) on ``vehicles`` for the next step: the play's
        command on, every other command of each vehicle off."""
        for vid in vehicles:
            member = self.product.member(vid)
            commands = [v.name for v in member.spec.variables if v.role == "command"]
            if play is not None and play not in commands:
                raise TeamError(
                    f"{vid}'s playbook {member.playbook.name} has no play {play}; its plays "
                    f"are {', '.join(commands)}"
                )
            for command in commands:
                self._pending[qualify(vid, command)] = int(command == play)

    def sense(self, vehicle: str, values: Mapping[str, bool | int]) -> None:
        """Sensor readings of ``vehicle`` (its own sensor names) for the next step."""
        member = self.product.member(vehicle)
        sensors = {v.name for v in member.spec.variables if v.role in ("mission", "health")}
        for name, value in values.items():
            if name not in sensors:
                raise TeamError(
                    f"{name} is not a sensor of {vehicle}; its sensors are "
                    f"{', '.join(sorted(sensors))}"
                )
            self._pending[qualify(vehicle, name)] = int(value)

    def step(self) -> TeamStep:
        """One step with the calls and sensor readings given so far."""
        if self.last is None:
            raise TeamError("call reset() before step()")
        return self.step_inputs(dict(self._pending))

    def step_inputs(self, inputs: Mapping[str, int]) -> TeamStep:
        """One step with the joint next inputs ``inputs`` (qualified names)."""
        result = self.executor.step(inputs)
        self._pending = {n: int(result.values[n]) for n in self._inputs}
        return self._record(result)

    @property
    def inputs(self) -> dict[str, int]:
        """The joint inputs the next :meth:`step` will give."""
        return dict(self._pending)

    def _record(self, result: StepResult) -> TeamStep:
        values = dict(result.values)
        step = TeamStep(
            result.step,
            values,
            self.product.split(values),
            self.product.views(values),
            result.state,
            result.events,
        )
        self.last = step
        return step


@dataclass(frozen=True)
class RandomEnvironment:
    """How the random environment of :func:`simulate_team` behaves, per vehicle and step:
    with probability ``call_change`` its call changes (to one of its plays or, with
    ``cancel`` of those changes, to none); each health sensor fails with probability
    ``fail`` and recovers with ``recover``; each mission sensor flips with ``flip``;
    ``team_call``: the probability that a change calls one play on every vehicle at once
    (as a team call does). Candidate inputs that break an environment assumption are
    drawn again (up to ``attempts`` times), else the inputs stay as they were."""

    call_change: float = 0.15
    cancel: float = 0.2
    team_call: float = 0.5
    fail: float = 0.08
    recover: float = 0.25
    flip: float = 0.2
    attempts: int = 50


@dataclass(frozen=True)
class TeamRun:
    """A run of the coordinator against a random environment (``seed``)."""

    product: TeamProduct
    seed: int
    steps: tuple[TeamStep, ...] = field(default=())

    @property
    def fallbacks(self) -> tuple[TeamStep, ...]:
        return tuple(s for s in self.steps if s.in_fallback)


def simulate_team(
    product: TeamProduct,
    controller: SymbolicController,
    *,
    steps: int = 100,
    seed: int = 0,
    environment: RandomEnvironment | None = None,
) -> TeamRun:
    """``steps`` steps of the joint controller against a random environment that keeps
    every environment assumption of the product (seeded by ``seed``)."""
    env = environment or RandomEnvironment()
    rng = random.Random(seed)
    coordinator = Coordinator(product, controller)
    enums = EnumTable(product.spec)
    assumptions = [compile_safety(f.formula, enums) for f in product.spec.env_safety]
    out = [coordinator.reset()]
    for _ in range(steps):
        current = dict(out[-1].values)
        inputs = coordinator.inputs
        chosen = inputs
        for _attempt in range(env.attempts):
            candidate = _draw(product, inputs, rng, env)
            following = dict(current)
            following.update(candidate)
            if all(check(current, following) for check in assumptions):
                chosen = candidate
                break
        out.append(coordinator.step_inputs(chosen))
    return TeamRun(product, seed, tuple(out))


def _draw(
    product: TeamProduct, inputs: Mapping[str, int], rng: random.Random, env: RandomEnvironment
) -> dict[str, int]:
    out = dict(inputs)
    members = product.members
    if rng.random() < env.call_change:
        chosen = [m for m in members if rng.random() < 0.5] or [rng.choice(members)]
        if rng.random() < env.team_call:
            chosen = list(members)
        shared = [
            v.name
            for v in chosen[0].spec.variables
            if v.role == "command"
            and all(v.name in {w.name for w in m.spec.variables} for m in chosen)
        ]
        cancel = rng.random() < env.cancel or not shared
        play = None if cancel else rng.choice(shared)
        for member in chosen:
            for var in member.spec.variables:
                if var.role == "command":
                    out[qualify(member.vehicle, var.name)] = int(var.name == play)
    for member in members:
        for var in member.spec.variables:
            name = qualify(member.vehicle, var.name)
            if var.role == "health":
                if out[name] and rng.random() < env.fail:
                    out[name] = 0
                elif not out[name] and rng.random() < env.recover:
                    out[name] = 1
            elif var.role == "mission" and rng.random() < env.flip:
                out[name] = 1 - out[name]
    return out


@dataclass(frozen=True, slots=True)
class ConstraintCheck:
    """A team constraint checked on a run with the explicit evaluator: the steps whose
    transition (or, at step 0, initial state) breaks one of its safety or initial
    formulas (``violations``), and for each of its liveness formulas the number of steps
    that satisfy it (``goals``, a goal met at no step of a long run is suspicious)."""

    constraint: TeamConstraint
    violations: tuple[int, ...]
    goals: tuple[int, ...] = ()

    @property
    def held(self) -> bool:
        return not self.violations


def check_run(
    run: TeamRun, constraints: Sequence[TeamConstraint] | None = None
) -> tuple[ConstraintCheck, ...]:
    """Every team constraint of the run's product (or ``constraints``, which may be
    constraints the run's controller was not made for: the same vehicles' names are
    all they need), checked on every step of the run (:mod:`playcall.spec.evaluate`,
    independent of the BDDs)."""
    from playcall.spec.evaluate import evaluate, holds_safety
    from playcall.team.compile import compile_constraint

    enums = EnumTable(run.product.spec)
    out: list[ConstraintCheck] = []
    values = [dict(s.values) for s in run.steps]
    chosen = run.product.constraints if constraints is None else tuple(constraints)
    for constraint in chosen:
        broken: set[int] = set()
        goals: list[int] = []
        for part, item in compile_constraint(constraint).formulas:
            if part.endswith("_init"):
                if values and not evaluate(item.formula, values[0], None, enums):
                    broken.add(0)
            elif part.endswith("_safety"):
                for t in range(1, len(values)):
                    if not holds_safety(item.formula, values[t - 1], values[t], enums):
                        broken.add(t)
            else:
                goals.append(sum(evaluate(item.formula, v, None, enums) for v in values))
        out.append(ConstraintCheck(constraint, tuple(sorted(broken)), tuple(goals)))
    return tuple(out)
