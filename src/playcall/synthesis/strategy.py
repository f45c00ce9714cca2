"""The symbolic strategy: a goal counter and the rings of the GR(1) fixpoint.

Memory and moves (after Bloem et al., JCSS 2012, Sect. 5, with a "lowest ring" choice)
---------------------------------------------------------------------------------------
The strategy remembers the index j of the system goal it pursues. For goal j the solver
stored the rings Y^1 ⊆ … ⊆ Y^R = W and, per ring r and environment goal i, the layer
X_{r,i} (Y^r = ⋃_i X_{r,i}). The *rank* of a state s is the lexicographically least
(r, i) with s ∈ X_{r,i}.

1. **Goal reached.** When a state satisfies J_j (a goal over current values), the counter
   moves on, j := j+1 mod n, repeatedly while the new goal holds too, at most n times
   (one state may satisfy several goals). A goal over next values is reached by a step;
   the counter moves on after a step that satisfies it.
2. **Move.** In state s with counter j, for the environment's next inputs x', the
   strategy takes the first target of this list that some system move allows (a move is
   y' with ρs(s, x', y')):

   * the goal step ``J_j ∧ W'`` (only for a goal over next values);
   * the rings ``Y^1', Y^2', …, Y^{r-1}'`` in this order (the lowest reachable ring:
     the shortest way to the goal);
   * the layer ``¬J_i^e ∧ X_{r,i}'`` (stay until the environment fulfills J_i^e, which
     it must do eventually, or the system wins by the assumption's violation);

   and when s satisfies every goal (the counter cycled through all of them), all rings
   ``Y^1', …, Y^R'`` in order. The rank never increases, and it stays the same only in
   steps that violate J_i^e, so every goal is reached again and again unless the
   environment violates its liveness.
3. **Look-ahead.** When some of these moves reach the goal J_j (so the counter will move
   on in the next state), only those are kept, and then, for the goals j+1, j+2, … in
   counter order: the moves that reach that goal too are kept while there are any; for the
   first goal no kept move reaches, the moves into its lowest ring are kept. So when the
   environment's inputs make the current goal trivially true (a play's precondition
   fails), the vehicle already heads for the next goal in the same step.
4. **Tie-break** (deterministic, independent of the BDD variable order): among the kept
   moves, every output keeps its current value if some move allows it (vehicles do not
   change behavior or region needlessly); outputs are fixed one after the other in the
   spec's order, and an output that cannot keep its value takes its smallest allowed
   value. Initial outputs take their smallest values.

States are :class:`StrategyState`: the valuation of every spec variable (bools 0/1, enums
the value's index, integers their value) in the spec's order, and the goal counter *after*
rule 1 was applied in that state (the goal its outgoing moves pursue).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from playcall.errors import UnrealizableError
from playcall.symbolic.backend import Node
from playcall.synthesis.errors import InadmissibleInputs, StrategyError

if TYPE_CHECKING:
    from playcall.synthesis.gr1 import Solution

__all__ = ["StrategyState", "SymbolicStrategy"]

Valuation = tuple[tuple[str, int], ...]


@dataclass(frozen=True, slots=True)
class StrategyState:
    """A state of the strategy: full valuation (spec order) and goal counter."""

    valuation: Valuation
    goal: int

    def values(self) -> dict[str, int]:
        return dict(self.valuation)

    def __getitem__(self, name: str) -> int:
        for key, value in self.valuation:
            if key == name:
                return value
        raise KeyError(name)


@dataclass(slots=True, eq=False)
class _StateInfo:
    cube: Node
    env: Node  # ρe restricted to the state (over next bits)
    clusters: tuple[Node, ...]  # sys clusters restricted to the state


class SymbolicStrategy:
    """Steps the winning strategy of a realizable :class:`~.gr1.Solution` on valuations,
    without enumerating the explicit machine."""

    _CACHE_LIMIT = 20_000

    def __init__(self, solution: Solution) -> None:
        if not solution.realizable:
            raise UnrealizableError(f"specification {solution.spec.name!r} is unrealizable")
        if solution.rings is None:
            raise ValueError("the solution was computed with realizability_only; no rings")
        self.solution = solution
        game = solution.game
        self.game = game
        self.ctx = game.context
        self.spec = solution.spec
        self.names = tuple(v.name for v in self.spec.variables)
        self.inputs = tuple(v.name for v in self.spec.variables if v.owner == "env")
        self.outputs = tuple(v.name for v in self.spec.variables if v.owner == "sys")
        self.rings = solution.rings
        self.goals = game.sys_goals
        self.goal_has_next = tuple(c.has_next for c in game.sys_liveness)
        self.not_assumptions = tuple(~g for g in game.env_goals)
        self.winning = solution.winning
        self._trans = solution.transition
        ctx = self.ctx
        self._winning_next = ctx.prime(self.winning)
        self._initial = game.env_init_node & game.sys_init_node & self.winning
        self._env_possible = (
            ctx.exist(ctx.sys_bits, game.env_init_node) if ctx.sys_bits else game.env_init_node
        )
        self._rings_next: dict[int, tuple[Node, ...]] = {}
        self._goals_next: dict[int, Node] = {}
        self._layers_next: dict[tuple[int, int, int], Node] = {}
        self._info_cache: dict[Valuation, _StateInfo] = {}
        self._target_cache: dict[tuple[Valuation, int], tuple[Node, ...]] = {}

    # --- helpers ------------------------------------------------------------------

    def _valuation(self, values: Mapping[str, int]) -> Valuation:
        try:
            return tuple((name, int(values[name])) for name in self.names)
        except KeyError as exc:
            raise StrategyError(f"missing value of variable {exc.args[0]!r}") from exc

    def _select(self, values: Mapping[str, int], names: tuple[str, ...], what: str) -> dict[
        str, int
    ]:
        out: dict[str, int] = {}
        for name in names:
            if name not in values:
                raise StrategyError(f"missing value of {what} {name!r}")
            out[name] = int(values[name])
        return out

    def _minterm(self, values: Mapping[str, int], *, next: bool = False) -> Node:
        try:
            return self.ctx.minterm(values, next=next)
        except ValueError as exc:
            raise StrategyError(str(exc)) from exc

    def _info(self, valuation: Valuation) -> _StateInfo:
        info = self._info_cache.get(valuation)
        if info is None:
            ctx = self.ctx
            cube = self._minterm(dict(valuation))
            info = _StateInfo(
                cube,
                ctx.restrict(self._trans.env_transition, cube),
                tuple(ctx.restrict(c.node, cube) for c in self._trans.clusters),
            )
            if len(self._info_cache) >= self._CACHE_LIMIT:
                self._info_cache.clear()
            self._info_cache[valuation] = info
        return info

    def _ring_next(self, j: int) -> tuple[Node, ...]:
        rings = self._rings_next.get(j)
        if rings is None:
            rings = tuple(self.ctx.prime(y) for y in self.rings[j].rings)
            self._rings_next[j] = rings
        return rings

    def _layer_next(self, j: int, r: int, i: int) -> Node:
        key = (j, r, i)
        node = self._layers_next.get(key)
        if node is None:
            node = self.ctx.prime(self.rings[j].layers[r][i])
            self._layers_next[key] = node
        return node

    def advance(self, cube: Node, goal: int) -> int:
        """Rule 1: move the counter past the goals (over current values) that hold in the
        state with minterm ``cube``, at most once around."""
        n = len(self.goals)
        for _ in range(n):
            if self.goal_has_next[goal] or not self.ctx.holds(self.goals[goal], cube):
                break
            goal = (goal + 1) % n
        return goal

    def rank(self, state: StrategyState) -> tuple[int, int]:
        """The least (ring, layer) pair (0-based) of ``state`` for its goal."""
        return self._rank(self._info(state.valuation).cube, state.goal)

    def _rank(self, cube: Node, j: int) -> tuple[int, int]:
        ctx = self.ctx
        rings = self.rings[j].rings
        if not rings or not ctx.holds(rings[-1], cube):
            raise StrategyError("the state is outside the winning region")
        lo, hi = 0, len(rings) - 1
        while lo < hi:
            mid = (lo + hi) // 2
            if ctx.holds(rings[mid], cube):
                hi = mid
            else:
                lo = mid + 1
        for i, layer in enumerate(self.rings[j].layers[lo]):
            if ctx.holds(layer, cube):
                return lo, i
        raise StrategyError("internal error: ring without layer")  # pragma: no cover

    def _targets(self, valuation: Valuation, j: int, info: _StateInfo) -> tuple[Node, ...]:
        key = (valuation, j)
        cached = self._target_cache.get(key)
        if cached is not None:
            return cached
        ctx = self.ctx
        cube = info.cube
        if not self.goal_has_next[j] and ctx.holds(self.goals[j], cube):
            targets: tuple[Node, ...] = self._ring_next(j)
        else:
            r, i = self._rank(cube, j)
            out: list[Node] = []
            if self.goal_has_next[j]:
                out.append(ctx.restrict(self.goals[j], cube) & self._winning_next)
            out.extend(self._ring_next(j)[:r])
            out.append(ctx.restrict(self.not_assumptions[i], cube) & self._layer_next(j, r, i))
            targets = tuple(out)
        if len(self._target_cache) >= self._CACHE_LIMIT:
            self._target_cache.clear()
        self._target_cache[key] = targets
        return targets

    # --- initial states ---------------------------------------------------------

    def initial(
        self, inputs: Mapping[str, int], outputs: Mapping[str, int] | None = None
    ) -> StrategyState:
        """The initial state for the environment's initial ``inputs``: the given
        ``outputs`` if the state is initial and winning, otherwise (``outputs=None``) the
        smallest winning initial outputs."""
        ctx = self.ctx
        x = self._select(inputs, self.inputs, "input")
        x_cube = self._minterm(x)
        if ctx.restrict(self._env_possible, x_cube) == ctx.false:
            raise InadmissibleInputs(f"inputs {x} violate the environment's initial condition")
        if outputs is None:
            y = ctx.pick(ctx.restrict(self._initial, x_cube), self.outputs)
            if y is None:
                raise StrategyError(f"no winning initial outputs for inputs {x}")
        else:
            y = self._select(outputs, self.outputs, "output")
            cube = x_cube & self._minterm(y)
            if not ctx.holds(self._initial, cube):
                raise StrategyError(f"state {x | y} is not a winning initial state")
        valuation = self._valuation(x | y)
        cube = self._info(valuation).cube
        return StrategyState(valuation, self.advance(cube, 0))

    def initial_states(self) -> Iterator[StrategyState]:
        """The initial states in a fixed order: ``"slugs"``: one per admissible initial
        input valuation (lexicographic); ``"robotics"``: every state satisfying θe ∧ θs
        (lexicographic over all variables)."""
        ctx = self.ctx
        if self.solution.semantics == "robotics":
            theta = self.game.env_init_node & self.game.sys_init_node
            for values in ctx.iter_valuations(theta, self.names):
                valuation = self._valuation(values)
                cube = self._info(valuation).cube
                if not ctx.holds(self.winning, cube):
                    raise StrategyError("internal error: losing initial state")
                yield StrategyState(valuation, self.advance(cube, 0))
            return
        for x in ctx.iter_valuations(self._env_possible, self.inputs):
            yield self.initial(x)

    # --- steps ------------------------------------------------------------------------

    def admissible_inputs(self, state: StrategyState) -> list[dict[str, int]]:
        """The next input valuations the environment's safety allows in ``state``, in
        lexicographic order."""
        info = self._info(state.valuation)
        return list(self.ctx.iter_valuations(info.env, self.inputs, next=True))

    def step(self, state: StrategyState, inputs: Mapping[str, int]) -> StrategyState:
        """The next state when the environment chooses ``inputs`` (next input values)."""
        ctx = self.ctx
        info = self._info(state.valuation)
        x = self._select(inputs, self.inputs, "input")
        x_cube = self._minterm(x, next=True)
        env = ctx.restrict(info.env, x_cube)
        if env == ctx.false:
            raise InadmissibleInputs(
                f"inputs {x} violate the environment's safety assumptions in this state"
            )
        moves = ctx.true
        for cluster in info.clusters:
            moves = moves & ctx.restrict(cluster, x_cube)
        current = dict(state.valuation)
        keep = {name: current[name] for name in self.outputs}
        j = state.goal
        for target in self._targets(state.valuation, j, info):
            candidates = moves & ctx.restrict(target, x_cube)
            if candidates == ctx.false:
                continue
            preferred = candidates & env
            if preferred != ctx.false:
                candidates = preferred
            candidates = self._look_ahead(candidates, j, x_cube)
            y = ctx.pick(candidates, self.outputs, next=True, keep=keep)
            if y is None:  # pragma: no cover - candidates are in range by ρs
                continue
            return self._after(state, info, x, y)
        raise StrategyError(
            "internal error: no system move in the rings (is the state winning?)"
        )

    def _goal_next(self, g: int) -> Node:
        node = self._goals_next.get(g)
        if node is None:
            node = self.ctx.prime(self.goals[g])
            self._goals_next[g] = node
        return node

    def _look_ahead(self, candidates: Node, j: int, x_cube: Node) -> Node:
        """Rule 3: among moves (over next outputs) that reach goal j, prefer those that
        reach the following goals, then the lowest ring of the first goal not reached."""
        ctx = self.ctx
        if self.goal_has_next[j]:
            return candidates
        reached = candidates & ctx.restrict(self._goal_next(j), x_cube)
        if reached == ctx.false:
            return candidates
        candidates = reached
        n = len(self.goals)
        g = j
        for _ in range(n - 1):
            g = (g + 1) % n
            if self.goal_has_next[g]:
                break
            both = candidates & ctx.restrict(self._goal_next(g), x_cube)
            if both != ctx.false:
                candidates = both
                continue
            for ring in self._ring_next(g):
                lower = candidates & ctx.restrict(ring, x_cube)
                if lower != ctx.false:
                    return lower
            break
        return candidates

    def _after(
        self, state: StrategyState, info: _StateInfo, x: dict[str, int], y: dict[str, int]
    ) -> StrategyState:
        ctx = self.ctx
        valuation = self._valuation(x | y)
        j = state.goal
        n = len(self.goals)
        if self.goal_has_next[j]:
            step_cube = info.cube & self._minterm(x | y, next=True)
            if ctx.holds(self.goals[j], step_cube):
                j = (j + 1) % n
        cube = self._info(valuation).cube
        return StrategyState(valuation, self.advance(cube, j))

    def successors(self, state: StrategyState) -> list[tuple[dict[str, int], StrategyState]]:
        """One successor per admissible next input valuation (in lexicographic order)."""
        return [(x, self.step(state, x)) for x in self.admissible_inputs(state)]
