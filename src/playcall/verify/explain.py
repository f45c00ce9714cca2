"""Why a playbook is unrealizable, in the playbook's own words.

Three answers (``playcall explain``):

1. **A minimal unrealizable core.** The elements of a specification are the playbook's
   parts that produced its formulas, read off their provenance: each play (its
   behavior rules and its liveness goal), each contingency, each user assumption and
   guarantee, each sensor shorthand, each region's map constraint, the one-play-at-a-time
   assumption (5), and the initial conditions (6) of the environment and of the vehicle.
   Removing an element removes exactly its formulas (from a merged biconditional only
   its own disjunct). Starting from all elements, elements are removed one at a time as
   long as the rest stays unrealizable (the linear variant of delta debugging, Zeller and
   Hildebrandt 2002), and the result is checked to be 1-minimal: removing any one of its
   elements makes the specification realizable.
2. **A counter-play**: the environment's counter-strategy (Könighofer, Hofferek and
   Bloem 2009), computed on the whole specification, played against a vehicle that
   tries, as a short run in playbook terms: every step keeps the map and every safety
   formula, the environment keeps every assumption, and each step is marked with the
   core's elements that keep the vehicle from the goal the environment blocks.
3. **Suggestions** for recognised patterns, each with a concrete change to the playbook.

Why one module of this size: the core, the counter-play and the suggestions are computed
from one unrealizable game and share its encoding.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from playcall.controller.model import StateView, view_valuation
from playcall.errors import SourceLocation
from playcall.ltl.ast import Iff, Or, Var, atoms, disj
from playcall.playbook.model import Playbook
from playcall.spec.model import GR1Spec, Provenance, SpecFormula
from playcall.synthesis import SolverOptions, counterstrategy, play_counterstrategy, solve

ElementKey = tuple[str, str]


@dataclass(frozen=True, slots=True)
class Element:
    """One removable part of a playbook (or of an imported spec)."""

    kind: str  # play, contingency, assumption, guarantee, sensor, map, mutex, initial, team, ...
    name: str
    description: str
    location: SourceLocation | None = None

    @property
    def key(self) -> ElementKey:
        return (self.kind, self.name)

    def render(self) -> str:
        where = f" ({self.location})" if self.location is not None and self.location.line else ""
        return f"{self.description}{where}"


@dataclass(frozen=True, slots=True)
class Suggestion:
    message: str
    fix: str
    location: SourceLocation | None = None
    code: str = ""


@dataclass(frozen=True, slots=True)
class CounterPlayStep:
    step: int
    view: StateView
    note: str = ""
    # the core's elements whose formulas keep the vehicle's next move from the goal the
    # environment blocks (at a deadlock: from any move)
    core: tuple[Element, ...] = ()
    values: tuple[tuple[str, int], ...] = ()  # the full valuation, spec order


@dataclass(frozen=True, slots=True)
class CounterPlay:
    """A play of the whole playbook won by the environment: every step keeps the map and
    every safety formula, and the environment's moves keep every assumption."""

    reason: str  # initial, deadlock, liveness, ...
    steps: tuple[CounterPlayStep, ...]
    loop_start: int | None
    blocked_goal: str  # the system goal the environment keeps from happening
    summary: str
    blocked_in_core: bool = False  # the blocked goal is one of the core's
    initial_core: tuple[Element, ...] = ()  # reason "initial": the core's blocking parts
    initial_inputs: tuple[tuple[str, int], ...] = ()
    final_inputs: tuple[tuple[str, int], ...] | None = None  # reason "deadlock"
    blocked_label: str = ""  # the label of the blocked goal's formula (its SpecFormula)


@dataclass(frozen=True)
class Explanation:
    realizable: bool
    spec: GR1Spec
    elements: tuple[Element, ...]
    core: tuple[Element, ...] = ()
    minimal: bool = False
    counterplay: CounterPlay | None = None
    suggestions: tuple[Suggestion, ...] = ()
    checks: int = 0  # realizability checks made
    core_spec: GR1Spec | None = field(default=None)
    # realizable only vacuously: why, with a core (playcall.verify.vacuity.Vacuity)
    vacuity: Any = None

    def to_json(self) -> dict[str, Any]:
        def loc(location: SourceLocation | None) -> dict[str, Any] | None:
            return None if location is None else location.to_json()

        def view(v: StateView) -> dict[str, Any]:
            return {
                "play": v.play,
                "sensors": dict(v.sensors),
                "region": v.region,
                "behaviors": list(v.behaviors),
            }

        out: dict[str, Any] = {
            "realizable": self.realizable,
            "name": self.spec.name,
            "core": [
                {
                    "kind": e.kind,
                    "name": e.name,
                    "description": e.description,
                    "location": loc(e.location),
                }
                for e in self.core
            ],
            "minimal": self.minimal,
            "checks": self.checks,
            "suggestions": [
                {"code": s.code, "message": s.message, "fix": s.fix, "location": loc(s.location)}
                for s in self.suggestions
            ],
        }
        if self.vacuity is not None:
            out["vacuity"] = self.vacuity.to_json()
        if self.counterplay is not None:
            cp = self.counterplay
            out["counterplay"] = {
                "reason": cp.reason,
                "blocked_goal": cp.blocked_goal,
                "blocked_in_core": cp.blocked_in_core,
                "loop_start": cp.loop_start,
                "summary": cp.summary,
                "initial_core": [{"kind": e.kind, "name": e.name} for e in cp.initial_core],
                "steps": [
                    {
                        "step": s.step,
                        **view(s.view),
                        "note": s.note,
                        "core": [{"kind": e.kind, "name": e.name} for e in s.core],
                    }
                    for s in cp.steps
                ],
            }
        return out


# --- elements ----------------------------------------------------------------------------


def _element(prov: Provenance, label: str) -> Element | None:
    """The element a formula's provenance entry belongs to (None: always kept)."""
    kind = prov.kind
    if kind == "map":
        if prov.name == "regions":
            return None  # exactly-one region: implied by the encoding
        return Element("map", prov.name, f"map: {prov.detail or prov.name}", prov.location)
    if kind == "initial":
        who = "env" if label.startswith("init:env") else "sys"
        text = (
            "initial condition (6) of the environment"
            if who == "env"
            else f"initial condition (6) of the vehicle (no behavior, in {prov.name})"
        )
        return Element("initial", who, text, prov.location)
    if kind == "mutex":
        return Element("mutex", "(5)", "assumption (5): one play is called at a time", None)
    if kind == "play":
        return Element("play", prov.name, f"play {prov.name}", prov.location)
    if kind == "contingency":
        return Element("contingency", prov.name, f"contingency {prov.name}", prov.location)
    if kind in ("assumption", "guarantee"):
        return Element(kind, prov.name, f"{kind} {prov.name}: {prov.detail}", prov.location)
    if kind == "team":  # a fleet's team constraint (playcall.team), all its formulas
        text = f"team constraint {prov.name}: {prov.detail}"
        return Element("team", prov.name, text, prov.location)
    if kind == "sensor":
        field_name = label.rsplit(":", 1)[-1]
        return Element(
            "sensor",
            f"{prov.name}.{field_name}",
            f"sensor {prov.name}: {prov.detail}",
            prov.location,
        )
    return Element("formula", label, f"formula {label}", prov.location)


def spec_elements(spec: GR1Spec) -> tuple[Element, ...]:
    seen: dict[ElementKey, Element] = {}
    for _part, items in spec.parts():
        for item in items:
            provs = item.provenance or (Provenance("formula", item.label),)
            for prov in provs:
                element = _element(prov, item.label)
                if element is not None and element.key not in seen:
                    seen[element.key] = element
    return tuple(seen.values())


def _keys(item: SpecFormula) -> list[ElementKey | None]:
    provs = item.provenance or (Provenance("formula", item.label),)
    out: list[ElementKey | None] = []
    for prov in provs:
        element = _element(prov, item.label)
        out.append(element.key if element is not None else None)
    return out


def restrict(spec: GR1Spec, keep: set[ElementKey]) -> GR1Spec:
    """The specification with only the formulas of the kept elements."""
    parts: dict[str, tuple[SpecFormula, ...]] = {}
    for part, items in spec.parts():
        kept: list[SpecFormula] = []
        for item in items:
            keys = _keys(item)
            formula = item.formula
            merged = (
                item.label.startswith("behavior:")
                and isinstance(formula, Iff)
                and isinstance(formula.left, Var)
                and len(keys) > 1
            )
            if merged:
                assert isinstance(formula, Iff)
                disjuncts = (
                    formula.right.args if isinstance(formula.right, Or) else (formula.right,)
                )
                if len(disjuncts) == len(keys):
                    chosen = [
                        (d, p)
                        for d, p, k in zip(disjuncts, item.provenance, keys, strict=True)
                        if k is None or k in keep
                    ]
                    if chosen:
                        body = Iff(formula.left, disj(d for d, _ in chosen))
                        kept.append(SpecFormula(body, tuple(p for _, p in chosen), item.label))
                    continue
            if all(k is None or k in keep for k in keys):
                kept.append(item)
        parts[part] = tuple(kept)
    return replace(spec, **parts)  # type: ignore[arg-type]


# --- the core ----------------------------------------------------------------------------


class _Oracle:
    def __init__(self, spec: GR1Spec, semantics: str) -> None:
        self.spec = spec
        self.semantics = semantics
        self.calls = 0
        self.cache: dict[frozenset[ElementKey], bool] = {}
        self.options = SolverOptions(realizability_only=True)

    def realizable(self, keep: Iterable[ElementKey]) -> bool:
        key = frozenset(keep)
        if key not in self.cache:
            self.calls += 1
            solution = solve(
                restrict(self.spec, set(key)),
                semantics=self.semantics,  # type: ignore[arg-type]
                options=self.options,
            )
            self.cache[key] = solution.realizable
        return self.cache[key]


# Elements are tried for removal in this order: environment parts first (removing them
# never helps the vehicle, so they leave the core early), then plays, contingencies and
# guarantees, and last the map and the initial conditions, so that a core tells its story
# from the vehicle's real start on the real map whenever that is possible.
_REMOVAL_ORDER = (
    "assumption",
    "sensor",
    "mutex",
    "formula",
    "play",
    "contingency",
    "guarantee",
    "team",
    "map",
    "initial",
)


def minimal_core(
    spec: GR1Spec, semantics: str = "slugs", *, budget_seconds: float | None = None
) -> tuple[tuple[Element, ...], bool, int]:
    """A 1-minimal unrealizable subset of the spec's elements.

    Returns (core, verified_minimal, realizability checks made). With ``budget_seconds``
    the shrinking stops once the budget is spent: the core is then an unrealizable subset
    that may not be minimal (``verified_minimal`` is False)."""
    import time

    deadline = None if budget_seconds is None else time.perf_counter() + budget_seconds
    oracle = _Oracle(spec, semantics)
    elements = list(spec_elements(spec))
    if oracle.realizable(e.key for e in elements):
        return (), False, oracle.calls
    order = sorted(
        elements,
        key=lambda e: _REMOVAL_ORDER.index(e.kind) if e.kind in _REMOVAL_ORDER else 0,
    )
    core = [e.key for e in order]
    changed = True
    by_key = {e.key: e for e in elements}
    while changed:
        changed = False
        for key in list(core):
            if deadline is not None and time.perf_counter() > deadline:
                chosen = [by_key[k] for k in (e.key for e in elements) if k in core]
                return tuple(chosen), False, oracle.calls
            trial = [k for k in core if k != key]
            if not oracle.realizable(trial):
                core = trial
                changed = True
    # by construction, removing any single element of the final core is realizable
    minimal = all(oracle.realizable([k for k in core if k != key]) for key in core)
    chosen = [by_key[k] for k in (e.key for e in elements) if k in core]
    return tuple(chosen), minimal, oracle.calls


# --- the counter-play --------------------------------------------------------------------


def counter_play(
    spec: GR1Spec,
    semantics: str = "slugs",
    max_steps: int = 40,
    *,
    core: Iterable[Element] = (),
) -> CounterPlay | None:
    """A play of the whole specification that the environment wins (None if realizable).

    The environment plays its counter-strategy computed on ``spec`` (every initial
    condition, assumption and safety formula), so its moves keep every assumption; the
    vehicle (:class:`_EagerVehicle`) only makes moves that every safety formula of
    ``spec`` allows. When the goals of ``core`` alone are enough for the environment to
    win, the other goals are left out of its game (they do not matter to its win, and
    its run then blocks a goal of the core); otherwise it plays the game of ``spec`` as
    it is. Each step is marked with the elements of ``core`` whose formulas keep the
    vehicle's next move from the goal the environment blocks (at a deadlock: from any
    move)."""
    options = SolverOptions(realizability_only=True)
    core = tuple(core)
    keys = {e.key for e in core}
    played = spec
    other_story = False
    core_has_goals = False
    if core:
        goals = tuple(
            f for f in spec.sys_liveness if any(k is not None and k in keys for k in _keys(f))
        )
        core_has_goals = bool(goals)
        if len(goals) < len(spec.sys_liveness):
            reduced = replace(spec, sys_liveness=goals)
            if not solve(reduced, semantics=semantics, options=options).realizable:  # type: ignore[arg-type]
                played = reduced
            else:
                other_story = True
    solution = solve(played, semantics=semantics, options=options)  # type: ignore[arg-type]
    if solution.realizable:
        return None
    marker = _CoreMarker(solution, core)
    strategy = counterstrategy(solution)
    vehicle = _EagerVehicle(solution, marker.goal_order)
    run = play_counterstrategy(strategy, vehicle, max_steps=max_steps)
    marks = marker.marks(run)
    steps: list[CounterPlayStep] = []
    for index, state in enumerate(run.states):
        values = dict(state)
        note = ""
        if run.loop_start is not None and index == run.loop_start:
            note = "the loop starts here and repeats forever"
        steps.append(
            CounterPlayStep(
                index, view_valuation(spec, values), note, marks.get(index, ()), tuple(state)
            )
        )
    blocked = ""
    blocked_label = ""
    blocked_in_core = False
    if run.blocked_goal:
        j = run.blocked_goal[-1]
        if 0 <= j < len(played.sys_liveness):
            g = played.sys_liveness[j]
            blocked = "; ".join(p.describe() for p in g.provenance) or g.label
            blocked_label = g.label
            blocked_in_core = j in marker.core_goals
    summaries = {
        "initial": "the vehicle has no initial state that satisfies its initial condition "
        "for the environment's initial inputs",
        "deadlock": "the environment reaches a state from which the vehicle has no move "
        "that keeps its safety formulas",
        "liveness": "the environment can keep the vehicle from a goal forever"
        + (f" ({blocked})" if blocked else ""),
        "safety": "the vehicle is forced to break a safety formula",
        "max_steps": "the run was cut off",
        "assumption": "the vehicle escapes only by breaking an assumption",
    }
    summary = summaries.get(run.reason, run.reason)
    if other_story:
        summary += (
            " (with all of the playbook's assumptions the vehicle could "
            + ("meet the core's own goals" if core_has_goals else "keep its safety")
            + ", so this play shows another way it loses)"
        )
    return CounterPlay(
        run.reason,
        tuple(steps),
        run.loop_start,
        blocked,
        summary,
        blocked_in_core,
        marks.get(-1, ()),
        run.initial_inputs,
        run.final_inputs,
        blocked_label,
    )


def _safe_region(solution: Any) -> Any:
    """The states from which the vehicle can keep its safety formulas forever, whatever
    the environment does (the greatest fixpoint of cpre)."""
    trans = solution.transition
    region = solution.context.true
    while True:
        smaller = region & trans.cpre(region)
        if smaller == region:
            return region
        region = smaller


class _CoreMarker:
    """Which elements of the core are at work on each step of a losing run.

    A safety (or initial) formula of the core is marked on a step when it keeps the
    vehicle's next move from the target: the goal the environment blocks there (or, at a
    deadlock or a failed initial condition, any move at all). The moves allowed by the
    formulas outside the core that reach the target are the vehicle's wishes; when the
    core's formulas together exclude every wish, the marked ones are those without which
    some wish would be allowed, or, when no single formula is decisive, every core
    formula that excludes a wish."""

    def __init__(self, solution: Any, core: tuple[Element, ...]) -> None:
        self.solution = solution
        self.game = game = solution.game
        self.ctx = game.context
        self.core = core
        self.keys = {e.key for e in core}
        self.by_key = {e.key: e for e in core}
        self.core_goals: set[int] = set()
        for j, c in enumerate(game.sys_liveness):
            if c.source is not None and any(k in self.keys for k in _keys(c.source)):
                self.core_goals.add(j)
        self.goal_order = tuple(
            sorted(range(len(game.sys_liveness)), key=lambda j: (j not in self.core_goals, j))
        )
        spec = solution.spec
        self.inputs = tuple(v.name for v in spec.variables if v.owner == "env")

    def _split(self, conjuncts: Any) -> tuple[list[Any], list[tuple[Any, tuple[Element, ...]]]]:
        rest: list[Any] = []
        core: list[tuple[Any, tuple[Element, ...]]] = []
        for c in conjuncts:
            keys = _keys(c.source) if c.source is not None else []
            mine = tuple(self.by_key[k] for k in dict.fromkeys(keys) if k in self.keys)
            if mine:
                core.append((c.node, mine))
            else:
                rest.append(c.node)
        return rest, core

    def _blockers(
        self,
        conjuncts: Any,
        at: Any,
        target: Any,
    ) -> tuple[Element, ...]:
        ctx = self.ctx
        rest, core = self._split(conjuncts)
        if not core:
            return ()
        wish = ctx.conj(ctx.restrict(n, at) for n in rest) & target
        if wish == ctx.false:
            return ()
        nodes = [ctx.restrict(n, at) for n, _ in core]
        if wish & ctx.conj(nodes) != ctx.false:
            return ()  # the core does not stand in the way
        decisive = [
            i
            for i in range(len(core))
            if wish & ctx.conj(n for k, n in enumerate(nodes) if k != i) != ctx.false
        ]
        if not decisive:
            decisive = [i for i, n in enumerate(nodes) if wish & ~n != ctx.false]
        chosen = {e.key for i in decisive for e in core[i][1]}
        return tuple(e for e in self.core if e.key in chosen)

    def marks(self, run: Any) -> dict[int, tuple[Element, ...]]:
        """Marks per step index (-1: the initial condition of a run without states)."""
        ctx = self.ctx
        game = self.game
        out: dict[int, tuple[Element, ...]] = {}
        if not self.keys:
            return out
        if not run.states:
            if run.reason == "initial":
                at = ctx.minterm(dict(run.initial_inputs)) & game.env_init_node
                found = self._blockers(game.sys_init, at, ctx.true)
                if found:
                    out[-1] = found
            return out
        states = [dict(s) for s in run.states]
        count = len(states)
        for t, current in enumerate(states):
            if t + 1 < count:
                nxt_inputs: dict[str, int] | None = {n: states[t + 1][n] for n in self.inputs}
            elif run.reason == "liveness" and run.loop_start is not None:
                nxt_inputs = {n: states[run.loop_start][n] for n in self.inputs}
            elif run.reason == "deadlock" and run.final_inputs is not None:
                nxt_inputs = dict(run.final_inputs)
            else:
                nxt_inputs = None
            if nxt_inputs is None:
                continue
            at = ctx.minterm(current) & ctx.minterm(nxt_inputs, next=True)
            deadlock = run.reason == "deadlock" and t == count - 1
            target = ctx.true
            if not deadlock and t < len(run.blocked_goal):
                j = run.blocked_goal[t]
                goal = game.sys_liveness[j]
                target = (
                    ctx.restrict(goal.node, at)
                    if goal.has_next
                    else ctx.restrict(ctx.prime(goal.node), at)
                )
            found = self._blockers(game.sys_safety, at, target)
            if found:
                out[t] = found
        return out


class _EagerVehicle:
    """The vehicle the counter-play is shown against: one that tries. Among the moves its
    safety formulas allow it prefers, in this order, one from which it can keep its
    safety formulas forever, one that meets system goals (the core's goals first, greedily
    in that order), and one into the region it has not been to for the longest time, so
    the counter-play shows the environment defeating a vehicle that explores, not one
    that waits or walks into a dead end. All of it on the specification's BDDs: every
    move it makes is allowed by every safety formula."""

    def __init__(self, solution: Any, goal_order: tuple[int, ...]) -> None:
        game = solution.game
        self.ctx = ctx = game.context
        self.clusters = tuple(c.node for c in solution.transition.clusters)
        self.theta = game.env_init_node & game.sys_init_node
        self.safe = _safe_region(solution)
        self.safe_next = ctx.prime(self.safe)
        self.goals = tuple(game.sys_liveness[j] for j in goal_order)
        self.goals_next = tuple(c.node if c.has_next else ctx.prime(c.node) for c in self.goals)
        spec = solution.spec
        self.outputs = tuple(v.name for v in spec.variables if v.owner == "sys")
        region = next((v for v in spec.variables if v.owner == "sys" and v.role == "region"), None)
        self.region = region.name if region is not None else None
        self.region_values = tuple(range(region.low, region.high + 1)) if region is not None else ()
        self.last_seen: dict[int, int] = {}
        self.time = 0

    def __call__(self, current: Any, inputs: Any) -> dict[str, int] | None:
        ctx = self.ctx
        self.time += 1
        initial = current is None
        if initial:
            x_cube = ctx.minterm(dict(inputs))
            moves = ctx.restrict(self.theta, x_cube)
            safe = self.safe
            goals = [ctx.restrict(c.node, x_cube) for c in self.goals if not c.has_next]
        else:
            at = ctx.minterm(dict(current)) & ctx.minterm(dict(inputs), next=True)
            moves = ctx.conj(ctx.restrict(n, at) for n in self.clusters)
            safe = ctx.restrict(self.safe_next, at)
            goals = [ctx.restrict(g, at) for g in self.goals_next]
        if moves == ctx.false:
            return None
        for wish in (safe, *goals):
            narrowed = moves & wish
            if narrowed != ctx.false:
                moves = narrowed
        if self.region is not None:
            for value in sorted(self.region_values, key=lambda v: self.last_seen.get(v, -1)):
                narrowed = moves & ctx.value_cube(self.region, value, next=not initial)
                if narrowed != ctx.false:
                    moves = narrowed
                    break
        keep = None if initial else {n: current[n] for n in self.outputs}
        chosen: dict[str, int] | None = ctx.pick(moves, self.outputs, next=not initial, keep=keep)
        if chosen is not None and self.region is not None:
            self.last_seen[chosen[self.region]] = self.time
        return chosen


# --- suggestions -------------------------------------------------------------------------


def _distances(playbook: Playbook, source: str) -> dict[str, int]:
    dist = {source: 0}
    queue = deque([source])
    while queue:
        node = queue.popleft()
        for near in playbook.neighbours(node):
            if near not in dist:
                dist[near] = dist[node] + 1
                queue.append(near)
    return dist


def _mentions_next(spec: GR1Spec, name: str) -> bool:
    return any((name, True) in atoms(item.formula) for item in spec.env_safety)


def suggest(playbook: Playbook, spec: GR1Spec, core: tuple[Element, ...]) -> tuple[Suggestion, ...]:
    out: list[Suggestion] = []
    in_core = {e.key for e in core}
    reach = _distances(playbook, playbook.start)
    for play in playbook.plays:
        if ("play", play.command) not in in_core:
            continue
        for field_name in ("region_1", "region_2"):
            region = getattr(play, field_name)
            if region is not None and region not in reach:
                out.append(
                    Suggestion(
                        f"play {play.command}: {field_name} {region} cannot be reached from the "
                        f"start region {playbook.start}",
                        f"connect {region} to the map: add it to a neighbour's list under "
                        "`adjacency` (and the neighbour to its list)",
                        play.where(field_name),
                        "unreachable-play-region",
                    )
                )
        m = play.mission_sensor
        if m is not None and play.region_1 and play.region_2 and play.behavior_2:
            d1 = _distances(playbook, play.region_1)
            d2 = _distances(playbook, play.region_2)
            common = [r for r in d1 if r in d2 and d1[r] <= 1 and d2[r] <= 1]
            if not common and not _mentions_next(spec, m.sensor):
                if m.positive:
                    fix = (
                        f"add a persistence assumption: under `sensors:` write "
                        f"`{m.sensor}: {{kind: mission, holds_until: {play.behavior_2}}}` "
                        f"({m.sensor} stays true until {play.behavior_2} is performed)"
                    )
                else:
                    fix = (
                        f'add the assumption "G ((!{m.sensor} & !{play.behavior_2}) -> '
                        f'X !{m.sensor})" under `assumptions:`'
                    )
                out.append(
                    Suggestion(
                        f"play {play.command}: its regions {play.region_1} and {play.region_2} "
                        f"share no neighbour, and nothing stops the environment from flipping "
                        f"{m.sensor} every time the vehicle is about to arrive",
                        fix,
                        play.where("mission_sensor"),
                        "far-mission-sensor",
                    )
                )
    for cont in playbook.contingencies:
        if ("contingency", cont.label) in in_core and cont.region and cont.region not in reach:
            out.append(
                Suggestion(
                    f"{cont.label}: its region {cont.region} cannot be reached from "
                    f"{playbook.start}",
                    f"connect {cont.region} to the map under `adjacency`",
                    cont.where("region"),
                    "unreachable-contingency-region",
                )
            )
    # one behavior forced by two sources
    if not playbook.options.merge_behaviors:
        uses: dict[str, list[str]] = {}
        for play in playbook.plays:
            for b in (play.behavior_1, play.behavior_2):
                if b and ("play", play.command) in in_core:
                    uses.setdefault(b, []).append(f"play {play.command}")
        for cont in playbook.contingencies:
            if ("contingency", cont.label) in in_core:
                uses.setdefault(cont.behavior, []).append(cont.label)
        for behavior, sources in uses.items():
            if len(sources) > 1:
                out.append(
                    Suggestion(
                        f"behavior {behavior} is forced by {' and '.join(sources)} with separate "
                        "biconditionals, which requires their conditions to be equal",
                        "set `options: {merge_behaviors: true}` (one merged biconditional per "
                        "behavior, docs/semantics.md, fix 2)",
                        playbook.where("options"),
                        "contradictory-shared-behavior",
                    )
                )
    if playbook.options.exclusive_behaviors:
        behaviors = [e for e in core if e.kind in ("play", "contingency")]
        if len(behaviors) > 1:
            out.append(
                Suggestion(
                    "with exclusive behaviors, two behaviors of "
                    + ", ".join(e.description for e in behaviors)
                    + " can be required at the same time",
                    "make their conditions disjoint (regions or health sensors), or set "
                    "`options: {exclusive_behaviors: false}`",
                    playbook.where("options"),
                    "exclusive-behaviors-overlap",
                )
            )
    guarantees = [e for e in core if e.kind == "guarantee"]
    plays = [e for e in core if e.kind in ("play", "contingency")]
    if guarantees and plays:
        for g in guarantees:
            out.append(
                Suggestion(
                    f"{g.description} conflicts with " + ", ".join(p.description for p in plays),
                    "weaken or remove the guarantee, or restrict it to when the play is not called",
                    g.location,
                    "guarantee-conflict",
                )
            )
    if any(e.kind == "initial" for e in core) and not plays:
        parts = [e.description for e in core if e.kind != "initial"]
        out.append(
            Suggestion(
                "the initial conditions cannot be met" + (": " + ", ".join(parts) if parts else ""),
                "check `start:` and initial-state guarantees (formulas without G)",
                playbook.where("start"),
                "initial-conflict",
            )
        )
    return tuple(out)


def explain(
    spec: GR1Spec, playbook: Playbook | None = None, *, semantics: str = "slugs"
) -> Explanation:
    """Explain an unrealizable specification (a realizable one gets an empty answer, or,
    when it is realizable only vacuously, the reason and core of
    :func:`playcall.verify.vacuity.find_vacuity` in ``vacuity``)."""
    elements = spec_elements(spec)
    core, minimal, checks = minimal_core(spec, semantics)
    if not core:
        solution = solve(
            spec,
            semantics=semantics,  # type: ignore[arg-type]
            options=SolverOptions(realizability_only=True),
        )
        if solution.realizable:
            from playcall.verify.vacuity import find_vacuity

            vacuity = find_vacuity(spec, semantics, solution=solution)
            return Explanation(True, spec, elements, checks=checks, vacuity=vacuity)
    core_spec = restrict(spec, {e.key for e in core}) if core else spec
    # a play of the whole playbook, with the core's formulas marked on it
    play = counter_play(spec, semantics, core=core)
    suggestions = suggest(playbook, spec, core) if playbook is not None else ()
    return Explanation(False, spec, elements, core, minimal, play, suggestions, checks, core_spec)
