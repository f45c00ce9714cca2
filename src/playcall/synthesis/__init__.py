"""playcall.synthesis: the GR(1) engine (fixpoint, strategies, explicit controllers).

Typical use::

    from playcall.synthesis import SymbolicStrategy, explicit_machine, solve

    solution = solve(spec)                      # semantics="slugs" | "robotics"
    if solution.realizable:
        machine = explicit_machine(solution, max_states=100_000)
        strategy = SymbolicStrategy(solution)   # or step symbolically
        state = strategy.initial({"Fuel": 1, ...})
        state = strategy.step(state, {"Fuel": 0, ...})
    else:
        run = play_counterstrategy(counterstrategy(solution))

Modules: :mod:`~.gr1` (the fixpoint, :class:`Solution`),
:mod:`~.cpre` (partitioned controllable predecessors), :mod:`~.strategy` (the symbolic
strategy and its tie-breaks), :mod:`~.explicit` (the Mealy machine),
:mod:`~.counter` (the environment's counter-strategy and losing runs).
"""

from playcall.synthesis.counter import (
    CounterStrategy,
    EnvRing,
    LosingReason,
    LosingRun,
    SysChoice,
    counterstrategy,
    play_counterstrategy,
)
from playcall.synthesis.cpre import Cluster, TransitionRelation
from playcall.synthesis.errors import InadmissibleInputs, StateLimitExceeded, StrategyError
from playcall.synthesis.explicit import (
    DEFAULT_MAX_STATES,
    ExplicitMachine,
    MachineState,
    explicit_machine,
)
from playcall.synthesis.gr1 import (
    GoalRings,
    Solution,
    SolveStats,
    initial_condition_holds,
    losing_initial,
    solve,
    solve_game,
)
from playcall.synthesis.options import FixpointForm, Semantics, SolverOptions
from playcall.synthesis.strategy import StrategyState, SymbolicStrategy

__all__ = [
    "DEFAULT_MAX_STATES",
    "Cluster",
    "CounterStrategy",
    "EnvRing",
    "ExplicitMachine",
    "FixpointForm",
    "GoalRings",
    "InadmissibleInputs",
    "LosingReason",
    "LosingRun",
    "MachineState",
    "Semantics",
    "Solution",
    "SolveStats",
    "SolverOptions",
    "StateLimitExceeded",
    "StrategyError",
    "StrategyState",
    "SymbolicStrategy",
    "SysChoice",
    "TransitionRelation",
    "counterstrategy",
    "explicit_machine",
    "initial_condition_holds",
    "losing_initial",
    "play_counterstrategy",
    "solve",
    "solve_game",
]
