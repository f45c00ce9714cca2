"""Step a controller by hand and ask why: the library behind ``playcall step``.

A :class:`Stepper` runs a :class:`~playcall.controller.symbolic.SymbolicController` with
the executor ``simulate`` uses (:func:`~playcall.runtime.symbolic.make_executor`), one
reaction step at a time, between the operator's calls and the world's sensor changes:

* :meth:`Stepper.call` and :meth:`Stepper.set` change the *pending* inputs, those the
  environment gives at the next step (a call replaces the play; ``set`` turns a sensor or
  a play's command on or off, as in scenario files);
* :meth:`Stepper.next` takes one step with them and :meth:`Stepper.back` undoes it;
* :meth:`Stepper.why` explains the goal and the next move: which liveness goal the
  controller pursues (with the provenance of its formula: the play, contingency or user
  formula and the template that produced it), the state's ring toward it (the distance of
  the strategy's ranking argument), and, for every output of the move the controller will
  make for the pending inputs, whether the spec's safety formulas allow each other value
  from here, naming the formulas that rule it out;
* :meth:`Stepper.options` lists every move that keeps the vehicle in its winning region
  (ρs ∧ W' from this state and inputs), marking the moves of the permissive strategy for
  the current goal and the controller's choice;
* :meth:`Stepper.scenario_events` gives the session's calls and sets as the events of a
  scenario file (docs/runtime.md) that ``playcall simulate`` replays to the same steps
  (:mod:`playcall.sim.stepsession` writes it).

Steps are numbered as in ``simulate``: the initial state, then steps 0, 1, …; a call or
set made before step t is the scenario event ``at: t``. All the analysis is on BDDs: the
spec's formulas encoded in the controller's own manager, so a formula named in an answer
is a formula of the spec, with its provenance.

Why one module of this size: stepping by hand (call, set, next, back, why, options) is
one state machine over one executor, and its explanations need the executor's internals.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal, TypeAlias

from playcall.controller.model import StateView, view_valuation
from playcall.controller.symbolic import SymbolicController
from playcall.errors import PlaycallError
from playcall.ltl.printers import to_ascii
from playcall.runtime.executor import Executor, RuntimeEvent, StepResult
from playcall.runtime.symbolic import make_executor
from playcall.spec.model import Part, SpecFormula, Variable
from playcall.spec.render import full_formula
from playcall.symbolic.backend import Node
from playcall.symbolic.context import SymbolicContext
from playcall.symbolic.game import Conjunct, SymbolicGame, build_game

__all__ = [
    "Change",
    "FormulaRef",
    "GoalInfo",
    "Move",
    "Options",
    "OutputReason",
    "SessionEvent",
    "Snapshot",
    "Stepper",
    "StepperError",
    "ValueReason",
    "Why",
]

MAX_VALUES = 64
"""Values of one output examined by :meth:`Stepper.why` (a region enumeration is far
smaller; an imported integer may be wider)."""

MAX_OPTIONS = 256
"""Moves listed by :meth:`Stepper.options` (the count is always exact)."""

MAX_STEPS = 100_000
"""Steps a session may take (the bound of a scenario file)."""


class StepperError(PlaycallError):
    """A command the session cannot carry out: an unknown play or sensor, nothing to
    undo, nothing to save. ``fix`` says what to do instead; ``code`` is stable."""

    def __init__(self, message: str, fix: str = "", code: str = "step-invalid") -> None:
        super().__init__(message)
        self.message = message
        self.fix = fix
        self.code = code


# --- values ------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Change:
    """One change of the pending inputs: a ``call`` of a play (``name`` ``None``: cancel
    the play) or a ``set`` of a sensor or a play's command to ``value``."""

    kind: Literal["call", "set"]
    name: str | None
    value: bool = True

    def describe(self) -> str:
        if self.kind == "call":
            return f"call {self.name or 'none'}"
        return f"set {self.name} {'true' if self.value else 'false'}"


@dataclass(frozen=True, slots=True)
class SessionEvent:
    """The net change of the inputs before step ``at``, as a scenario event: a call
    (``has_call``; ``call`` ``None`` cancels the play), then inputs set to values."""

    at: int
    call: str | None
    has_call: bool
    set: tuple[tuple[str, bool], ...]


@dataclass(frozen=True, slots=True)
class FormulaRef:
    """A formula of the spec as the answer names it: its label, the formula in the
    formula syntax (with its temporal operator, ``G (...)``, ``G F (...)``) and the
    provenance of every source that produced it (``play SearchForest (4) @ file:44:3``)."""

    label: str
    part: str
    formula: str
    provenance: tuple[str, ...]

    def describe(self) -> str:
        return "; ".join(self.provenance) or self.label


@dataclass(frozen=True, slots=True)
class GoalInfo:
    """The system goal ``index`` (0-based, of ``count``) of the controller's counter.

    ``distance`` is the state's ring toward it: the least r with the state in the
    strategy's ring Y^{r+1} (``rings`` of them): 0 when the goal holds, or while the
    environment keeps it out of reach by holding one of its own goals false; every move of
    the strategy lowers the ring, or keeps it only while an environment goal is false.
    ``None`` outside the winning region. ``holds``: whether the goal holds in the state
    (``None`` for a goal over next values, which a step satisfies)."""

    index: int
    count: int
    label: str
    formula: FormulaRef
    holds: bool | None
    distance: int | None
    rings: int


@dataclass(frozen=True, slots=True)
class Snapshot:
    """Where the session is: the last step taken (``step`` ``None``: the initial state),
    the vehicle's state in the playbook's terms, the controller's state and goal (``None``
    in fallback), the events of that step, and the pending changes and inputs for the
    next step."""

    step: int | None
    steps: int
    view: StateView
    values: tuple[tuple[str, int], ...]
    state: int | None
    goal: GoalInfo | None
    events: tuple[RuntimeEvent, ...]
    pending: tuple[Change, ...]
    next_plays: tuple[str, ...]
    next_sensors: tuple[tuple[str, bool], ...]

    @property
    def next_step(self) -> int:
        """The number of the step :meth:`Stepper.next` takes next."""
        return self.steps


ValueStatus: TypeAlias = Literal["chosen", "strategy", "safe", "losing", "forbidden"]


@dataclass(frozen=True, slots=True)
class ValueReason:
    """One value of an output for the next move, and what the spec says about it:

    * ``chosen``: the controller's move takes it;
    * ``strategy``: some move of the permissive strategy for the current goal takes it (an
      equally correct choice that the documented preferences passed over);
    * ``safe``: the safety formulas allow it and some such move stays in the winning
      region, but no move of the strategy for the current goal takes it;
    * ``losing``: the safety formulas allow it, but every such move leaves the winning
      region (from there the guarantees could not be kept against every environment);
    * ``forbidden``: no move with it satisfies the safety formulas from this state and
      inputs; ``blockers`` are the formulas that rule it out (those without which it
      would be allowed; when no single one is decisive, those that alone exclude it, or
      else every formula it would break).

    ``distance``: the lowest ring that a winning move with this value reaches toward the
    goal the controller pursues after its move (``Why.after``: the goal its preferences
    head for); ``None`` when there is none, or no goal."""

    value: str
    status: ValueStatus
    distance: int | None = None
    blockers: tuple[FormulaRef, ...] = ()


@dataclass(frozen=True, slots=True)
class OutputReason:
    """An output of the next move: its chosen value, whether the safety formulas force it
    (every other value ``forbidden``), and every other value with its reason."""

    name: str
    role: str
    chosen: str
    forced: bool
    alternatives: tuple[ValueReason, ...]
    unexamined: int = 0  # values past MAX_VALUES


@dataclass(frozen=True, slots=True)
class Move:
    """A next move (the outputs) in the playbook's terms: ``values`` the output values
    (spec order); ``chosen``: the controller's move; ``strategy``: a move of the
    permissive strategy for the current goal; ``distance``: the ring the move reaches
    toward the goal the controller pursues after its own move (``after``)."""

    region: str | None
    behaviors: tuple[str, ...]
    other: tuple[tuple[str, int], ...]
    values: tuple[tuple[str, int], ...]
    chosen: bool
    strategy: bool
    distance: int | None


@dataclass(frozen=True, slots=True)
class Options:
    """Every move that keeps the vehicle in its winning region from the current state for
    the pending inputs: the outputs that satisfy every system safety formula and whose
    next state is in W (at most :data:`MAX_OPTIONS` listed, ``total`` counted), the
    controller's move first. ``goal``: the goal pursued now; ``after``: the goal pursued
    after the controller's move (the moves' distances are toward it); ``violations``:
    assumptions the pending inputs break (then the strategy has no move and the executor
    falls back)."""

    step: int
    goal: GoalInfo | None
    after: GoalInfo | None
    moves: tuple[Move, ...]
    total: int
    violations: tuple[FormulaRef, ...]

    @property
    def chosen(self) -> Move | None:
        return next((m for m in self.moves if m.chosen), None)


@dataclass(frozen=True, slots=True)
class Why:
    """The answer of :meth:`Stepper.why` for step ``step`` (the next step).

    ``goal``: the goal the controller pursues now (``None`` in fallback); ``move``: the
    controller's next move for the pending inputs (``events`` of that step when it falls
    back); ``after``: the goal it pursues after the move, with the next state's ring;
    ``outputs``: per output, what forces or forbids each value; ``violations``: the
    assumptions the pending inputs break."""

    step: int
    goal: GoalInfo | None
    next_plays: tuple[str, ...]
    next_sensors: tuple[tuple[str, bool], ...]
    move: Move
    move_events: tuple[RuntimeEvent, ...]
    after: GoalInfo | None
    outputs: tuple[OutputReason, ...]
    violations: tuple[FormulaRef, ...]


@dataclass(frozen=True, slots=True, eq=False)
class _Ahead:
    values: dict[str, int]
    goal: GoalInfo | None
    at: Node
    x_next: Node
    peek: StepResult
    chosen: dict[str, int]
    safety: tuple[tuple[Conjunct, Node], ...]
    safe: Node
    winning: Node
    strategy: Node
    after: GoalInfo | None
    focus: int | None


@dataclass(frozen=True, slots=True)
class _Taken:
    before: Executor
    world: tuple[tuple[str, int], ...]
    changes: tuple[Change, ...]
    result: StepResult


# --- the stepper -------------------------------------------------------------------------


class Stepper:
    """A session of steps taken by hand over one controller (see the module docstring).

    It starts where ``simulate`` starts (the controller's initial state for the default
    initial inputs: for a playbook no play, mission sensors false, health sensors true),
    so that a saved session replays to the same steps."""

    def __init__(self, controller: SymbolicController) -> None:
        self.controller = controller
        self.spec = controller.spec
        self.ctx = controller.context
        self._executor = make_executor(controller)
        self._initial = self._executor.reset()
        base = self._executor.default_initial_inputs()
        self._world: dict[str, int] = {k: int(v) for k, v in base.items()}
        self._start = dict(self._world)
        self._pending: list[Change] = []
        self._taken: list[_Taken] = []
        self._inputs = tuple(v.name for v in self.spec.inputs)
        self._outputs = tuple(v.name for v in self.spec.outputs)

    # --- names -----------------------------------------------------------------------

    @cached_property
    def plays(self) -> tuple[str, ...]:
        """The plays the operator may call (the command inputs)."""
        return tuple(v.name for v in self.spec.inputs if v.role == "command")

    @cached_property
    def sensors(self) -> tuple[str, ...]:
        """The sensors ``set`` names (mission and health sensors; for an imported spec
        without roles, every boolean input that is not a play)."""
        named = tuple(v.name for v in self.spec.inputs if v.role in ("mission", "health"))
        if named:
            return named
        return tuple(
            v.name for v in self.spec.inputs if v.kind == "bool" and v.name not in self.plays
        )

    @property
    def steps(self) -> int:
        """The steps taken (the number of the next step)."""
        return len(self._taken)

    @property
    def history(self) -> tuple[StepResult, ...]:
        """The executor's result of every step taken, in order."""
        return tuple(t.result for t in self._taken)

    @property
    def initial(self) -> StepResult:
        return self._initial

    # --- commands -----------------------------------------------------------------------

    def snapshot(self) -> Snapshot:
        """The session's current position."""
        result = self._taken[-1].result if self._taken else self._initial
        values = dict(result.values)
        pending_plays = tuple(p for p in self.plays if self._world.get(p))
        pending_sensors = tuple((s, bool(self._world[s])) for s in self.sensors)
        return Snapshot(
            step=result.step - 1 if self._taken else None,
            steps=self.steps,
            view=view_valuation(self.spec, values),
            values=tuple((v.name, values[v.name]) for v in self.spec.variables),
            state=result.state,
            goal=self._goal_info(values, result.goal) if result.goal is not None else None,
            events=result.events,
            pending=tuple(self._pending),
            next_plays=pending_plays,
            next_sensors=pending_sensors,
        )

    def call(self, play: str | None) -> Snapshot:
        """Call ``play`` at the next step (it replaces the current play); ``None`` cancels
        the play."""
        if play is not None and play not in self.plays:
            raise StepperError(
                f"unknown play {play!r}",
                f"plays are: {', '.join(self.plays) or 'none'}; `call none` cancels the play"
                + _did_you_mean(play, self.plays),
                "step-unknown-play",
            )
        for name in self.plays:
            self._world[name] = 0
        if play is not None:
            self._world[play] = 1
        self._pending.append(Change("call", play))
        return self.snapshot()

    def check_settable(self, name: str) -> None:
        """Raise :class:`StepperError` unless ``set`` accepts ``name`` (a sensor or a
        play)."""
        settable = (*self.sensors, *self.plays)
        if name not in settable:
            raise StepperError(
                f"unknown sensor {name!r}",
                f"sensors are: {', '.join(self.sensors) or 'none'}"
                + (f"; plays are: {', '.join(self.plays)}" if self.plays else "")
                + _did_you_mean(name, settable),
                "step-unknown-sensor",
            )

    def set(self, name: str, value: bool) -> Snapshot:
        """Turn sensor ``name`` (or a play's command) on or off at the next step."""
        self.check_settable(name)
        self._world[name] = int(bool(value))
        self._pending.append(Change("set", name, bool(value)))
        return self.snapshot()

    def next(self) -> Snapshot:
        """Take one reaction step with the pending inputs."""
        if self.steps >= MAX_STEPS:
            raise StepperError(
                f"a session takes at most {MAX_STEPS} steps",
                "save the scenario and start a new session",
                "step-limit",
            )
        before = self._executor.fork()
        result = self._executor.step(dict(self._world))
        world = tuple((n, self._world[n]) for n in self._inputs)
        self._taken.append(_Taken(before, world, tuple(self._pending), result))
        self._pending = []
        return self.snapshot()

    def back(self) -> Snapshot:
        """Undo the last step: the session is back just before it, with the calls and
        sets made before it pending again (those made after it are dropped)."""
        if not self._taken:
            raise StepperError(
                "nothing to undo: no step has been taken",
                "take a step with `next` first",
                "step-nothing-to-undo",
            )
        taken = self._taken.pop()
        self._executor = taken.before
        self._world = dict(taken.world)
        self._pending = list(taken.changes)
        return self.snapshot()

    # --- looking ahead ----------------------------------------------------------------

    def _peek(self) -> StepResult:
        """The step :meth:`next` would take, without taking it."""
        return self._executor.fork().step(dict(self._world))

    @cached_property
    def _game(self) -> SymbolicGame:
        """The spec's formulas as BDDs in the controller's manager (with provenance)."""
        return build_game(self.spec, context=self.ctx)

    def _cubes(self, values: Mapping[str, int]) -> tuple[Node, Node]:
        """(current state ∧ next inputs, next inputs) as cubes."""
        ctx = self.ctx
        nxt = ctx.minterm({n: self._world[n] for n in self._inputs}, next=True)
        return ctx.minterm({n: int(values[n]) for n in self.spec_names}) & nxt, nxt

    @cached_property
    def spec_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.spec.variables)

    def _ring(self, goal: int, values: Mapping[str, int]) -> int | None:
        cube = self.ctx.minterm({n: int(values[n]) for n in self.spec_names})
        for r, ring in enumerate(self.controller.rings[goal]):
            if self.ctx.holds(ring, cube):
                return r
        return None

    def _ring_of_moves(self, goal: int | None, moves: Node, x_next: Node) -> int | None:
        """The lowest ring (toward ``goal``) that some of ``moves`` (over next outputs)
        reaches with the next inputs ``x_next`` (a cube)."""
        if goal is None or moves == self.ctx.false:
            return None
        moves = moves & x_next
        for r, ring in enumerate(self.controller.chooser.rings_next(goal)):
            if moves & ring != self.ctx.false:
                return r
        return None

    def _goal_info(self, values: Mapping[str, int], goal: int) -> GoalInfo:
        controller = self.controller
        liveness = self.spec.sys_liveness
        if goal < len(liveness):
            formula = _ref(liveness[goal].label, "sys_liveness", liveness[goal])
        else:
            formula = FormulaRef("true", "sys_liveness", "G F true", ("no liveness goal",))
        holds: bool | None = None
        if not controller.goal_has_next[goal]:
            cube = self.ctx.minterm({n: int(values[n]) for n in self.spec_names})
            holds = self.ctx.holds(controller.goals[goal], cube)
        return GoalInfo(
            index=goal,
            count=controller.goal_count,
            label=formula.label,
            formula=formula,
            holds=holds,
            distance=self._ring(goal, values),
            rings=len(controller.rings[goal]),
        )

    def _violations(self, at: Node) -> tuple[FormulaRef, ...]:
        """The environment safety formulas the pending inputs break from this state."""
        ctx = self.ctx
        broken = [c for c in self._game.env_safety if ctx.restrict(c.node, at) == ctx.false]
        return tuple(_conjunct_ref(c) for c in broken)

    def _move(
        self,
        outputs: Mapping[str, int],
        *,
        chosen: bool,
        strategy: bool,
        distance: int | None,
    ) -> Move:
        values = {**self._world, **{n: int(outputs[n]) for n in self._outputs}}
        view = view_valuation(self.spec, values)
        return Move(
            region=view.region,
            behaviors=view.behaviors,
            other=tuple((n, v) for n, v in view.other if n in self._outputs),
            values=tuple((n, values[n]) for n in self._outputs),
            chosen=chosen,
            strategy=strategy,
            distance=distance,
        )

    def _current(self) -> StepResult:
        return self._taken[-1].result if self._taken else self._initial

    def _ahead(self) -> _Ahead:
        """What the next move is judged against: the current state and goal, the step
        the executor would take, and the BDDs of the moves from here for the pending
        inputs."""
        ctx = self.ctx
        current = self._current()
        values = {n: int(current.values[n]) for n in self.spec_names}
        goal = current.goal if current.state is not None else None
        at, x_next = self._cubes(values)
        peek = self._peek()
        chosen = {n: int(peek.values[n]) for n in self._outputs}
        safety = tuple((c, ctx.restrict(c.node, at)) for c in self._game.sys_safety)
        safe = ctx.conj(node for _, node in safety)
        winning = safe & ctx.restrict(self.controller.chooser.winning_next(), x_next)
        strategy = ctx.restrict(self.controller.moves[goal], at) if goal is not None else ctx.false
        after = None
        if peek.state is not None and peek.goal is not None:
            nxt = {n: int(peek.values[n]) for n in self.spec_names}
            after = self._goal_info(nxt, peek.goal)
        return _Ahead(
            values=values,
            goal=self._goal_info(values, goal) if goal is not None else None,
            at=at,
            x_next=x_next,
            peek=peek,
            chosen=chosen,
            safety=safety,
            safe=safe,
            winning=winning,
            strategy=strategy,
            after=after,
            focus=after.index if after is not None else goal,
        )

    def _judged(self, ahead: _Ahead, outputs: Mapping[str, int], *, chosen: bool) -> Move:
        cube = self.ctx.minterm(outputs, next=True)
        return self._move(
            outputs,
            chosen=chosen,
            strategy=ahead.strategy & cube != self.ctx.false,
            distance=self._ring_of_moves(ahead.focus, ahead.winning & cube, ahead.x_next),
        )

    def why(self) -> Why:
        """Why the controller pursues its goal and makes its next move (see the module
        docstring and :class:`ValueReason`). Distances of moves are rings toward the
        goal the controller pursues after its move (``Why.after``): the goal its
        preferences head for."""
        ctx = self.ctx
        ahead = self._ahead()
        chosen = ahead.chosen
        reasons: list[OutputReason] = []
        for var in self.spec.outputs:
            domain = range(var.low, var.high + 1)
            examined = [k for k in domain[:MAX_VALUES] if k != chosen[var.name]]
            alternatives = tuple(
                self._value_reason(ahead, var, k, ctx.value_cube(var.name, k, next=True))
                for k in examined
            )
            reasons.append(
                OutputReason(
                    name=var.name,
                    role=var.role,
                    chosen=_value_name(var, chosen[var.name]),
                    forced=all(a.status == "forbidden" for a in alternatives),
                    alternatives=alternatives,
                    unexamined=max(0, len(domain) - MAX_VALUES),
                )
            )
        return Why(
            step=self.steps,
            goal=ahead.goal,
            next_plays=tuple(p for p in self.plays if self._world.get(p)),
            next_sensors=tuple((s, bool(self._world[s])) for s in self.sensors),
            move=self._judged(ahead, chosen, chosen=True),
            move_events=ahead.peek.events,
            after=ahead.after,
            outputs=tuple(reasons),
            violations=self._violations(ahead.at),
        )

    def _value_reason(self, ahead: _Ahead, var: Variable, k: int, target: Node) -> ValueReason:
        ctx = self.ctx
        name = _value_name(var, k)
        if target & ahead.safe == ctx.false:
            return ValueReason(name, "forbidden", None, _blockers(ctx, ahead.safety, target))
        if target & ahead.winning == ctx.false:
            return ValueReason(name, "losing")
        distance = self._ring_of_moves(ahead.focus, target & ahead.winning, ahead.x_next)
        if target & ahead.strategy != ctx.false:
            return ValueReason(name, "strategy", distance)
        return ValueReason(name, "safe", distance)

    def options(self) -> Options:
        """Every move that keeps the vehicle in its winning region from here for the
        pending inputs, the controller's move first, then in the order of the output
        values (see :class:`Options`)."""
        ctx = self.ctx
        ahead = self._ahead()
        chosen = ahead.chosen
        total = ctx.count(ahead.winning, self._outputs, next=True)
        # the controller's move is one of them unless the step falls back
        listed = (
            ahead.peek.state is not None
            and ahead.winning & ctx.minterm(chosen, next=True) != ctx.false
        )
        moves = [self._judged(ahead, chosen, chosen=True)] if listed else []
        for outputs in ctx.iter_valuations(ahead.winning, self._outputs, next=True):
            if len(moves) >= MAX_OPTIONS:
                break
            if not (listed and outputs == chosen):
                moves.append(self._judged(ahead, outputs, chosen=False))
        return Options(
            step=self.steps,
            goal=ahead.goal,
            after=ahead.after,
            moves=tuple(moves),
            total=total,
            violations=self._violations(ahead.at),
        )

    # --- the scenario -------------------------------------------------------------------

    def scenario_events(self) -> tuple[SessionEvent, ...]:
        """The changes of the steps taken as scenario events, one per step at most: the
        last call made before the step, then every input whose value it leaves different
        from the step's inputs. Changes pending after the last step are not among them
        (no step answers them). A scenario with these events (and ``steps`` =
        :attr:`steps`) replays to the same steps: ``simulate`` starts from the same
        initial inputs and applies an event's call before its sets."""
        out: list[SessionEvent] = []
        before = dict(self._start)
        for t, taken in enumerate(self._taken):
            after = dict(taken.world)
            calls = [c for c in taken.changes if c.kind == "call"]
            world = dict(before)
            if calls:
                for name in self.plays:
                    world[name] = 0
                if calls[-1].name is not None:
                    world[calls[-1].name] = 1
            sets = tuple((n, bool(after[n])) for n in self._inputs if world[n] != after[n])
            if calls or sets:
                out.append(SessionEvent(t, calls[-1].name if calls else None, bool(calls), sets))
            before = after
        return tuple(out)


# --- helpers -----------------------------------------------------------------------------


def _did_you_mean(name: str, names: Sequence[str]) -> str:
    import difflib

    close = difflib.get_close_matches(name, list(names), n=1)
    if not close:
        lowered = {n.lower(): n for n in names}
        if name.lower() in lowered:
            close = [lowered[name.lower()]]
    return f" (did you mean {close[0]}?)" if close else ""


def _value_name(var: Variable, k: int) -> str:
    if var.kind == "enum":
        return var.values[k]
    if var.kind == "bool":
        if var.role == "behavior":
            return "on" if k else "off"
        return "true" if k else "false"
    return str(k)


def _ref(label: str, part: Part, item: SpecFormula) -> FormulaRef:
    return FormulaRef(
        label=label or part,
        part=part,
        formula=to_ascii(full_formula(part, item.formula)),
        provenance=tuple(p.describe() for p in item.provenance),
    )


def _conjunct_ref(c: Conjunct) -> FormulaRef:
    if c.source is None:
        what = f"the domain of {c.variable}" if c.variable else c.label
        return FormulaRef(c.label, c.part, "", (what,))
    return _ref(c.label, c.part, c.source)


def _blockers(
    ctx: SymbolicContext, safety: tuple[tuple[Conjunct, Node], ...], target: Node
) -> tuple[FormulaRef, ...]:
    """The safety formulas that rule ``target`` out (see :class:`ValueReason`)."""
    nodes = [node for _, node in safety]
    decisive = [
        i
        for i in range(len(nodes))
        if target & ctx.conj(n for k, n in enumerate(nodes) if k != i) != ctx.false
    ]
    if not decisive:
        decisive = [i for i, n in enumerate(nodes) if target & n == ctx.false]
    if not decisive:
        decisive = [i for i, n in enumerate(nodes) if target & ~n != ctx.false]
    refs: dict[str, FormulaRef] = {}
    for i in decisive:
        ref = _conjunct_ref(safety[i][0])
        refs.setdefault(ref.label, ref)
    return tuple(refs.values())
