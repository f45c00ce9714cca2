"""playcall.synthesis: the GR(1) engine (fixpoint, strategies, explicit controllers)."""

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
from playcall.synthesis.errors import AssumptionViolation, StateLimitExceeded, StrategyError
from playcall.synthesis.explicit import (
    DEFAULT_MAX_STATES,
    ExplicitMachine,
    MachineState,
    explicit_machine,
)
from playcall.synthesis.gr1 import (
    CuddEngine,
    GoalRings,
    GR1Engine,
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
    "AssumptionViolation",
    "Cluster",
    "CounterStrategy",
    "CuddEngine",
    "EnvRing",
    "ExplicitMachine",
    "FixpointForm",
    "GR1Engine",
    "GoalRings",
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
